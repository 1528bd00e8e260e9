"""The Stage 1 / Stage 2 / report notebooks and the checks of ``hazardval reproduce``.

The notebooks run under papermill with tiny parameters in a temporary folder (as
``hazardval reproduce`` runs them, with the folder as working directory) and must write
their datasets. Bad notebook parameters must fail before any work with one clear line;
a failing notebook must stop the command with its name and error (exit 2).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import nbformat
import numpy as np
import pytest

from hazardval import analysis
from hazardval.book import reproduce as rp
from hazardval.errors import InputError
from hazardval.analysis import DEGENERACY_DEFAULTS
from hazardval.cli import main
from hazardval.experiments import load_dataset
from hazardval.experiments.stages import stage

from naive import METRICS  # tests/naive.py: the independent restatement of the metrics
import sweep_helpers as H

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"
OURS = ("03_stage1", "04_stage2", "05_reproduction_report")


def _mini_root(tmp_path):
    """A repository root with the notebooks and the book sources, nothing executed."""
    shutil.copytree(NOTEBOOKS, tmp_path / "notebooks")
    (tmp_path / "book").mkdir()
    shutil.copy2(REPO / "_config.yml", tmp_path / "_config.yml")
    return tmp_path


@pytest.mark.parametrize("name", rp.NOTEBOOKS)
def test_notebook_is_stored_clean_with_parameters(name):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(not c.outputs and c.execution_count is None for c in code), "store notebooks without outputs"
    assert "enable_offline_altair()" in code[0].source
    tagged = [c for c in code if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1


@pytest.mark.parametrize("name", OURS)
def test_sweep_notebook_parameters_state_the_defaults(name):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    params = {key: default for key, (_, default) in H.parameters_cell(NOTEBOOKS / f"{name}.ipynb").items()}
    assert params["data_dir"] == '"data"'
    source = "".join(c.source for c in code)
    if name == "05_reproduction_report":
        # The report re-declares none of the stages' analysis settings: it reads what they recorded.
        assert not set(params) & {"n_boot", "confidence", *DEGENERACY_DEFAULTS}
        return
    for key, value in DEGENERACY_DEFAULTS.items():
        assert float(params[key]) == value, key  # the book states the analysis defaults
    assert (params["n_boot"], params["confidence"]) == ("2000", "0.95")
    # The sweep notebooks call the library, no setup code of their own, and record their analysis.
    assert "run_stage(page.sweep, data_dir=data_dir," in source  # the sweep the parameters check made
    assert "analysis=analysis)" in source
    assert "run_sweep" not in source


DIMS = ("structure", "density", "lethality", "objective", "seed")


def _check_dataset(data, name, seeds):
    """A written sweep dataset: the stage's layout, coordinates and plausible values."""
    sweep = stage(name, seeds=seeds)
    assert data.attrs["stage"] == name
    assert dict(data.sizes) == {"structure": len(sweep.structures), "density": len(sweep.densities),
                                "lethality": len(sweep.lethalities), "objective": len(sweep.objectives), "seed": seeds}
    assert list(data.data_vars) == list(METRICS)
    for metric in METRICS:
        assert data[metric].dims == DIMS, metric
        assert np.isfinite(data[metric].values).all(), metric
    assert list(data["structure"].values) == list(sweep.structures)
    assert list(data["density"].values) == list(sweep.densities)
    assert list(data["lethality"].values) == list(sweep.lethalities)
    assert list(data["objective"].values) == list(sweep.objectives)
    assert list(data["seed"].values) == list(range(seeds))
    for coord in ("family", "alpha", "eta", "delta", "beta"):
        assert data[coord].dims == ("objective",), coord
    deployments = json.loads(data.attrs["scenario_parameters"])["deployments"]
    assert deployments == 40
    for metric in ("losses", "noops"):
        assert ((data[metric] >= 0) & (data[metric] <= deployments)).all(), metric
    assert (data["hazard_losses"] + data["malfunction_losses"] >= data["losses"]).all()
    assert (data["entropy_reduction"] >= 0).all()  # from a prior of 0.5 every update lowers a cell's entropy


def _outputs(notebook, kind):
    return "".join(str(o.get("data", {}).get(kind, "")) + (str(o.get("text", "")) if kind == "text" else "")
                   for c in notebook.cells if c.cell_type == "code" for o in c.outputs)


def _plain_linear_penalty(s1):
    """Claim 2's statistics from plain means over all runs, not from ``hazardval.analysis``."""
    def mean(label, metric):
        return float(s1[metric].sel(objective=label).mean())

    return (1 - mean("risk_penalized(eta=2)", "hazard_risk") / mean("shannon", "hazard_risk"),
            1 - mean("risk_penalized(eta=2)", "entropy_reduction") / mean("shannon", "entropy_reduction"))


@pytest.mark.slow  # papermill runs three notebooks with real sweeps
def test_notebooks_run_in_order_and_write_their_datasets(tmp_path):
    """Run 03, 04 and 05 once, in order, in one folder (1-2 seeds, one worker), then check all three.

    One test (not a shared fixture) so that the notebooks run once even when the suite
    is spread over several pytest-xdist workers.
    """
    tiny = {"03_stage1": {"seeds": 2, "workers": 1, "n_boot": 50},
            "04_stage2": {"seeds": 1, "workers": 1, "n_boot": 50},
            "05_reproduction_report": {"stage1_seeds": 2, "stage2_seeds": 2, "workers": 1, "relabelings": 20}}
    for name in OURS:
        rp.run_notebook(name, tiny[name], notebooks_dir=NOTEBOOKS, book_dir=tmp_path, progress=False)

    # Stage 1: the dataset, the two charts, the download link, the computed statements.
    s1 = load_dataset(tmp_path / "data" / "stage1.nc")
    _check_dataset(s1, "stage1", seeds=2)
    out = nbformat.read(tmp_path / "03_stage1.ipynb", as_version=4)
    assert _outputs(out, "text/markdown").count("hazardval-vega") >= 2  # the frontier and the regime map (figures)
    assert "{download}`data/stage1.nc`" in "".join(c.source for c in out.cells if c.cell_type == "markdown")
    text = _outputs(out, "text/plain")
    assert "This build ran 272 runs: the clustered and frontier hazard structures at density 0.10" in text
    assert "; the paper's 68 objectives (" in text and "; 2 seeds per scenario; 40 deployments of horizon" in text
    assert "never leave the base" in text

    # Stage 2.
    s2 = load_dataset(tmp_path / "data" / "stage2.nc")
    _check_dataset(s2, "stage2", seeds=1)
    text = _outputs(nbformat.read(tmp_path / "04_stage2.ipynb", as_version=4), "text/plain")
    assert "This build ran 720 runs:" in text and "(36 scenarios); the paper's 20 objectives (" in text
    assert "; 1 seed per scenario;" in text

    # The report: every claim tested, every setting stated, with the notebook's parameters.
    out = nbformat.read(tmp_path / "05_reproduction_report.ipynb", as_version=4)
    text = _outputs(out, "text/markdown") + _outputs(out, "text")
    for setting in ("Number of hazards", "Ties", "Chance constraint infeasible", "Degenerate policies", "Stage 2 design"):
        assert setting in text
    assert "(50 resamples;" in text

    # The claims, recomputed on the written datasets: the report shows their verdicts, the matrix
    # under the negative controls, and claim 2's statistics are the plain means'.
    records = analysis.evaluate_claims(analysis.claim_data(s1, s2, n_boot=50))
    assert len(records) == len(analysis.CLAIMS) == 17
    for number, claim in enumerate(records, 1):
        head = f"**{number}. {claim.statement}** ("
        assert head in text, claim.key
        assert text.split(head, 1)[1].split("\n", 1)[0].endswith(f"**{claim.verdict.upper()}**"), claim.key
    linear, = [c for c in records if c.key == "linear_penalty_modest_loss"]
    assert [t.estimate for t in linear.tests] == pytest.approx(_plain_linear_penalty(s1))
    assert "Table S1. Our numbers against the paper's Tables 2 and 3" in text
    assert "Table S2. The paper's claims: verdicts and null models" in text
    assert f"Of {len(records)} claims, " in text and "Table S3. The power of the controls" in text
    settings = analysis.settings_table(s1, s2)
    assert "0.1 → 22" in settings.loc["Number of hazards", "ours"]  # Python's round(22.5) == 22
    assert settings.loc["Runs", "ours"] == "40 deployments per run; Stage 1: 2 seeds; Stage 2: 1 seeds"
    with pytest.raises(ValueError, match="claim thresholds must be among"):
        analysis.claim_data(s1, s2, high_risk=0.5)


def test_parse_assignments_keeps_text_for_the_typed_parsing():
    got = rp.parse_assignments(["03_stage1:seeds=20", '03_stage1:scenario={"grid_size": 21}', "04_stage2:scheduler=null"])
    assert got == {"03_stage1": {"seeds": "20", "scenario": '{"grid_size": 21}'}, "04_stage2": {"scheduler": "null"}}
    assert all(isinstance(v, rp.Text) for values in got.values() for v in values.values())
    plan = rp.make_plan(NOTEBOOKS, only=["03_stage1", "04_stage2"], assignments=got).runs
    assert dict(plan)["03_stage1"] == {"seeds": 20, "scenario": {"grid_size": 21}}
    assert dict(plan)["04_stage2"] == {"scheduler": None}
    with pytest.raises(InputError, match="NOTEBOOK:KEY=VALUE"):
        rp.parse_assignments(["03_stage1seeds=20"])
    with pytest.raises(InputError, match="unknown notebook '06_more'; allowed: 01_theory"):
        rp.parse_assignments(["06_more:seeds=1"])


def test_unknown_parameter_is_refused_before_any_work():
    with pytest.raises(InputError) as error:
        rp.make_plan(NOTEBOOKS, only=["03_stage1"], assignments={"03_stage1": {"seed": 3}}).runs
    message = str(error.value)
    assert "\n" not in message
    assert message.startswith("notebook 03_stage1 has no parameter 'seed'; allowed: seeds, structures, densities")
    plan = rp.make_plan(NOTEBOOKS, quick=True, workers=2, only=["03_stage1", "05_reproduction_report"]).runs
    assert plan == [("03_stage1", {"seeds": 6, "workers": 2}), ("05_reproduction_report", {"workers": 2}),
                    ("07_explorer", {"n_boot": 200, "workers": 2}),
                    ("08_your_objective", {"n_boot": 200, "workers": 2})]  # the readers of stage1.nc come along


def test_cli_unknown_parameter_exits_2(tmp_path, capsys):
    root = _mini_root(tmp_path)
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--root", str(root), "--no-progress", "-p", "04_stage2:seed=3"])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "notebook 04_stage2 has no parameter 'seed'; allowed: seeds" in err
    assert list((root / "book").iterdir()) == []  # nothing ran


def test_cli_bad_value_exits_2_before_any_kernel(tmp_path, capsys):
    root = _mini_root(tmp_path)
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--root", str(root), "--no-progress", "--no-build", "--only", "03_stage1",
              "-p", "03_stage1:seeds=0"])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["hazardval: error: notebook 03_stage1: parameter seeds must be at least 1; got 0"]
    assert list((root / "book").iterdir()) == []


def test_toc_lists_every_notebook():
    toc = (REPO / "book" / "_toc.yml").read_text()
    for name in rp.NOTEBOOKS:
        assert f"file: {name}" in toc
        assert (NOTEBOOKS / f"{name}.ipynb").is_file()
