"""The experiments layer: dataset schema, determinism across backends, checkpoints,
resume after SIGKILL, and a dask worker lost in the middle of a sweep.

Expected values come from the single-run API (``hazardval.simulate``), an independent
path through the package; datasets of different backends must agree bit for bit
(only the provenance attributes in ``VOLATILE_ATTRS`` may differ).
"""

from __future__ import annotations

import datetime
import importlib.metadata
import json
import math
import os
import re
import signal
import subprocess
import threading
import time

import numpy as np
import pytest
import xarray as xr

import hazardval
from hazardval.experiments import sweep as experiments
from hazardval.experiments import VOLATILE_ATTRS, fingerprint, load_dataset, run_sweep
from hazardval.experiments.checkpoint import CheckpointStore
from hazardval.experiments.stages import stage

import sweep_helpers as H
from naive import METRICS as METRIC_NAMES  # tests/naive.py: written out from the paper

SCHEMA_METHODS = ["shannon", "behavioral(alpha=0.8,eta=2)", "risk_penalized(eta=2)",
                  "chance_constrained(delta=0.35)", "behavioral(alpha=0.5,eta=0)"]
# objective, alpha, eta, delta, beta -- written out by hand (NaN where unused).
NAN = math.nan
SCHEMA_COORDS = {
    "shannon": ("shannon", NAN, NAN, NAN, NAN),
    "behavioral(alpha=0.8,eta=2)": ("behavioral", 0.8, 2.0, NAN, 1.0),
    "risk_penalized(eta=2)": ("risk_penalized", NAN, 2.0, NAN, NAN),
    "chance_constrained(delta=0.35)": ("chance_constrained", NAN, NAN, 0.35, NAN),
    "behavioral(alpha=0.5,eta=0)": ("behavioral", 0.5, 0.0, NAN, 1.0),
}


def tiny(seeds=3, objectives=SCHEMA_METHODS, **scenario):
    return stage("stage1", seeds=seeds, objectives=objectives, scenario={**H.TINY, **scenario})


def _same(a, b):
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


# --------------------------------------------------------------------------- schema
@pytest.fixture(scope="module")
def schema_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("schema") / "tiny.nc"
    sweep = stage("stage1", seeds=3, objectives=SCHEMA_METHODS, densities=[0.1, 0.2], lethalities=[0.7],
                  scenario=H.TINY)
    dataset = run_sweep(sweep, out=path, workers=1, progress=False, command="pytest schema run")
    return path, dataset


def test_schema_dims_and_coords(schema_run):
    _, ds = schema_run
    assert dict(ds.sizes) == {"structure": 2, "density": 2, "lethality": 1, "objective": 5, "seed": 3}
    for var in ds.data_vars.values():
        assert var.dims == ("structure", "density", "lethality", "objective", "seed")
    assert list(ds["structure"].values) == ["clustered", "frontier"]
    assert ds["density"].values.tolist() == [0.1, 0.2]
    assert ds["lethality"].values.tolist() == [0.7]
    assert ds["seed"].values.tolist() == [0, 1, 2]
    assert list(ds["objective"].values) == SCHEMA_METHODS
    for i, label in enumerate(SCHEMA_METHODS):
        got = (str(ds["family"].values[i]), *(float(ds[c].values[i]) for c in ("alpha", "eta", "delta", "beta")))
        want = SCHEMA_COORDS[label]
        assert all(_same(g, w) for g, w in zip(got, want)), (label, got, want)
    for coord in ("family", "alpha", "eta", "delta", "beta"):
        assert ds[coord].dims == ("objective",)


def test_schema_metric_variables_are_described(schema_run):
    _, ds = schema_run
    assert set(ds.data_vars) == set(METRIC_NAMES)
    for name in METRIC_NAMES:
        attrs = ds[name].attrs
        assert isinstance(attrs.get("units"), str) and attrs["units"].strip(), name
        assert isinstance(attrs.get("long_name"), str) and len(attrs["long_name"]) > 10, name
        assert ds[name].dtype == np.float64
        assert np.isfinite(ds[name].values).all(), name
    assert ds["entropy_reduction"].attrs["units"] == "nats"


def test_schema_provenance(schema_run):
    _, ds = schema_run
    a = ds.attrs
    for package in ("hazardval", "numpy", "numba", "xarray"):  # the installed distributions
        assert a[f"{package}_version"] == importlib.metadata.version(package), package
    assert a["command"] == "pytest schema run"
    assert a["stage"] == "stage1"
    assert re.fullmatch(r"[0-9a-f]{40}|unknown", a["git_commit"]), a["git_commit"]
    created = datetime.datetime.fromisoformat(a["created"])
    assert created.tzinfo is not None
    assert abs((datetime.datetime.now(datetime.timezone.utc) - created).total_seconds()) < 3600
    params = json.loads(a["scenario_parameters"])
    assert params["grid_size"] == 7 and params["deployments"] == 5
    # Every other scenario parameter is recorded at its default.
    assert params["horizon"] == 5 and params["p_tp"] == 0.9 and params["p_fp"] == 0.05
    assert params["malfunction"] == 0.05 and params["connectivity"] == 4 and params["base"] == [3, 3]
    assert not [name for name in a if name.startswith("scenario_") and name != "scenario_parameters"]  # no repeats
    assert set(VOLATILE_ATTRS) <= set(a)


def test_schema_cf_attributes_on_every_variable(schema_run):
    _, ds = schema_run
    for name, variable in ds.variables.items():
        assert variable.attrs.get("long_name"), name
        if variable.dtype.kind in "fiu":  # CF units apply to numbers; string coordinates have none
            assert variable.attrs.get("units"), name
    assert ds["entropy_reduction"].attrs["units"] == "nats"
    assert ds["losses"].attrs["units"] == "1"


def test_schema_method_dimension_does_not_shadow_sel_arguments(schema_run):
    _, ds = schema_run
    assert "method" not in ds.dims  # ds.sel(method=...) is xarray's interpolation argument
    one = ds.sel(objective="shannon")
    assert "objective" not in one["losses"].dims
    assert one["losses"].shape == (ds.sizes["structure"], ds.sizes["density"], ds.sizes["lethality"], ds.sizes["seed"])


def test_load_dataset_reads_through_a_link_but_refuses_a_fifo_behind_one(schema_run, tmp_path):
    path, ds = schema_run
    (tmp_path / "link.nc").symlink_to(path)
    xr.testing.assert_identical(load_dataset(tmp_path / "link.nc"), load_dataset(path))
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "to_fifo.nc").symlink_to(tmp_path / "fifo")
    with pytest.raises(hazardval.errors.OutputError, match="must be an existing regular file; it is a FIFO"):
        load_dataset(tmp_path / "to_fifo.nc")


def test_a_dataset_without_its_checksum_or_with_an_edited_attribute_is_refused(schema_run, tmp_path):
    # Issue 22: a hand-edited dataset whose checksum was deleted, or an attribute (profile,
    # command, scenario parameters) changed by hand, must not be read as it is.
    _, ds = schema_run
    doctored = ds.copy(deep=True)
    doctored["entropy_reduction"] = doctored["entropy_reduction"] * 2
    doctored.attrs.pop("content_checksum")
    doctored.to_netcdf(tmp_path / "no_checksum.nc", engine="h5netcdf")
    with pytest.raises(hazardval.errors.OutputError, match="has no content checksum"):
        load_dataset(tmp_path / "no_checksum.nc")
    for name, value in (("profile", "calibrated"), ("command", "hazardval sweep stage1"),
                        ("scenario_parameters", '{"horizon": 6}')):
        edited = ds.copy(deep=True)
        edited.attrs[name] = value
        edited.to_netcdf(tmp_path / f"{name}.nc", engine="h5netcdf")
        with pytest.raises(hazardval.errors.OutputError, match="do not match its content checksum"):
            load_dataset(tmp_path / f"{name}.nc")
    edited = ds.copy(deep=True)
    edited["entropy_reduction"].attrs["units"] = "bits"  # a variable's attribute is covered too
    edited.to_netcdf(tmp_path / "units.nc", engine="h5netcdf")
    with pytest.raises(hazardval.errors.OutputError, match="do not match its content checksum"):
        load_dataset(tmp_path / "units.nc")
    older = ds.copy(deep=True)
    older.attrs["content_checksum"] = "blake2b:" + "0" * 32  # the values-only scheme of earlier versions
    older.to_netcdf(tmp_path / "older.nc", engine="h5netcdf")
    with pytest.raises(hazardval.errors.OutputError, match="older scheme"):
        load_dataset(tmp_path / "older.nc")


def test_schema_file_reads_back_with_plain_xarray(schema_run):
    path, ds = schema_run
    assert path.exists()
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask, oct(path.stat().st_mode)  # not a private temp file
    assert not list(path.parent.glob("*.tmp")), "temporary files left behind"
    assert not path.with_name(path.name + ".partial").exists(), "checkpoint not removed after success"
    with xr.open_dataset(path) as back:
        xr.testing.assert_identical(back.load(), ds)
    xr.testing.assert_identical(load_dataset(path), ds)


@pytest.mark.parametrize("structure, density, label, seed", [
    ("clustered", 0.1, "shannon", 0),
    ("frontier", 0.2, "behavioral(alpha=0.8,eta=2)", 2),
    ("clustered", 0.2, "chance_constrained(delta=0.35)", 1),
    ("frontier", 0.1, "behavioral(alpha=0.5,eta=0)", 1),
    ("frontier", 0.1, "risk_penalized(eta=2)", 0),
])
def test_schema_values_equal_single_runs(schema_run, structure, density, label, seed):
    _, ds = schema_run
    scenario = hazardval.Scenario(structure=structure, density=density, lethality=0.7, **H.TINY)
    want = hazardval.simulate(scenario, label, seed).metrics
    cell = ds.sel({"structure": structure, "density": density, "lethality": 0.7, "objective": label, "seed": seed})
    for name in METRIC_NAMES:
        assert float(cell[name]) == want[name], (name, float(cell[name]), want[name])


def test_metrics_are_mutually_consistent(schema_run):
    _, ds = schema_run
    assert (ds.losses <= ds.hazard_losses + ds.malfunction_losses).all()
    assert (ds.losses >= np.maximum(ds.hazard_losses, ds.malfunction_losses)).all()
    assert (ds.total_risk >= ds.hazard_risk).all()
    assert (ds.observations <= ds.planned_observations).all()
    assert (ds.noops <= 5).all() and (ds.losses <= 5).all()


# --------------------------------------------------------------------------- determinism
@pytest.fixture(scope="module")
def local_cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        yield cluster.scheduler_address


DET = dict(seeds=6, objectives=["shannon", "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.2)"],
           structures=["clustered", "frontier"], lethalities=[0.5, 0.9])


@pytest.mark.slow  # a Dask LocalCluster and a pool of local worker processes
def test_same_dataset_whatever_the_backend(tmp_path, local_cluster):
    sweep = stage("stage1", scenario={"grid_size": 7, "deployments": 6}, **DET)
    one = run_sweep(sweep, workers=1, progress=False, seeds_per_chunk=4)
    two = run_sweep(sweep, out=tmp_path / "two.nc", workers=2, progress=False, seeds_per_chunk=1)
    dask = run_sweep(sweep, out=tmp_path / "dask.nc", scheduler=local_cluster, progress=False, seeds_per_chunk=2)
    assert one.attrs["backend"] != dask.attrs["backend"]
    H.assert_same_dataset(one, two)
    H.assert_same_dataset(one, dask)
    with xr.open_dataset(tmp_path / "dask.nc") as back:
        H.assert_same_dataset(one, back.load())
    # ... and every cell is the single run of the API.
    scenario = hazardval.Scenario(structure="frontier", density=0.1, lethality=0.9, grid_size=7, deployments=6)
    want = hazardval.simulate(scenario, "behavioral(alpha=0.8,eta=2)", 5).metrics["hazard_risk"]
    got = dask["hazard_risk"].sel({"structure": "frontier", "lethality": 0.9, "objective": "behavioral(alpha=0.8,eta=2)",
                                   "seed": 5}).item()
    assert got == want


@pytest.mark.slow  # Dask
def test_concurrent_sweeps_on_one_scheduler_do_not_mix(local_cluster, tmp_path):
    # Two different sweeps with the same chunk names, from one process at the same time
    # (dask task keys are global on the scheduler).
    import dask

    scheduler_before = dask.config.get("scheduler", None)
    a = tiny(seeds=4, objectives=["shannon"], deployments=4)
    b = tiny(seeds=4, objectives=["shannon"], deployments=6)
    results = {}

    def go(name, sweep):
        results[name] = run_sweep(sweep, scheduler=local_cluster, progress=False, seeds_per_chunk=1)

    threads = [threading.Thread(target=go, args=item) for item in (("a", a), ("b", b))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    H.assert_same_dataset(results["a"], run_sweep(a, workers=1, progress=False))
    H.assert_same_dataset(results["b"], run_sweep(b, workers=1, progress=False))
    # The sweeps leave the process-wide dask configuration as they found it, so writing
    # a netCDF file (which asks dask for its scheduler) still works afterwards.
    assert dask.config.get("scheduler", None) == scheduler_before
    H.assert_same_dataset(run_sweep(a, out=tmp_path / "after.nc", workers=1, progress=False), results["a"])


def test_runs_depend_only_on_scenario_method_and_seed():
    methods = ["shannon", "risk_penalized(eta=1)"]
    full = run_sweep(tiny(seeds=5, objectives=methods), workers=1, progress=False)
    part = run_sweep(tiny(seeds=[4, 1], objectives=methods[::-1]), workers=1, progress=False)
    for label in methods:
        for seed in (4, 1):
            for name in METRIC_NAMES:
                assert full[name].sel({"objective": label, "seed": seed}).values.tolist() == \
                    part[name].sel({"objective": label, "seed": seed}).values.tolist()


def test_bad_sweep_arguments_fail_before_work(tmp_path, monkeypatch):
    def boom(*args):
        raise AssertionError("work started")

    monkeypatch.setattr(experiments, "run_chunk", boom)
    sweep = tiny(seeds=2)
    for kwargs, word in [
        (dict(out=tmp_path / "missing" / "x.nc"), "out"),
        (dict(out=tmp_path), "out"),
        (dict(workers=0), "workers"),
        (dict(seeds_per_chunk=0), "seeds_per_chunk"),
        (dict(scheduler="localhost:8786"), "scheduler"),
    ]:
        with pytest.raises(hazardval.HazardvalError, match=word):  # out: OutputError, the others InputError
            run_sweep(sweep, progress=False, **kwargs)
    for bad, word in [(tiny(seeds=[1, 1]), "seeds"), (tiny(objectives=["shannon", "shannon"]), "objectives"),
                      (tiny(grid_size=2), "grid_size"), (tiny(objectives=["nope"]), "objective")]:
        with pytest.raises(ValueError, match=word):
            run_sweep(bad, out=tmp_path / "x.nc", workers=1, progress=False)
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- checkpoints
KILL_ARGS = ["--seeds", "120", "--set", "grid_size=9", "--set", "deployments=20", "--workers", "1", "--no-progress"]
KILL_STAGE = dict(seeds=120, scenario={"grid_size": 9, "deployments": 20})


def _start_sweep(out, extra=()):
    return subprocess.Popen([*H.HAZARDVAL, "sweep", "stage1", *KILL_ARGS, *extra, "--out", str(out)],
                            env=H.env(), cwd=out.parent, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)


def _kill_after(process, folder, n_chunks, timeout=120):
    deadline = time.monotonic() + timeout
    try:
        while len(H.chunk_files(folder)) < n_chunks:
            assert process.poll() is None, f"sweep ended before it could be killed: {process.communicate()}"
            assert time.monotonic() < deadline, "no checkpoint chunk appeared"
            time.sleep(0.01)
        assert process.poll() is None, "sweep finished before the kill; make it bigger"
        os.killpg(process.pid, signal.SIGKILL)
        assert process.wait(120) == -signal.SIGKILL
    finally:
        H.kill_group(process)


def _snapshot(folder):
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in H.chunk_files(folder)}


@pytest.fixture(scope="module")
def kill_reference():
    return run_sweep(stage("stage1", **KILL_STAGE), workers=2, progress=False)


@pytest.mark.slow  # SIGKILL of real sweep processes, three times
def test_sigkill_then_resume_gives_the_uninterrupted_dataset(tmp_path, kill_reference):
    out = tmp_path / "x.nc"
    folder = tmp_path / "x.nc.partial"
    n_chunks = 2 * 12

    process = _start_sweep(out)
    _kill_after(process, folder, 2)
    assert not out.exists(), "a final file exists after the kill"
    assert not list(tmp_path.glob("*.nc*tmp")), "a half-written output file is left"
    first = _snapshot(folder)
    assert 2 <= len(first) < n_chunks
    for path in H.chunk_files(folder):  # every chunk on disk is complete
        assert np.load(path).shape == (68, 10, len(METRIC_NAMES))

    # Resume, and kill again: the chunks already done are neither rewritten nor lost.
    process = _start_sweep(out)
    _kill_after(process, folder, len(first) + 2)
    second = _snapshot(folder)
    assert {k: second[k] for k in first} == first, "finished chunks were recomputed"
    assert len(second) < n_chunks and not out.exists()

    # The same command once more completes the sweep.
    process = _start_sweep(out)
    try:
        stdout, stderr = process.communicate(timeout=180)
    finally:
        H.kill_group(process)
    assert process.returncode == 0, stderr.decode()
    assert f"wrote {out}" in stdout.decode()
    assert not folder.exists(), "checkpoint not removed after success"
    with xr.open_dataset(out) as done:
        resumed = done.load()
    H.assert_same_dataset(resumed, kill_reference)
    assert resumed.attrs["command"].startswith("hazardval sweep stage1")


def test_resume_loads_finished_chunks_and_computes_only_the_rest(tmp_path, monkeypatch):
    sweep = tiny(seeds=7, objectives=["shannon", "risk_penalized(eta=4)"])
    reference = run_sweep(sweep, workers=1, progress=False)
    out = tmp_path / "r.nc"
    definition = experiments.validate_stage(sweep)
    chunks = experiments.chunks_of(definition, 3)
    assert len(chunks) == 6  # 2 structures x (3 + 3 + 1 seeds)
    # A checkpoint holding two chunks, made by the chunk runner itself.
    checkpoint = CheckpointStore(tmp_path / "r.nc.partial", experiments.fingerprint(definition))
    done = {chunks[0][0], chunks[4][0]}
    for chunk_id, s, start, stop in chunks:
        if chunk_id in done:
            scenario = experiments.scenario_settings(sweep)[s]
            checkpoint.save(chunk_id, experiments.run_chunk(scenario, tuple(sweep.objectives), sweep.seeds[start:stop]))
    calls = []
    real = experiments.run_chunk

    def spy(scenario, methods, seeds, limits=None):
        calls.append((scenario["structure"], tuple(seeds)))
        return real(scenario, methods, seeds, limits)

    monkeypatch.setattr(experiments, "run_chunk", spy)
    resumed = run_sweep(sweep, out=out, workers=1, progress=False, seeds_per_chunk=3)
    assert sorted(calls) == sorted([("clustered", (3, 4, 5)), ("clustered", (6,)),
                                    ("frontier", (0, 1, 2)), ("frontier", (6,))])
    H.assert_same_dataset(resumed, reference)


def _checkpoint_for_cli(tmp_path, **changes):
    """A checkpoint folder as the CLI command of ``_tiny_cli`` would make it (or, with
    ``changes``, for other parameters)."""
    definition = stage("stage1", seeds=4, objectives=["shannon", "risk_penalized(eta=2)"],
                       scenario={"grid_size": 7, "deployments": 4, **changes})
    definition = experiments.validate_stage(definition)
    folder = tmp_path / "c.nc.partial"
    chunk_id, s, start, stop = experiments.chunks_of(definition)[0]
    CheckpointStore(folder, experiments.fingerprint(definition)).save(chunk_id, experiments.run_chunk(
        experiments.scenario_settings(definition)[s], tuple(definition.objectives), definition.seeds[start:stop]))
    return definition, folder


def _tiny_cli(tmp_path, capsys, *extra):
    """``hazardval sweep`` of a tiny sweep into ``tmp_path / "c.nc"``, in this process (one
    worker); the SIGKILL test above runs the command as a real process."""
    return H.run_cli_in_process(["sweep", "stage1", "--seeds", "4", "--objective", "shannon", "--objective",
                                 "risk_penalized(eta=2)", "--set", "grid_size=7", "--set", "deployments=4",
                                 "--workers", "1", "--no-progress", "--out", str(tmp_path / "c.nc"), *extra], capsys)


def test_foreign_checkpoint_is_refused_and_fresh_discards_it(tmp_path, capsys):
    _, folder = _checkpoint_for_cli(tmp_path, deployments=5)  # other parameters, one chunk done
    result = _tiny_cli(tmp_path, capsys)
    H.one_line_error(result, str(folder), "different parameters")
    assert not (tmp_path / "c.nc").exists()
    assert (folder / "manifest.json").exists(), "the foreign checkpoint must be left alone"

    result = _tiny_cli(tmp_path, capsys, "--fresh")
    assert result.returncode == 0, result.stderr
    assert not folder.exists()
    with xr.open_dataset(tmp_path / "c.nc") as back:
        expected = run_sweep(stage("stage1", seeds=4, objectives=["shannon", "risk_penalized(eta=2)"],
                                   scenario={"grid_size": 7, "deployments": 4}), workers=1, progress=False)
        H.assert_same_dataset(back.load(), expected)


def test_checkpoint_without_a_readable_manifest_is_refused(tmp_path, capsys):
    folder = tmp_path / "c.nc.partial"
    folder.mkdir()
    (folder / "manifest.json").write_text("{not json")
    H.one_line_error(_tiny_cli(tmp_path, capsys), str(folder), "manifest")


def _recorded_chunk(tmp_path):
    """A checkpoint as ``_tiny_cli`` makes it, holding its first chunk (checksum recorded)."""
    definition, folder = _checkpoint_for_cli(tmp_path)
    return folder / f"{experiments.chunks_of(definition)[0][0]}.npy"


@pytest.mark.parametrize("damage", ["garbage", "empty", "truncated", "wrong_shape", "zeros", "nan"])
def test_changed_chunk_is_refused_never_merged(tmp_path, capsys, damage):
    target = _recorded_chunk(tmp_path)
    shape = np.load(target).shape
    if damage == "garbage":
        target.write_bytes(b"not a numpy file at all" * 5)
    elif damage == "empty":
        target.write_bytes(b"")
    elif damage == "truncated":
        target.write_bytes(target.read_bytes()[:-40])
    elif damage == "wrong_shape":
        np.save(target, np.zeros((2, 3, len(METRIC_NAMES))))
    else:  # a well-formed array of the right shape and dtype, other numbers
        np.save(target, np.zeros(shape) if damage == "zeros" else np.full(shape, np.nan))
    line = H.one_line_error(_tiny_cli(tmp_path, capsys), str(target))
    assert "checksum" in line and "delete it or pass --fresh" in line
    assert not (tmp_path / "c.nc").exists()
    assert _tiny_cli(tmp_path, capsys, "--fresh").returncode == 0


def test_unrecorded_chunk_file_is_computed_again(tmp_path, capsys):
    # A chunk file without a checksum in the manifest (a writer killed between the two)
    # is not trusted: it is computed again, and the dataset is the uninterrupted one.
    target = _recorded_chunk(tmp_path)
    other = target.with_name(experiments.chunks_of(experiments.validate_stage(stage(
        "stage1", seeds=4, objectives=["shannon", "risk_penalized(eta=2)"],
        scenario={"grid_size": 7, "deployments": 4})))[1][0] + ".npy")
    np.save(other, np.zeros(np.load(target).shape))  # right shape, wrong numbers, no checksum
    result = _tiny_cli(tmp_path, capsys)
    assert result.returncode == 0, result.stderr
    with xr.open_dataset(tmp_path / "c.nc") as back:
        expected = run_sweep(stage("stage1", seeds=4, objectives=["shannon", "risk_penalized(eta=2)"],
                                   scenario={"grid_size": 7, "deployments": 4}), workers=1, progress=False)
        H.assert_same_dataset(back.load(), expected)


@pytest.mark.parametrize("where", ["missing_folder", "parent_is_a_file"])
def test_unwritable_output_fails_before_any_work(tmp_path, capsys, monkeypatch, where):
    def boom(*args):
        raise AssertionError("work started")

    monkeypatch.setattr(experiments, "run_chunk", boom)
    if where == "missing_folder":
        out = tmp_path / "no" / "such" / "x.nc"
    else:
        (tmp_path / "afile").write_text("")
        out = tmp_path / "afile" / "x.nc"
    # Paper-scale Stage 1 (13,600 runs): it can only be quick if nothing runs.
    start = time.monotonic()
    result = H.run_cli_in_process(["sweep", "stage1", "--no-progress", "--out", str(out)], capsys)
    assert time.monotonic() - start < 120
    H.one_line_error(result, "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ([] if where == "missing_folder" else ["afile"])


# --------------------------------------------------------------------------- dask worker lost
@pytest.mark.slow  # Dask scheduler and worker processes, one SIGKILLed
def test_dask_worker_killed_mid_sweep_loses_and_duplicates_nothing(tmp_path):
    from distributed import Client

    # 100 chunks of 2 seeds x 68 methods: long enough to kill a worker mid-way.
    sweep = stage("stage1", seeds=100, scenario={"grid_size": 9, "deployments": 60})
    reference = run_sweep(sweep, workers=2, progress=False, seeds_per_chunk=50)
    out = tmp_path / "dask.nc"
    folder = tmp_path / "dask.nc.partial"
    box = {}

    with H.dask_processes(tmp_path, n_workers=2) as (address, workers):
        with Client(address, timeout="30s") as watcher:
            pids = watcher.run(os.getpid)  # worker address -> pid
            victim_address = next(a for a, pid in pids.items() if pid == workers[0].pid)

            def go():
                try:
                    box["dataset"] = run_sweep(sweep, out=out, scheduler=address, progress=False, seeds_per_chunk=2)
                except BaseException as error:  # noqa: BLE001 - reported below
                    box["error"] = error

            thread = threading.Thread(target=go, daemon=True)
            thread.start()
            deadline = time.monotonic() + 120
            # Kill the victim while it is computing a chunk, once some chunks are done.
            while True:
                assert thread.is_alive(), f"sweep ended before the kill: {box}"
                assert time.monotonic() < deadline, "the sweep did not start"
                busy = watcher.processing().get(victim_address, ())
                if len(H.chunk_files(folder)) >= 4 and busy:
                    break
                time.sleep(0.01)
            done_before = len(H.chunk_files(folder))
            os.kill(workers[0].pid, signal.SIGKILL)
            assert workers[0].wait(120) == -signal.SIGKILL
            thread.join(240)
            assert not thread.is_alive(), "sweep did not finish after the worker was killed"
            assert done_before < 100, "the whole sweep was done before the kill"
            assert len(watcher.scheduler_info()["workers"]) == 1

    assert "error" not in box, box.get("error")
    H.assert_same_dataset(box["dataset"], reference)
    with xr.open_dataset(out) as back:
        H.assert_same_dataset(back.load(), reference)


def test_stage_overrides_and_scenario_settings_are_checked():
    for kwargs, name in ((dict(seed=3), "stage overrides"), (dict(scenario={"foo": 1}), "scenario"),
                         (dict(scenario={"density": 0.2}), "scenario")):
        with pytest.raises(ValueError, match=name) as info:
            stage("stage1", **kwargs)
        assert "\n" not in str(info.value)


def test_fingerprint_tells_apart_different_prior_maps():
    prior_a = np.full((40, 40), 0.5)
    prior_b = prior_a.copy()
    prior_b[20, 33] = 0.4  # numpy's abbreviated text of the two arrays is identical
    a = stage("stage1", seeds=1, scenario={"grid_size": 40, "prior": prior_a})
    b = stage("stage1", seeds=1, scenario={"grid_size": 40, "prior": prior_b})
    assert str(prior_a) == str(prior_b)
    assert fingerprint(a) != fingerprint(b)
    assert fingerprint(a) == fingerprint(stage("stage1", seeds=1, scenario={"grid_size": 40, "prior": 0.5}))


def test_a_datasets_identity_follows_its_values_and_result_attributes_not_its_run_time(schema_run, tmp_path):
    # The page keys and the stale check use dataset_identity: a rewritten value or result
    # attribute changes it (the pages that read it run again), a rerun's time or command does not.
    from hazardval.book.provenance import dataset_identity
    from hazardval.experiments import write_dataset

    _, ds = schema_run
    write_dataset(ds.copy(deep=True), tmp_path / "a.nc")
    base = dataset_identity(tmp_path / "a.nc")
    for change in ({"created": "2030-01-01T00:00:00+00:00"}, {"command": "hazardval sweep stage1 --seeds 3"}):
        again = ds.copy(deep=True)
        again.attrs.update(change)
        write_dataset(again, tmp_path / "b.nc")
        assert dataset_identity(tmp_path / "b.nc") == base, change
    for change in ({"profile": "calibrated"}, {"analysis_parameters": '{"n_boot": 10}'}):
        again = ds.copy(deep=True)
        again.attrs.update(change)
        write_dataset(again, tmp_path / "c.nc")
        assert dataset_identity(tmp_path / "c.nc") != base, change
    again = ds.copy(deep=True)
    again["losses"].values[0, 0, 0, 0, 0] += 1e-9
    write_dataset(again, tmp_path / "d.nc")
    assert dataset_identity(tmp_path / "d.nc") != base


def test_git_commit_is_the_checked_out_commit_or_unknown(tmp_path):
    from hazardval.experiments.environment import git_commit

    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    head = subprocess.run(["git", "-C", repo, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    assert git_commit(repo) == head and re.fullmatch(r"[0-9a-f]{40}", head)
    assert git_commit(tmp_path) == "unknown"  # no repository there
