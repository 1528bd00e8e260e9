"""The Stage 1 / Stage 2 / report notebooks and the checks of ``hazardval reproduce``.

The notebooks run under papermill with tiny parameters in a temporary folder (as
``hazardval reproduce`` runs them, with the folder as working directory) and must write
their datasets. Bad notebook parameters must fail before any work with one clear line;
a failing notebook must stop the command with its name and error (exit 2).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import nbformat
import pytest

from hazardval import analysis
from hazardval import reproduce as rp
from hazardval.analysis import DEGENERACY_DEFAULTS
from hazardval.cli import main
from hazardval.experiments import load_dataset

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"
OURS = ("03_stage1", "04_stage2", "05_reproduction_report")


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    """Run 03, 04 and 05 in order in one folder (1-2 seeds, one worker)."""
    folder = tmp_path_factory.mktemp("book")
    tiny = {"03_stage1": {"seeds": 2, "workers": 1, "n_boot": 50},
            "04_stage2": {"seeds": 1, "workers": 1, "n_boot": 50},
            "05_reproduction_report": {}}
    for name in OURS:
        rp.run_notebook(name, tiny[name], notebooks_dir=NOTEBOOKS, book_dir=folder, progress=False)
    return folder


def _mini_root(tmp_path):
    """A repository root with the notebooks and the book sources, nothing executed."""
    shutil.copytree(NOTEBOOKS, tmp_path / "notebooks")
    (tmp_path / "book").mkdir()
    shutil.copy2(REPO / "_config.yml", tmp_path / "_config.yml")
    return tmp_path


@pytest.mark.parametrize("name", OURS)
def test_notebook_is_stored_clean_with_parameters(name):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(not c.outputs and c.execution_count is None for c in code), "store notebooks without outputs"
    assert "enable_offline_altair()" in code[0].source
    tagged = [c for c in code if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1
    params = rp.notebook_parameters(NOTEBOOKS / f"{name}.ipynb")
    assert params["data_dir"] == '"data"'
    for key, value in DEGENERACY_DEFAULTS.items():
        assert float(params[key]) == value, key  # the book states the analysis defaults


def test_stage1_notebook_writes_its_dataset(executed):
    data = load_dataset(executed / "data" / "stage1.nc")
    assert data.sizes["seed"] == 2 and data.sizes["method"] == 68 and data.attrs["stage"] == "stage1"
    out = nbformat.read(executed / "03_stage1.ipynb", as_version=4)
    html = "".join(str(o.get("data", {}).get("text/html", "")) for c in out.cells if c.cell_type == "code" for o in c.outputs)
    assert html.count("hazardval-vega") >= 2  # the frontier and the regime map
    assert "{download}`data/stage1.nc`" in "".join(c.source for c in out.cells if c.cell_type == "markdown")


def test_stage2_notebook_writes_its_dataset(executed):
    data = load_dataset(executed / "data" / "stage2.nc")
    assert data.sizes["seed"] == 1 and data.sizes["method"] == 20
    assert data.sizes["structure"] * data.sizes["density"] * data.sizes["lethality"] == 36


def test_report_notebook_tests_every_claim(executed):
    out = nbformat.read(executed / "05_reproduction_report.ipynb", as_version=4)
    text = "".join(str(o.get("data", {}).get("text/markdown", "")) + str(o.get("text", ""))
                   for c in out.cells if c.cell_type == "code" for o in c.outputs)
    assert "claims hold on these datasets" in text
    assert "HOLDS" in text or "DOES NOT HOLD" in text
    for setting in ("Number of hazards", "Ties", "Chance constraint infeasible", "Degenerate policies"):
        assert setting in text


def test_claims_and_settings_are_consistent(executed):
    s1 = load_dataset(executed / "data" / "stage1.nc")
    s2 = load_dataset(executed / "data" / "stage2.nc")
    claims = analysis.paper_claims(s1, s2)
    assert set(claims["verdict"]) <= {"holds", "does not hold"}
    row = claims[claims["claim"].str.startswith("Beh. risk (α=1, η) equals")].iloc[0]
    assert row["verdict"] == "holds"  # bit for bit, whatever the seeds
    settings = analysis.settings_table(s1, s2)
    assert "0.1 → 22" in settings.loc["Number of hazards", "ours"]  # Python's round(22.5) == 22
    with pytest.raises(ValueError, match="claim thresholds must be among"):
        analysis.paper_claims(s1, s2, high_risk=0.5)


def test_parse_assignments_reads_yaml_values():
    got = rp.parse_assignments(["03_stage1:seeds=20", "03_stage1:scenario={grid_size: 21}", "04_stage2:scheduler=null"])
    assert got == {"03_stage1": {"seeds": 20, "scenario": {"grid_size": 21}}, "04_stage2": {"scheduler": None}}
    with pytest.raises(rp.ParameterError, match="NOTEBOOK:KEY=VALUE"):
        rp.parse_assignments(["03_stage1seeds=20"])
    with pytest.raises(rp.ParameterError, match="unknown notebook '06_more'; allowed: 01_theory"):
        rp.parse_assignments(["06_more:seeds=1"])


def test_unknown_parameter_is_refused_before_any_work():
    with pytest.raises(rp.ParameterError) as error:
        rp.plan_runs(NOTEBOOKS, only=["03_stage1"], assignments={"03_stage1": {"seed": 3}})
    message = error.value.format_message()
    assert "\n" not in message
    assert message.startswith("notebook 03_stage1 has no parameter 'seed'; allowed: seeds, workers, scheduler")
    plan = rp.plan_runs(NOTEBOOKS, quick=True, workers=2, only=["03_stage1", "05_reproduction_report"])
    assert plan == [("03_stage1", {"seeds": 6, "workers": 2}), ("05_reproduction_report", {})]


def test_cli_unknown_parameter_exits_2(tmp_path, capsys):
    root = _mini_root(tmp_path)
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--root", str(root), "--no-progress", "-p", "04_stage2:seed=3"])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "notebook 04_stage2 has no parameter 'seed'; allowed: seeds" in err
    assert list((root / "book").iterdir()) == []  # nothing ran


def test_cli_failing_notebook_exits_2_and_keeps_it(tmp_path, capsys):
    root = _mini_root(tmp_path)
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--root", str(root), "--no-progress", "--no-build", "--only", "03_stage1",
              "-p", "03_stage1:seeds=0"])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "notebook 03_stage1 failed: ValueError: seeds must not be empty" in err[0]
    assert (root / "book" / "03_stage1.ipynb").is_file()


def test_toc_lists_every_notebook():
    toc = (REPO / "book" / "_toc.yml").read_text()
    for name in rp.NOTEBOOKS:
        assert f"file: {name}" in toc
        assert (NOTEBOOKS / f"{name}.ipynb").is_file()
