"""Notebook parameters: declared once (hazardval.book.pipeline), typed parsing without YAML guessing,
checked where they enter: in the parent before any kernel starts, or in a plain papermill run's first cell."""

from __future__ import annotations

import shutil
import types
from typing import Optional
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest

from hazardval.book import parameters as P
from hazardval.book import reproduce as rp
from hazardval.cli import main
from hazardval.book.pipeline import ReportParameters
from hazardval.errors import HazardvalError, InputError, shown

import sweep_helpers as H

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"

INT, OPT_INT = P.Kind("int"), P.Kind("int", optional=True)
STR, BOOL, FLOAT = P.Kind("str"), P.Kind("bool"), P.Kind("float")
STRS, FLOATS, DICT = P.Kind("list", "str"), P.Kind("list", "float"), P.Kind("dict")


@pytest.mark.parametrize("text, kind, value", [
    ("20", INT, 20), ("-3", INT, -3), ("null", OPT_INT, None), ("None", OPT_INT, None),
    ("010", STR, "010"), ("no", STR, "no"), ('"null"', P.Kind("str", optional=True), "null"),
    ("tcp://127.0.0.1:8786", STR, "tcp://127.0.0.1:8786"), ("true", BOOL, True), ("False", BOOL, False),
    ("1e3", FLOAT, 1000.0), ("0.5", FLOAT, 0.5), ("2", FLOAT, 2.0),
    ("clustered,frontier", STRS, ["clustered", "frontier"]),
    ("behavioral(alpha=0.8,eta=2),shannon", STRS, ["behavioral(alpha=0.8,eta=2)", "shannon"]),
    ('["a", "b"]', STRS, ["a", "b"]), ("[0.5, 1]", FLOATS, [0.5, 1]),
    ('{"grid_size": 21, "horizon": 8}', DICT, {"grid_size": 21, "horizon": 8}),
    ("{'grid_size': 21}", DICT, {"grid_size": 21}),
])
def test_text_is_parsed_by_the_declared_type(text, kind, value):
    got = P.parse_text("x", text, kind)
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("text, kind", [
    ("2.5", INT), ("1e3", INT), ("010", INT), ("ten", INT), ("", INT), ("null", INT), ("true", INT),
    ("no", BOOL), ("yes", BOOL), ("1", BOOL), ("nan", FLOAT), ("inf", FLOAT),
    ("{grid_size: 21}", DICT), ("&a [*a]", DICT), ("[1, 2]", DICT), ("[1, true]", FLOATS), ("[1", FLOATS),
    ("[" + "1" * 400 + "]", FLOATS),  # an int too large for any float (was an OverflowError traceback)
    ("1_0", FLOAT), ("0x10", FLOAT),  # written plainly or refused, as for --set
])
def test_malformed_text_is_one_line_naming_the_parameter(text, kind):
    with pytest.raises(HazardvalError) as error:
        P.parse_text("seeds", text, kind, notebook="03_stage1")
    message = str(error.value)
    assert "\n" not in message
    assert message.startswith(f"notebook 03_stage1: parameter seeds must be {kind.allowed()}; got {shown(text)}")


@pytest.mark.parametrize("name", rp.NOTEBOOKS)
def test_each_parameters_cell_is_the_declaration_and_its_defaults_pass_every_check(name):
    page = rp.PAGES[name]
    cell = H.parameters_cell(NOTEBOOKS / f"{name}.ipynb")
    assert list(cell) == list(page.kinds())  # the same names, in the same order
    written = {k: v for c in reversed(page.__mro__) for k, v in vars(c).get("__annotations__", {}).items()}
    for key, (annotation, default) in cell.items():
        assert annotation == written[key], key  # the same type, as written
        # the same default: the cell's evaluated as the kernel does
        assert eval(default, {"list": list, "range": range}) == getattr(page(), key), key  # noqa: S307
    assert page().values() == {key: eval(d, {"list": list, "range": range}) for key, (_, d) in cell.items()}


@pytest.mark.parametrize("annotation, kind", [
    (int, INT), (Optional[int], OPT_INT), (list[str], STRS), (Optional[list[float]], P.Kind("list", "float", True)),
    (dict, DICT), (bool, BOOL),
])
def test_a_declared_type_is_its_kind(annotation, kind):
    assert P.kind_of(annotation) == kind


def test_a_page_is_checked_when_made_and_names_its_notebook():
    from hazardval.book.pipeline import Stage1Parameters, TheoryParameters

    with pytest.raises(HazardvalError, match=r"^notebook 03_stage1: parameter seeds must be an integer or null; "
                                             r"got 2\.5$"):
        Stage1Parameters(seeds=2.5)
    with pytest.raises(HazardvalError, match="notebook 01_theory: .*grid_size=30000"):
        TheoryParameters(grid_size=30000)
    page = Stage1Parameters(seeds=2, densities=[0.2])
    assert page.sweep.stage.densities == (0.2,) and list(page.sweep.stage.seeds) == [0, 1]
    assert page.non_default() == {"seeds": 2, "densities": [0.2]}


# --------------------------------------------------------------------------- before any kernel
@pytest.mark.parametrize("item, words", [
    ("03_stage1:seeds=2.5", ["parameter seeds must be an integer or null; got '2.5'"]),
    ("03_stage1:seeds=1e3", ["parameter seeds must be an integer or null; got '1e3'"]),
    ("03_stage1:seeds=-1", ["parameter seeds must be at least 1; got -1"]),
    ("03_stage1:seeds=010", ["got '010'"]),
    ("03_stage1:fresh=no", ["parameter fresh must be true or false; got 'no'"]),
    ("03_stage1:scenario=&a [*a]", ["parameter scenario must be a JSON object"]),
    ("03_stage1:scenario={\"horizon\": 99}", ["horizon must be an integer <= 12"]),
    ("03_stage1:scenario={\"connectivity\": 8, \"horizon\": 9}",
     ["11,965,435 sets", '-p 03_stage1:limits={"sets": "12000000"}']),
    ("03_stage1:objectives=nope", ["objective"]),
    ("03_stage1:confidence=1.5", ["parameter confidence must be in (0, 1)"]),
    ("03_stage1:data_dir=/tmp", ["data_dir must be a folder inside book/"]),
    ("01_theory:grid_size=30000", ["grid_size=30000", "use a smaller grid"]),
    ("02_case_study:seeds=-2", ["parameter seeds must be at least 0"]),
    # seeds the report's control sweeps and the calibration's robustness sweeps refuse (they failed in a cell)
    ("05_reproduction_report:stage2_seeds=1", ["parameter stage2_seeds must be an integer >= 2; got 1"]),
    ("06_calibration:robustness_seeds_stage1=1", ["parameter robustness_seeds_stage1 must be at least 2; got 1"]),
    # each value below passed the check and then failed in a cell (a probe of every page's edge values)
    ("05_reproduction_report:high_fraction=2", ["high_fraction must be in [0.0, 1.0]; got 2.0"]),
    ("05_reproduction_report:min_reduction=-1", ["min_reduction must be in [0.0, 1.0]; got -1.0"]),
    ("01_theory:prelec_alphas=[0]", ["prelec_alphas[0] must be in (0.0, inf); got 0.0"]),
    ("01_theory:alpha_min=0", ["alpha_min must be in (0.0, inf); got 0.0"]),
    ("01_theory:alpha_max=0.1", ["alpha_max must be in [0.2, inf); got 0.1"]),
    ("01_theory:eta_max=0", ["eta_max must be in (0.0, inf); got 0.0"]),
    ("01_theory:eta_min=9", ["eta_max must be in [9.0, inf); got 8.0"]),
    ("01_theory:frontier_alphas=[0]", ["frontier_alphas[0] must be in (0.0, inf)"]),
    ("01_theory:frontier_etas=[-1]", ["frontier_etas[0] must be in [0.0, inf); got -1.0"]),
    ("01_theory:concept_deployments=41", ["concept_deployments must be an integer <= 40; got 41"]),
    ("02_case_study:shannon_causes=foo", ["shannon_causes must hold causes among hazard, malfunction, both"]),
    ("02_case_study:sources=foo", ["objective must be one of", "got 'foo'"]),
    ("03_stage1:conservative_risk_fraction=0.95", ["conservative_risk_fraction must be in (0, "
                                                   "aggressive_risk_fraction); got 0.95"]),
    ("03_stage1:objectives=behavioral(alpha=0.8,eta=2),risk_penalized(eta=2)",
     ["objectives must include the risk reference of Fig. 5(b), shannon or behavioral(alpha=1,eta=0)"]),
    ("03_stage1:objectives=shannon,risk_penalized(eta=2)",
     ["objectives must include a Behavioral objective with beta = 1"]),
    ("06_calibration:budget=1", ["validate must be an integer <= 1; got 16"]),
])
def test_bad_values_fail_in_the_parent_before_any_kernel(tmp_path, capsys, monkeypatch, item, words):
    def no_kernel(*args, **kwargs):
        raise AssertionError("a notebook started")

    monkeypatch.setattr(rp, "run_notebook", no_kernel)
    root = tmp_path / "repo"
    shutil.copytree(NOTEBOOKS, root / "notebooks")
    (root / "book").mkdir()
    shutil.copy2(REPO / "_config.yml", root / "_config.yml")
    start = time.monotonic()
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--root", str(root), "--no-build", "--no-progress", "--only", item.split(":")[0], "-p", item])
    assert time.monotonic() - start < 120
    assert done.value.code == 2
    err = capsys.readouterr().err
    line = H.one_line_error_text(err, *words)
    assert "YAML" not in line
    assert sorted(p.name for p in root.iterdir()) == ["_config.yml", "book", "notebooks"]
    assert list((root / "book").iterdir()) == []


def test_the_seed_counts_a_page_refuses_are_those_its_sweeps_refuse():
    # The page's rule is the functions' own: one seed fails in them (deep in a cell, before the check).
    from hazardval.study.controls import control_sweeps
    from hazardval.study.robustness import design_verdicts

    with pytest.raises(InputError, match="seeds_stage2 must be an integer >= 2"):
        control_sweeps(2, 1)
    with pytest.raises(InputError, match="seeds_stage1 must be an integer >= 2"):
        design_verdicts(None, seeds_stage1=1, engine=None)
    assert ReportParameters(stage1_seeds=2, stage2_seeds=2).stage2_seeds == 2


def test_the_same_values_pass_through_typed(tmp_path):
    plan = rp.make_plan(NOTEBOOKS, only=["03_stage1"], assignments=rp.parse_assignments(
        ["03_stage1:seeds=20", "03_stage1:data_dir=010", "03_stage1:structures=clustered",
         '03_stage1:scenario={"grid_size": 9}', "03_stage1:scheduler=null", "03_stage1:fresh=true"])).runs
    assert plan[0] == ("03_stage1", {"seeds": 20, "data_dir": "010", "structures": ["clustered"],
                                     "scenario": {"grid_size": 9}, "scheduler": None, "fresh": True})


# --------------------------------------------------------------------------- in the kernel
def _papermill(tmp_path, name, *args):
    output = tmp_path / f"{name}.ipynb"
    return subprocess.run([sys.executable, "-m", "papermill", str(NOTEBOOKS / f"{name}.ipynb"), str(output),
                           "--cwd", str(tmp_path), "--no-progress-bar", *args], env=H.env(), capture_output=True,
                          text=True, timeout=300), output


def _error_cell(output):
    notebook = nbformat.read(str(output), as_version=4)
    for cell in notebook.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                return cell.source, out
    return None, None


@pytest.mark.slow
@pytest.mark.parametrize("args, words", [
    (["-p", "seed", "2"], "notebook 03_stage1 has no parameter 'seed'; allowed: seeds"),  # misspelt
    (["-p", "seeds", "2.5"], "parameter seeds must be an integer or null; got 2.5"),
    (["-y", 'scenario: {"connectivity": 8, "horizon": 9}'], "11,965,435 sets"),  # too costly
])
def test_plain_papermill_stops_in_the_check_cell(tmp_path, args, words):
    start = time.monotonic()
    result, output = _papermill(tmp_path, "03_stage1", *args)
    assert time.monotonic() - start < 120  # no sweep ran
    assert result.returncode != 0
    source, error = _error_cell(output)
    assert source.startswith("from hazardval.book.pipeline import Stage1Parameters")
    assert error["ename"] == "InputError" and words in error["evalue"], error["evalue"]
    assert not (tmp_path / "data").exists()


def test_the_pipeline_runs_every_writer_before_its_readers():
    from hazardval.book.pipeline import PIPELINE

    for at, notebook in enumerate(PIPELINE):
        for path in notebook.reads:
            writers = [n.name for n in PIPELINE if path in n.writes]
            assert len(writers) == 1 and writers[0] in [n.name for n in PIPELINE[:at]], (notebook.name, path)


def test_a_page_is_made_from_the_names_papermill_injected_and_refuses_a_misspelt_one():
    from hazardval.book.pipeline import ExplorerParameters

    kernel = types.SimpleNamespace(user_ns_hidden={"In": [], "Out": {}})  # IPython's own names
    names = {**ExplorerParameters().values(), "get_ipython": lambda: kernel, "In": [], "Out": {}, "_i3": "x",
             "np": __import__("numpy"), "n_boot": 300}
    assert ExplorerParameters.from_names(names).non_default() == {"n_boot": 300}
    with pytest.raises(HazardvalError, match=r"^notebook 07_explorer has no parameter 'nboot'; allowed: data_dir, "):
        ExplorerParameters.from_names({**names, "nboot": 300})
    with pytest.raises(HazardvalError, match="parameter n_boot must be at least 1; got 0"):
        ExplorerParameters.from_names({**names, "n_boot": 0})
    del names["confidence"]
    with pytest.raises(HazardvalError, match="parameter confidence is not defined"):
        ExplorerParameters.from_names(names)


def test_a_stage_page_runs_the_sweep_it_checked_without_checking_or_parsing_again(tmp_path, monkeypatch):
    from hazardval.book.pipeline import Stage1Parameters
    from hazardval.experiments import sweep as S
    from hazardval.model import objectives as O

    facets = dict(seeds=2, structures=["uniform"], densities=[0.1], lethalities=[0.7], scenario=H.TINY,
                  objectives=["shannon", "behavioral(alpha=0.8,eta=2)"])
    calls = []
    for name in ("estimate_cost", "validate_stage"):
        real = getattr(S, name)
        monkeypatch.setattr(S, name, lambda *a, _real=real, _name=name, **k: calls.append(_name) or _real(*a, **k))
    parsed = []
    real_parse = O.parse_objective
    counting = lambda label: (parsed.append(label) if isinstance(label, str) else None) or real_parse(label)  # noqa: E731
    for module in (S, O, __import__("hazardval.experiments.schema", fromlist=["x"]),
                   __import__("hazardval.model.execution", fromlist=["x"])):
        monkeypatch.setattr(module, "parse_objective", counting)
    page = Stage1Parameters(**facets)
    assert calls == ["estimate_cost", "validate_stage"] and parsed == facets["objectives"]  # checked and parsed once
    calls.clear(), parsed.clear()
    ran = S.run_stage(page.sweep, data_dir=tmp_path / "a", workers=1)
    assert calls == [] and parsed == []  # the sweep runs as checked: no check, no label parsed again
    monkeypatch.undo()
    reference = S.run_stage("stage1", data_dir=tmp_path / "b", workers=1, profile=page.sweep.stage.profile, **facets)
    H.assert_same_dataset(ran, reference)
