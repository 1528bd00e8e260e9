"""One name per concept, one error hierarchy, a light core (issue: review points 11-13).

- the objective API under one name per concept, and no deprecation shim left;
- every exception class the package defines derives from :class:`hazardval.HazardvalError`;
  input errors are ValueErrors, I/O, cluster and build errors are not;
- ``import hazardval`` loads neither pandas, xarray, dask nor the analysis and book
  layers, nor needs PyYAML (only the book imports it), and the core runs without dask's
  cluster (slow tier: fresh interpreters).
"""

from __future__ import annotations

import importlib
import inspect
import json
import pkgutil
import re
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

import hazardval as hv
from hazardval import errors
from hazardval.experiments import files
from hazardval.experiments.stages import stage

import sweep_helpers as H

REPO = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- names
def test_objective_api_has_one_name_per_concept():
    chosen = hv.make_objective("behavioral", alpha=0.8, eta=2)
    assert isinstance(chosen, hv.Objective) and chosen.family == "behavioral"
    assert chosen.label == "behavioral(alpha=0.8,eta=2)"
    assert hv.parse_objective("behavioral(eta=2,alpha=0.8)") == chosen
    from hazardval.model import objectives

    for module in (hv, objectives):  # the names of a release that never was are gone
        for old in ("Method", "method", "parse_method"):
            assert not hasattr(module, old), (module.__name__, old)
    with pytest.raises(AttributeError):
        hv.no_such_name  # noqa: B018 - the lazy __getattr__ still refuses unknown names


def test_no_deprecation_shim_is_left():
    sources = sorted((REPO / "hazardval").rglob("*.py"))
    assert len(sources) > 40 and not (REPO / "hazardval" / "_deprecated.py").exists()
    assert [p.name for p in sources if "DeprecationWarning" in p.read_text(encoding="utf-8")] == []


def test_analysis_speaks_of_objectives():
    from hazardval import analysis
    from hazardval.book.reproduce import PAGES
    from test_analysis import make

    ds = make({"shannon": {}, "risk_penalized(eta=1)": {}})
    table = analysis.aggregate(ds, ["shannon"], n_boot=20)
    assert table.index.name == "objective" and list(table.index) == ["shannon"]
    assert analysis.frontier_membership(ds).columns[0] == "structure"
    assert "objective" in analysis.frontier_membership(ds) and "method" not in analysis.frontier_membership(ds)
    with pytest.raises(TypeError):
        analysis.aggregate(ds, methods=["shannon"], n_boot=20)
    assert not hasattr(analysis, "method_labels")
    for notebook, new_key in (("02_case_study", "shannon_objective"), ("02_case_study", "behavioral_objective"),
                              ("01_theory", "source_objective")):
        assert new_key in PAGES[notebook].kinds()


def test_stage_facet_objectives():
    new = stage("stage1", objectives=["shannon", "risk_penalized(eta=2)"], seeds=2)
    assert new.objectives == ("shannon", "risk_penalized(eta=2)") and not hasattr(new, "methods")
    with pytest.raises(errors.InputError, match="stage overrides must be among .*; got methods"):
        stage("stage1", methods=["shannon"], seeds=2)


def test_the_sweep_notebooks_take_objectives():
    from hazardval.book.reproduce import PAGES

    for name in ("01_theory", "03_stage1", "04_stage2"):
        declared = PAGES[name].kinds()
        assert "objectives" in declared and "methods" not in declared, name


def test_cli_objective(capsys):
    args = ["run", "--seeds", "2", "--set", "grid_size=5", "--set", "deployments=2", "--workers", "1"]
    new = H.run_cli_in_process([*args, "--objective", "shannon", "--objective", "risk_penalized(eta=2)"], capsys)
    assert new.returncode == 0, new.stderr
    rows = new.stdout.strip().splitlines()  # the header, its index line, one row per objective
    assert len(rows) == 4 and rows[2].startswith("Shannon ") and rows[3].startswith("Risk-pen. Shannon (η=2) ")
    assert "deprecated" not in new.stderr
    H.one_line_error(H.run_cli_in_process([*args, "--method", "shannon"], capsys), "No such option '--method'")
    helped = H.run_cli_in_process(["run", "--help"], capsys)
    assert "--objective" in helped.stdout and "--method" not in helped.stdout


def test_no_two_classes_or_modules_share_a_name():
    modules = _all_modules()
    leaves = [m.__name__.rsplit(".", 1)[1] for m in modules if "." in m.__name__ and not hasattr(m, "__path__")]
    assert len(leaves) == len(set(leaves)), sorted(n for n in leaves if leaves.count(n) > 1)
    classes = {}
    for module in modules:
        for name, value in vars(module).items():
            if inspect.isclass(value) and value.__module__ == module.__name__:
                classes.setdefault(name, set()).add(module.__name__)
    assert {name: where for name, where in classes.items() if len(where) > 1} == {}


# --------------------------------------------------------------------------- errors
def _all_modules():
    import hazardval

    out = [hazardval]
    for info in pkgutil.walk_packages(hazardval.__path__, "hazardval."):
        # hazardval.examples holds objective files: importing one registers its objective for the whole process
        # (tests/test_own_objective.py loads and checks them, and undoes the registration).
        if info.name.endswith("__main__") or info.name.startswith("hazardval.examples."):
            continue
        out.append(importlib.import_module(info.name))
    return out


def test_every_error_class_of_the_package_is_a_hazardval_error():
    found = [value for module in _all_modules() for value in vars(module).values()
             if inspect.isclass(value) and issubclass(value, BaseException) and value.__module__.startswith("hazardval")]
    assert len(found) >= 12, found  # the walk did find them (errors.py alone has 5)
    outside = [c.__qualname__ for c in found if not issubclass(c, errors.HazardvalError)]
    assert outside == []


def test_input_errors_are_value_errors_and_io_errors_are_not(tmp_path):
    assert not issubclass(errors.HazardvalError, ValueError)
    with pytest.raises(ValueError):  # a bad parameter, from the real check
        hv.Scenario(grid_size=-1)
    # A real I/O refusal: the output is a folder. `except ValueError` must not catch it.
    with pytest.raises(errors.OutputError) as refused:
        try:
            files.check_writable(tmp_path)
        except ValueError:  # noqa: TRY302 - the point: this handler must not see it
            pytest.fail("an output error was caught as a ValueError")
    assert isinstance(refused.value, OSError) and not isinstance(refused.value, ValueError)
    from hazardval.book.build import BookBuildError
    from hazardval.book.pdf import PdfBuildError
    from hazardval.book.reproduce import NotebookFailed
    from hazardval.experiments.backends import DaskError
    from hazardval.experiments.sweep import CheckpointError

    for cls in (files.WriteError, files.LockedError, CheckpointError):
        assert issubclass(cls, errors.OutputError) and not issubclass(cls, ValueError), cls
    assert issubclass(DaskError, errors.ClusterError) and not issubclass(DaskError, ValueError)
    for cls in (BookBuildError, PdfBuildError, NotebookFailed):
        assert issubclass(cls, errors.BuildError) and not issubclass(cls, ValueError), cls


def test_cli_prints_the_remedy_on_the_same_line(capsys, monkeypatch):
    import hazardval.cli as cli

    def refuse(*args, **kwargs):
        raise errors.OutputError("out x.nc is in use\nby another process", remedy="wait for it")

    monkeypatch.setattr("hazardval.experiments.sweep.run_sweep", refuse)
    with pytest.raises(SystemExit) as done:
        cli.main(["run", "--seeds", "1"])
    assert done.value.code == 2
    assert capsys.readouterr().err.strip().splitlines() == ["hazardval: error: out x.nc is in use; wait for it"]


# --------------------------------------------------------------------------- a light core
def _fresh(code):
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=H.env(), capture_output=True,
                            text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_only_the_book_imports_pyyaml():
    # PyYAML is the extra [book]'s (the _toc.yml, CITATION.cff); dask, a core dependency, requires it itself.
    importers = sorted(str(p.relative_to(REPO)) for p in (REPO / "hazardval").rglob("*.py")
                       if re.search(r"^\s*(import yaml|from yaml )", p.read_text(encoding="utf-8"), re.M))
    assert importers and all(p.startswith("hazardval/book/") for p in importers), importers
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert not any(d.lower().startswith("pyyaml") for d in extras["dependencies"])
    assert any(d.lower().startswith("pyyaml") for d in extras["optional-dependencies"]["book"])


@pytest.mark.slow  # a fresh interpreter
def test_import_hazardval_is_light():
    out = _fresh("""
        import json, sys
        sys.modules["yaml"] = None  # PyYAML not installed: importing it raises ImportError
        import hazardval as hv
        heavy = ("pandas", "xarray", "dask", "distributed", "hazardval.analysis", "hazardval.book",
                 "hazardval.experiments")
        before = sorted(m for m in sys.modules if m.split(".")[0] in heavy or m.startswith(heavy))
        hv.candidate_paths  # the lazy re-export loads its layer on first use
        print(json.dumps([before, "hazardval.analysis.paths" in sys.modules]))
    """)
    loaded, lazy_loaded = json.loads(out)
    assert loaded == [] and lazy_loaded


@pytest.mark.slow  # a fresh interpreter
def test_the_core_and_local_sweeps_run_without_distributed_or_scipy(tmp_path):
    # dask's small core is a dependency (dask.utils reads and prints the cost limits' sizes);
    # the cluster (distributed) and the search (scipy) are the extras [dask] and [calibrate].
    out = _fresh(f"""
        import json, sys
        for name in ("distributed", "scipy", "scipy.stats"):
            sys.modules[name] = None  # "not installed": importing it raises ImportError
        import hazardval as hv
        from hazardval.errors import ClusterError, HazardvalError
        from hazardval.experiments import load_dataset, run_sweep, stage
        from hazardval.study.calibration import calibrate

        run = hv.simulate(hv.Scenario(grid_size=7, deployments=2), "shannon", 0)
        sweep = stage("stage1", seeds=2, objectives=["shannon"], scenario={{"grid_size": 7, "deployments": 2}})
        run_sweep(sweep, out={str(tmp_path / "x.nc")!r}, workers=1, progress=False)
        ds = load_dataset({str(tmp_path / "x.nc")!r})
        try:
            run_sweep(sweep, scheduler="tcp://127.0.0.1:1", progress=False)
        except ClusterError as error:
            cluster = error.one_line()
        try:
            calibrate(budget=1, seeds=1, progress=False)
        except HazardvalError as error:
            search = error.one_line()
        print(json.dumps([float(run.metrics["losses"]) >= 0, dict(ds.sizes), cluster, search]))
    """)
    simulated, sizes, cluster, search = json.loads(out)
    assert simulated and sizes["objective"] == 1 and sizes["seed"] == 2
    assert "\n" not in cluster and "pip install 'hazardval[dask]'" in cluster
    assert "\n" not in search and "pip install 'hazardval[calibrate]'" in search
