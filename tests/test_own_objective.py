"""Objectives of one's own, from a file (the chapter "Bring your own objective", 08_your_objective).

- Each bad input stops in one line naming it before any sweep: a missing, non-.py, unreadable
  file; one that raises on import; a label not registered (the line lists what is); a score
  numba cannot compile; objectives from a file on a dask scheduler.
- Objectives from a file reach local workers, forked or spawned, with the numbers of an
  in-process run.
- The worked example's score is its closed form and keeps the registry's contract.
- New objectives run beside a finished sweep and merged into it are bit for bit those of
  one sweep of every objective, on Stage 1 and on Stage 2.
- The quick book's page holds the worked example's objectives (slow tier).
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import numba
import pytest

import hazardval as hv
from hazardval.errors import InputError
from hazardval.experiments import run_sweep, stage
from hazardval.experiments.beside import run_beside
from hazardval.experiments.stages import STAGE1_OBJECTIVES, STAGE2_OBJECTIVES
from hazardval.model import objective_files
from hazardval.model.objective_files import EXAMPLE, load_objective_file

import sweep_helpers as H

NOTEBOOK = "08_your_objective"
LABELS = ["quadratic_penalty(eta=2)", "quadratic_penalty(eta=3)"]

# A second family, as a reader's own file would register it (a CVaR-style tail penalty).
TAIL_FILE = '''
import hazardval
from hazardval.model.objectives import nonnegative, probability

LABELS = ("tail_penalty(eta=4,level=0.5)",)


@hazardval.register("tail_penalty", information="shannon", parameters={"eta": nonnegative, "level": probability})
def tail_penalty(information, failure_risk, params):
    excess = failure_risk - params[1]
    return information - params[0] * (excess if excess > 0.0 else 0.0)
'''


@pytest.fixture(autouse=True)
def restored_registry():
    """Each test's registrations are undone after it (the registry is global to the process)."""
    with objective_files.registry_kept():
        yield


def _chosen(objective_file=None, objectives=None, scheduler=None):
    from hazardval.book.own_objective_page import chosen_objectives

    return chosen_objectives(objective_file, objectives, scheduler)


def _one_line(error) -> str:
    text = str(error.value)
    assert "\n" not in text and "Traceback" not in text, text
    return text


# --------------------------------------------------------------------------- the error lines
def test_a_missing_file_a_non_python_file_and_a_folder_are_refused_in_one_line(tmp_path):
    (tmp_path / "notes.txt").write_text("x = 1\n")
    (tmp_path / "folder.py").mkdir()
    for path, words in ((tmp_path / "nope.py", "does not exist"), (tmp_path / "notes.txt", "is not a .py file"),
                        (tmp_path / "folder.py", "is not a regular file")):
        with pytest.raises(InputError) as error:
            _chosen(str(path))
        line = _one_line(error)
        assert line.startswith("parameter objective_file:") and path.name in line and words in line, line


def test_an_unreadable_file_is_refused_in_one_line(tmp_path, monkeypatch):
    path = tmp_path / "secret.py"
    path.write_text("x = 1\n")
    opened = Path.open

    def refused(self, *args, **kwargs):  # root reads a file of mode 000, so the refusal is the operating system's
        if self == path:
            raise PermissionError(13, "Permission denied", str(self))
        return opened(self, *args, **kwargs)

    monkeypatch.setattr(Path, "open", refused)
    with pytest.raises(InputError) as error:
        _chosen(str(path))
    assert "cannot be read (Permission denied)" in _one_line(error) and "secret.py" in _one_line(error)


def test_a_file_that_raises_on_import_is_named_with_its_exception(tmp_path):
    path = tmp_path / "broken.py"
    path.write_text("import hazardval\nrate = 1 / 0\n")
    with pytest.raises(InputError) as error:
        _chosen(str(path))
    assert _one_line(error) == "objective_file broken.py raised on import: ZeroDivisionError: division by zero"
    path.write_text("x = 1\n")  # a file that registers nothing
    with pytest.raises(InputError) as error:
        load_objective_file(tmp_path / "broken.py")
    assert "broken.py registers no objective" in _one_line(error)


def test_a_label_not_registered_lists_the_registered_objectives():
    with pytest.raises(InputError) as error:
        _chosen(None, ["quadratic(eta=2)"])
    line = _one_line(error)
    assert line.startswith("parameter objectives: objective must be one of"), line
    for name in ("'shannon'", "'behavioral'", "'risk_penalized'", "'chance_constrained'", "'quadratic_penalty'"):
        assert name in line, line
    assert "got 'quadratic'" in line


def test_a_score_numba_cannot_compile_is_refused_at_registration(tmp_path):
    if numba.config.DISABLE_JIT:
        pytest.skip("NUMBA_DISABLE_JIT=1 compiles nothing, so no score can fail to compile here; "
                    "the JIT-on tiers run this test")
    path = tmp_path / "typo.py"
    path.write_text("import hazardval\n\n@hazardval.register('typo_score', information='shannon')\n"
                    "def typo_score(information, failure_risk, params):\n"
                    "    return information - failure_risk.squared\n")
    with pytest.raises(InputError) as error:
        _chosen(str(path), ["typo_score"])
    assert _one_line(error) == ("objective_file typo.py: objective typo_score: its score does not compile under numba "
                                "(Unknown attribute 'squared' of type float64)")
    assert "typo_score" not in hv.OBJECTIVES


def test_the_command_line_refuses_a_bad_file_before_any_kernel(tmp_path, capsys):
    import shutil

    repo, root = Path(__file__).resolve().parents[1], tmp_path / "repo"
    shutil.copytree(repo / "notebooks", root / "notebooks")
    (root / "book").mkdir()
    shutil.copy2(repo / "_config.yml", root / "_config.yml")
    result = H.run_cli_in_process(["reproduce", "--root", str(root), "--only", NOTEBOOK, "--no-build",
                                   "-p", f"{NOTEBOOK}:objective_file={tmp_path / 'absent.py'}"], capsys)
    H.one_line_error(result, f"notebook {NOTEBOOK}: parameter objective_file:", "absent.py", "does not exist")
    result = H.run_cli_in_process(["reproduce", "--root", str(root), "--only", NOTEBOOK, "--no-build",
                                   "-p", f'{NOTEBOOK}:objectives=["nope(eta=1)"]'], capsys)
    H.one_line_error(result, "parameter objectives: objective must be one of", "'quadratic_penalty'", "got 'nope'")


def test_a_relative_file_on_the_command_line_is_passed_on_absolute(tmp_path, monkeypatch):
    from hazardval.book.parameters import absolute_file

    monkeypatch.chdir(tmp_path)
    assert absolute_file("objective_file", "my.py") == str(tmp_path / "my.py")
    assert absolute_file("data_dir", "data") == "data"


# --------------------------------------------------------------------------- workers and dask
def _sweep_of(labels, seeds=3):
    return stage("stage1", seeds=seeds, objectives=labels, scenario={"deployments": 6})


def test_local_worker_processes_give_the_in_process_numbers(tmp_path):
    path = tmp_path / "tail.py"
    path.write_text(TAIL_FILE)
    labels = _chosen(str(path), None) + ["shannon"]
    assert labels == ["tail_penalty(eta=4,level=0.5)", "shannon"]
    alone = run_sweep(_sweep_of(labels, seeds=4), workers=1, progress=False, seeds_per_chunk=2)
    pooled = run_sweep(_sweep_of(labels, seeds=4), workers=2, progress=False, seeds_per_chunk=2)
    H.assert_same_dataset(alone, pooled)


def test_a_spawned_worker_loads_the_file_before_its_first_task(tmp_path):
    """A spawned worker (the default off Linux) starts without the parent's registrations: the pool's
    initializer loads the files the parent loaded."""
    from hazardval.experiments.backends import start_worker
    from hazardval.experiments.sweep import run_chunk, scenario_settings

    path = tmp_path / "tail.py"
    path.write_text(TAIL_FILE)
    labels = tuple(_chosen(str(path), None))
    settings = scenario_settings(_sweep_of(list(labels)))[0]
    here = run_chunk(settings, labels, (0, 1))
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=context, initializer=start_worker,
                             initargs=(os.getpid(), objective_files.loaded_files())) as pool:
        there = pool.submit(run_chunk, settings, labels, (0, 1)).result(timeout=300)
    assert np.array_equal(here.view(np.uint64), there.view(np.uint64))
    with ProcessPoolExecutor(1, mp_context=context) as pool:  # without the initializer: the label is unknown
        with pytest.raises(InputError, match="objective must be one of"):
            pool.submit(run_chunk, settings, labels, (0,)).result(timeout=300)


def test_dask_is_refused_for_objectives_from_a_file_in_one_line_before_connecting():
    labels = _chosen()
    with pytest.raises(InputError) as error:  # nothing listens there: a connection attempt would fail otherwise
        run_sweep(_sweep_of(labels), scheduler="tcp://127.0.0.1:9", progress=False)
    assert _one_line(error) == ("objective quadratic_penalty(eta=2) is registered from the file quadratic_penalty.py, "
                                "which the dask workers of tcp://127.0.0.1:9 do not load; run it with local workers "
                                "(no scheduler)")
    with pytest.raises(InputError, match="dask workers of tcp://127.0.0.1:9 do not load"):
        _chosen(None, None, "tcp://127.0.0.1:9")  # the page refuses it among its parameter checks


# --------------------------------------------------------------------------- the worked example
def test_the_worked_example_is_its_closed_form_and_keeps_the_contract():
    import test_objective_contract as contract

    _chosen()
    information = np.array([0.0, 0.5, 3.0, 12.0])[:, None]
    risk = np.linspace(0.0, 1.0, 11)[None, :]
    for eta in (0.0, 2.0, 3.0, 8.5):
        np.testing.assert_allclose(hv.evaluate(f"quadratic_penalty(eta={eta})", information + 0 * risk, risk + 0 *
                                               information), information - eta * risk ** 2, rtol=0, atol=1e-15)
    for m in contract.contract_methods({"quadratic_penalty": hv.OBJECTIVES["quadratic_penalty"]}):
        for check in (contract.check_value_at_most_information, contract.check_penalty_never_decreases,
                      contract.check_plan_matches_brute_force, contract.check_label_round_trips,
                      contract.check_naive_counterpart):
            check(m)


def test_the_default_labels_are_the_examples():
    assert _chosen() == LABELS
    assert _chosen(str(EXAMPLE), ["quadratic_penalty(eta=3.0)"]) == ["quadratic_penalty(eta=3)"]


# --------------------------------------------------------------------------- merged = joint
@pytest.mark.parametrize("name, paper, seeds", [("stage1", STAGE1_OBJECTIVES[:8], 4),
                                                ("stage2", STAGE2_OBJECTIVES[:4], 2)])
def test_objectives_run_beside_a_sweep_are_bit_identical_to_one_joint_sweep(name, paper, seeds):
    labels = _chosen()
    scenario = {"deployments": 8}
    joint = run_sweep(stage(name, seeds=seeds, objectives=[*paper, *labels], scenario=scenario), workers=1,
                      progress=False)
    merged = run_beside(run_sweep(stage(name, seeds=seeds, objectives=list(paper), scenario=scenario), workers=1,
                                  progress=False), labels, workers=1)
    assert list(merged["objective"].values) == list(joint["objective"].values)
    for coordinate in ("family", "alpha", "eta", "delta", "beta"):
        np.testing.assert_array_equal(merged[coordinate].values, joint[coordinate].values)
    for variable in joint.data_vars:
        a, b = merged[variable].values, joint[variable].values
        assert a.dtype == b.dtype and np.array_equal(a.view(np.uint64), b.view(np.uint64)), variable
    assert run_beside(merged, labels) is merged  # nothing new: not run again


# --------------------------------------------------------------------------- the built page
@pytest.mark.slow
def test_the_quick_books_page_shows_the_worked_examples_objectives(quick_book):
    import html as markup
    import re

    root, html = quick_book
    page = markup.unescape(re.sub(r"<[^>]+>", "", (html / f"{NOTEBOOK}.html").read_text()))  # the text read
    for label in LABELS:
        assert label in page
    assert ("hazardval reproduce --only 08_your_objective -p '08_your_objective:objective_file=my.py' "
            """-p '08_your_objective:objectives=["my_penalty(eta=3)"]'""") in page
    assert "hazardval/examples/quadratic_penalty.py" in page


def test_the_commands_check_leaves_the_registry_as_it_was():
    """The command checks the page's file in its own process; the objectives are the kernel's to register."""
    from hazardval.book import reproduce

    before = dict(hv.OBJECTIVES)
    plan = reproduce.make_plan(Path(__file__).resolve().parents[1] / "notebooks", only=[NOTEBOOK])
    assert [name for name, _ in plan.runs] == [NOTEBOOK]
    assert hv.OBJECTIVES == before
