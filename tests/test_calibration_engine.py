"""The calibration's engine and search space: runs skipped because they are identical, inert
readings never asked, one engine for every batch (the sweeps' run_tasks), the paper's tables in one place, a stale
shipped profile caught."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

import hazardval as hv
from hazardval.paper import PAPER_COLUMNS, PAPER_TABLES
from hazardval.study import calibration
from hazardval.experiments import run_sweep, stage
from hazardval.study.calibration import (
    COUNTERFACTUALS,
    SAME_RUNS,
    Engine,
    StaleProfileError,
    calibrate,
    evaluate_settings,
    inert_readings,
    run_sweeps,
    search_space,
    defaults_setting,
)
from hazardval.experiments.sweep import run_chunk
from hazardval.model.scenario import READINGS

TINY = dict(grid_size=9, deployments=12, density=0.15)
SINGLE = [{name: value} for name, (default, allowed) in READINGS.items() for value in allowed if value != default]


@pytest.mark.parametrize("changes", [{}] + SINGLE, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()) or "defaults")
def test_the_runs_skipped_as_identical_are_identical(changes):
    for structure in ("clustered", "frontier"):
        kwargs = {**TINY, "structure": structure, **changes}
        for label, same in SAME_RUNS.items():
            got = run_chunk(kwargs, (label, same), tuple(range(6)))
            np.testing.assert_array_equal(got[0], got[1])
    # ... and a pair that is not the same objective differs (the comparison can fail).
    got = run_chunk({**TINY, "structure": "clustered"}, ("behavioral(alpha=0.8,eta=2)", "risk_penalized(eta=2)"),
                    tuple(range(6)))
    assert not np.array_equal(got[0], got[1])


LABELS = ("shannon", "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)", "chance_constrained(delta=0.1)")


def _runs(**changes):
    return np.concatenate([run_chunk({**TINY, "structure": s, "horizon": 4, **changes}, LABELS, tuple(range(6)))
                           for s in ("clustered", "frontier")])


@pytest.mark.parametrize("name, value, live", [
    ("infeasible", "skip", {"start_in_path": True}),
    ("prior_safe", "protected", {"protected": "base_and_neighbours"}),
])
def test_inert_readings_are_inert_and_live_where_the_rule_says(name, value, live):
    inert_under = {"infeasible": {}, "prior_safe": {"protected": "base"}}[name]
    assert name in inert_readings({**defaults_setting(), **inert_under})
    np.testing.assert_array_equal(_runs(**inert_under), _runs(**inert_under, **{name: value}))
    assert name not in inert_readings({**defaults_setting(), **live})
    assert not np.array_equal(_runs(**live), _runs(**live, **{name: value}))


def test_self_avoidance_matters_even_with_stays():
    # Without moving back, a set such as {N, S} (through the start) cannot be entered at all.
    assert "self_avoiding" not in inert_readings(defaults_setting())
    assert not np.array_equal(_runs(), _runs(self_avoiding=True))


def test_the_search_asks_no_counterfactual_and_no_inert_reading():
    assert not set(COUNTERFACTUALS) & set(search_space())
    ds = calibrate(budget=20, seeds=2, batch=10, validate=2, workers=1, progress=False)
    for trial in ds.trial.values:
        setting = calibration.setting_of(ds, int(trial))
        hv.Scenario(**setting)
        for name in inert_readings(setting):
            assert setting[name] == defaults_setting()[name], (trial, name)
    # The readings that are not inert under our defaults are explored.
    assert set(ds["restart"].values) == {"end", "base"} and set(ds["protected"].values) >= {"base_and_neighbours"}


def test_the_engine_on_two_workers_gives_what_one_process_gives_and_what_run_sweep_gives():
    settings = {"a": {}, "b": {"restart": "base", "cluster_sigma": 2.0}, "c": {"prior": "density"}}
    with Engine(workers=1) as one, Engine(workers=2) as two:
        first = evaluate_settings(settings, 3, first_seed=5, engine=one)
        second = evaluate_settings(settings, 3, first_seed=5, engine=two)
        sweeps = {"s1": stage("stage1", seeds=(5, 6, 7), objectives=["shannon", "risk_penalized(eta=2)"],
                              scenario={"restart": "base"}),
                  "s2": stage("stage2", seeds=2, objectives=["shannon"], structures=["uniform"])}
        batched = run_sweeps(sweeps, engine=two)
    for key in settings:
        np.testing.assert_array_equal(first[key], second[key])
    # The means are the plain means of the Table 2 methods' runs.
    plain = run_sweep(stage("stage1", seeds=(5, 6, 7), objectives=list(PAPER_TABLES["stage1"]),
                            scenario={"restart": "base", "cluster_sigma": 2.0}), workers=1, progress=False)
    for r, label in enumerate(PAPER_TABLES["stage1"]):
        for c, metric in enumerate(PAPER_COLUMNS):
            assert first["b"][r, c] == pytest.approx(float(plain[metric].sel({plain[metric].dims[3]: label}).mean()),
                                                     abs=1e-12)
    for key, sweep in sweeps.items():
        alone = run_sweep(sweep, workers=1, progress=False)
        for metric in hv.METRICS:
            np.testing.assert_array_equal(batched[key][metric].values, alone[metric].values)


# ----------------------------------------------------------------------------- the paper's tables
_PAPER = Path("/work/shared/paper/paper.tex")
_SPEC = Path("/work/shared/SPEC.md")


def _tex_rows(label):
    text = _PAPER.read_text()
    block = text[text.index(f"\\label{{tab:{label}}}"):]
    block = block[block.index("\\midrule"):block.index("\\bottomrule")]
    return [[float(v) for v in re.findall(r"&\s*([0-9.]+)", line)] for line in block.splitlines() if "&" in line]


@pytest.mark.skipif(not _PAPER.exists(), reason="the paper's source is not on this machine")
def test_the_paper_tables_are_the_papers_latex():
    for stage_name, label in (("stage1", "stage1"), ("stage2", "stage2")):
        assert [list(row) for row in PAPER_TABLES[stage_name].values()] == _tex_rows(label)


@pytest.mark.skipif(not _SPEC.exists(), reason="the specification is not on this machine")
def test_the_paper_tables_are_the_specs_list():
    text = _SPEC.read_text()
    first = text[text.index("Stage 1 (Entropy"):]
    parts = {"stage1": first[first.index("\n") + 1:first.index("Stage 2:")],
             "stage2": first[first.index("Stage 2:") + len("Stage 2:"):]}
    for stage_name, part in parts.items():
        rows = [[float(v) for v in re.findall(r"\d+\.\d+", row)][-6:] for row in part.split("|")]
        assert rows[:len(PAPER_TABLES[stage_name])] == [list(row) for row in PAPER_TABLES[stage_name].values()]


def test_the_calibration_uses_the_one_copy_of_table_2():
    assert calibration.TABLE2 is PAPER_TABLES["stage1"] and calibration.TABLE2_COLUMNS is PAPER_COLUMNS


# ----------------------------------------------------------------------------- a stale profile
@pytest.fixture(scope="module")
def tiny_calibration():
    return calibrate(budget=4, seeds=2, batch=2, validate=2, workers=1, progress=False)


def _record(dataset, search_result, **environment):
    attrs = dataset.attrs
    return {"setting": {}, "provenance": {"arguments": {"budget": attrs["budget"], "seeds": attrs["seeds"],
                                                        "seed": attrs["sampler_seed"], "validate": attrs["validated"]},
                                          "environment": {**json.loads(attrs["environment"]), **environment},
                                          "search_result": search_result}}


def test_a_stale_profile_fails_loudly_naming_the_differing_settings(tiny_calibration, monkeypatch):
    from hazardval.experiments import profiles

    found = calibration._jsonable(calibration.setting_of(tiny_calibration, tiny_calibration.attrs["best_trial"]))
    monkeypatch.setattr(profiles, "_record", lambda name: _record(tiny_calibration, found))
    assert calibration.check_profile(tiny_calibration) is True
    assert calibration.profile_status(tiny_calibration).reproduced
    stale = {**found, "cluster_sigma": found["cluster_sigma"] + 1e-12, "restart": "base" if found["restart"] == "end"
             else "end"}
    monkeypatch.setattr(profiles, "_record", lambda name: _record(tiny_calibration, stale, numpy_simd_found="X86_V4"))
    with pytest.raises(StaleProfileError, match=r"found another setting.*cluster_sigma: shipped .*restart: shipped"
                                                r".*numpy_simd_found: recorded X86_V4, here ") as error:
        calibration.check_profile(tiny_calibration)
    assert "frontier_width" not in str(error.value) and "numba" not in str(error.value)
    status = calibration.profile_status(tiny_calibration)  # what the book shows instead of stopping
    assert not status.reproduced and set(status.differences) == {"cluster_sigma", "restart"}
    assert status.differences["cluster_sigma"] == (stale["cluster_sigma"], found["cluster_sigma"])
    assert set(status.environment) == {"numpy_simd_found"}
    # Made with other arguments than the recorded command: nothing to compare.
    other = _record(tiny_calibration, stale)
    other["provenance"]["arguments"]["budget"] = 500
    monkeypatch.setattr(profiles, "_record", lambda name: other)
    assert calibration.check_profile(tiny_calibration) is False
    assert "other arguments" in calibration.status_line(calibration.profile_status(tiny_calibration))


def test_the_shipped_profile_records_its_command_and_full_result():
    from hazardval.experiments.profiles import profile_provenance, profile_setting

    provenance = profile_provenance("calibrated")
    arguments = provenance["arguments"]
    assert provenance["command"] == calibration.profile_command(arguments)
    assert set(provenance["search_result"]) == set(search_space())
    result = provenance["search_result"]
    hv.Scenario(**result)
    # The profile's setting is the result without its defaults' values and inert readings.
    for name, value in profile_setting("calibrated").items():
        assert json.dumps(result[name]) == json.dumps(value)
        assert name not in inert_readings(result)


@pytest.mark.slow
def test_the_shipped_profile_is_what_its_recorded_command_finds_on_two_workers():
    arguments = calibration.recorded_arguments()
    dataset = calibrate(**arguments, workers=2, progress=False)
    assert calibration.check_profile(dataset) is True


@pytest.mark.slow
def test_the_calibration_on_a_dask_cluster_is_the_local_one():
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    args = dict(budget=6, seeds=3, batch=3, validate=2, progress=False)
    local = calibrate(**args, workers=1)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        remote = calibrate(**args, scheduler=cluster.scheduler_address)
    for name in local.data_vars:
        np.testing.assert_array_equal(local[name].values, remote[name].values)
    assert local.attrs["best_trial"] == remote.attrs["best_trial"]


def _worker_pid(*args):
    return np.array([os.getpid()])


@pytest.mark.slow
def test_the_engine_keeps_one_pool_of_workers_for_every_batch_and_closes_it(monkeypatch):
    from hazardval.experiments import sweep

    monkeypatch.setattr(sweep, "run_chunk", _worker_pid)  # what each task runs: it reports its process
    tasks = [(i, ({}, ("shannon",), (i,))) for i in range(6)]
    with Engine(workers=2) as engine:
        batches = []
        for _ in range(3):
            pids = {}
            engine.run(tasks, lambda item, result: pids.__setitem__(item, int(result[0])))
            batches.append(set(pids.values()))
        pool = engine._pool
        workers = list(pool._processes.values())
    # Every batch ran in the processes of the one pool (under load one worker may take a whole batch,
    # so batches need not share a process with each other: they must share the pool).
    pool_pids = {process.pid for process in workers}
    assert len(pool_pids) <= 2 and os.getpid() not in pool_pids
    assert all(batch and batch <= pool_pids for batch in batches)
    for process in workers:
        process.join(timeout=60)
        assert not process.is_alive()
