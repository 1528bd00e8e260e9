"""The hard edges of the second reliability audit: each test is named after the defect it pins.

Defects (numbered as in the audit): 1 a Dask peer that never answers or is no scheduler;
2 calibrations under the output lock; 3 checksummed calibration checkpoints; 4 cost limits
on deployments, clusters and the scenario's grid; 5 seed counts checked before any tuple;
7 SIGINT keeps finished chunks; 8 leftover or odd ``.partial`` paths, no inodes left, a
FIFO given to ``table``; 9 empty values, strict numbers, a refused sweep makes nothing, a
read-only output keeps its mode, a flipped byte in a dataset is found.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import signal
import socket
import stat
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import hazardval as hv
from hazardval.errors import ClusterError, HazardvalError
from hazardval.study import calibration
from hazardval.experiments import files, run_sweep, stage
from hazardval.experiments import sweep as experiments
from hazardval.experiments.cost import parse_limits
from hazardval.model.objectives import parse_objective

import sweep_helpers as H

#: A tiny sweep on the command line: two scenarios, one method, two seeds.
TINY = ["sweep", "stage1", "--seeds", "2", "--objective", "shannon", "--set", "grid_size=7", "--set", "deployments=3",
        "--no-progress", "--workers", "1"]
SMALL_CALIBRATION = dict(budget=4, seeds=2, batch=2, validate=1)


def _refused(result, *words):
    """A command that failed with status 2, its last stderr line the one ``hazardval: error:`` line
    (after the cost estimate, when the refusal came once the work was about to start)."""
    assert result.returncode == 2, (result.returncode, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert [line for line in lines if line.startswith("hazardval: error:")] == lines[-1:], result.stderr
    for word in words:
        assert word in lines[-1], (word, lines[-1])
    return lines[-1]


def _no_work(monkeypatch):
    """Make any chunk that starts fail the test: the refusals below must come before any work."""
    def boom(*args):
        raise AssertionError("work started")

    monkeypatch.setattr(experiments, "run_chunk", boom)


def _in_thread(function, *args, **kwargs):
    """Run ``function`` in a daemon thread; ``(finished, result or exception)`` after at most 120 s."""
    box = {}

    def target():
        try:
            box["result"] = function(*args, **kwargs)
        except BaseException as error:  # noqa: BLE001 - handed to the test
            box["result"] = error

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(120)
    return not thread.is_alive(), box.get("result")


@contextlib.contextmanager
def _loopback_server(answer: bytes | None):
    """A TCP server on 127.0.0.1 that accepts connections and then sends ``answer`` over and
    over (garbage) or, with None, never says anything. Yields its ``tcp://`` address."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    stop = threading.Event()
    accepted = []

    def serve():
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                connection, _ = server.accept()
            except OSError:
                continue
            accepted.append(connection)
            if answer is not None:
                with contextlib.suppress(OSError):
                    connection.sendall(answer * 64)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        stop.set()
        thread.join(5)
        for connection in accepted:
            connection.close()
        server.close()


# --------------------------------------------------------------------------- 1: Dask connection
def test_defect1_silent_scheduler_stops_within_the_dask_timeout(tmp_path):
    sweep = stage("stage1", seeds=2, objectives=["shannon"], scenario={"grid_size": 7, "deployments": 3})
    with _loopback_server(None) as address:
        finished, result = _in_thread(run_sweep, sweep, out=tmp_path / "x.nc", scheduler=address, dask_timeout=2,
                                      progress=False)
    assert finished, "sweep still connecting to a scheduler that never answers"
    assert isinstance(result, ClusterError), result
    assert address in str(result) and "\n" not in str(result)
    assert not (tmp_path / "x.nc").exists() and not (tmp_path / "x.nc.partial").exists()


def test_defect1_non_dask_peer_is_one_line(tmp_path, capsys):
    with _loopback_server(b"\xff\xfe garbage, not the dask protocol \x00\x01" * 8) as address:
        result = H.run_cli_in_process([*TINY, "--scheduler", address, "--dask-timeout", "5",
                                       "--out", str(tmp_path / "x.nc")], capsys)
    _refused(result, address, "not a dask scheduler")


# --------------------------------------------------------------------------- 2: calibrations are locked
def _piece(folder: Path):
    """A checkpoint folder holding one finished piece, as a live sweep's would: ``{name: bytes}``."""
    folder.mkdir()
    (folder / "manifest.json").write_text(json.dumps({"fingerprint": "a live sweep", "chunks": {"s000": "x"}}))
    np.save(folder / "s000.npy", np.zeros((1, 10, 3)))
    return {p.name: p.read_bytes() for p in folder.iterdir()}


@pytest.mark.parametrize("fresh", [False, True], ids=["resume", "fresh"])
def test_defect2_calibration_onto_a_locked_output_stops_at_once(tmp_path, capsys, fresh):
    out = tmp_path / "lock.nc"
    before = _piece(tmp_path / "lock.nc.partial")
    with files.output_lock(out):  # held as by a running sweep or calibration
        result = H.run_cli_in_process(["calibrate", "--budget", "2", "--seeds", "1", "--batch", "1", "--validate",
                                       "1", "--workers", "1", "--no-progress", "--out", str(out),
                                       *(["--fresh"] if fresh else [])], capsys)
    H.one_line_error(result, str(out), "in use by another hazardval process")
    after = {p.name: p.read_bytes() for p in (tmp_path / "lock.nc.partial").iterdir()}
    assert after == before, "the live checkpoint changed"


def test_defect2_calibration_cost_is_checked_before_anything(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(calibration, "evaluate_settings", lambda *a, **k: (_ for _ in ()).throw(AssertionError("started")))
    result = H.run_cli_in_process(["calibrate", "--budget", "100000", "--seeds", "100000", "--validate", "16"], capsys)
    _refused(result, "runs", "--limit runs=")
    assert list(tmp_path.iterdir()) == [], "a refused calibration made something"


# --------------------------------------------------------------------------- 3: calibration checkpoints
def _interrupted_calibration(out: Path):
    """A calibration of ``out`` interrupted after its first batch: its checkpoint holds trials 0 and 1."""
    real = calibration.table2_sums
    calls = []

    def once(settings, *args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(settings, *args, **kwargs)

    calibration.table2_sums = once
    try:
        with pytest.raises(KeyboardInterrupt):
            calibration.calibrate(**SMALL_CALIBRATION, workers=1, progress=False, out=out)
    finally:
        calibration.table2_sums = real


def _edit_trial(folder: Path, damage: str) -> Path:
    """Change the stored means of trial 0 (whatever the file format), as a user's editor would."""
    path = next(p for p in sorted(folder.iterdir()) if p.name.startswith("trial_"))
    if path.suffix == ".json":  # the store this replaces
        record = json.loads(path.read_text())
        means = np.array(record["means"])
        record["means"] = {"999": np.full_like(means, 999.0), "nan": np.full_like(means, np.nan),
                           "shape": np.zeros((2, 2))}[damage].tolist()
        path.write_text(json.dumps(record))
    else:
        means = np.load(path)
        np.save(path, {"999": np.full_like(means, 999.0), "nan": np.full_like(means, np.nan),
                       "shape": np.zeros((2, 2))}[damage])
    return path


@pytest.mark.parametrize("damage", ["999", "nan", "shape"])
def test_defect3_edited_calibration_trial_is_refused_never_merged(tmp_path, damage):
    out = tmp_path / "c.nc"
    _interrupted_calibration(out)
    path = _edit_trial(tmp_path / "c.nc.partial", damage)
    with pytest.raises(HazardvalError) as error:
        calibration.calibrate(**SMALL_CALIBRATION, workers=1, progress=False, out=out)
    assert str(path) in str(error.value) and "\n" not in str(error.value)
    assert not out.exists()


# --------------------------------------------------------------------------- 4: what can explode
@pytest.mark.parametrize("setting, limit", [("deployments=1000000000", "deployments"),
                                            ("n_clusters=1000000000", "clusters")])
def test_defect4_run_with_an_exploding_size_is_refused(capsys, monkeypatch, setting, limit):
    _no_work(monkeypatch)
    result = H.run_cli_in_process(["run", "--seeds", "1", "--workers", "1", "--set", setting], capsys)
    H.one_line_error(result, f"--limit {limit}=")


def test_defect4_scenario_with_a_huge_grid_is_refused_before_allocating(monkeypatch):
    real_full = np.full

    def guarded(shape, *args, **kwargs):
        assert np.prod(shape) < 10**8, f"allocated a {shape} map"
        return real_full(shape, *args, **kwargs)

    monkeypatch.setattr(np, "full", guarded)
    huge = hv.Scenario(grid_size=30000)  # a value: no per-cell map exists yet
    with pytest.raises(HazardvalError) as error:
        hv.simulate(huge, "shannon", 0)
    message = error.value.one_line()
    assert "grid_size=30000" in message and "limits={'memory'" in message and "\n" not in message
    assert hv.Scenario(grid_size=9).grid_size == 9


# --------------------------------------------------------------------------- 5: seed counts
@pytest.mark.parametrize("seeds", ["10000000000", "99999999999999999999999999"])
def test_defect5_huge_seed_count_on_the_command_line_is_one_line(tmp_path, capsys, monkeypatch, seeds):
    _no_work(monkeypatch)
    monkeypatch.chdir(tmp_path)
    H.one_line_error(H.run_cli_in_process(["sweep", "stage1", "--seeds", seeds, "--no-progress"], capsys), "seeds")
    H.one_line_error(H.run_cli_in_process(["run", "--seeds", seeds], capsys), "seeds")
    assert list(tmp_path.iterdir()) == []


def test_defect5_huge_seed_count_in_python_is_refused_before_any_tuple(monkeypatch):
    _no_work(monkeypatch)
    definition = stage("stage1", seeds=10**10)  # a definition: nothing of its size is built
    assert definition.n_runs == 10**10 * 2 * len(definition.objectives)
    with pytest.raises(HazardvalError, match="runs=10,000,000"):
        run_sweep(definition, progress=False)
    with pytest.raises(HazardvalError, match="seeds"):
        stage("stage1", seeds=10**26)
    with pytest.raises(HazardvalError, match="seeds"):
        experiments.run_stage("stage1", seeds=10**26)


# --------------------------------------------------------------------------- 7: SIGINT
#: A sweep whose chunks wait for a go-file once started, so the test knows which chunks run
#: when it interrupts. ``sys.argv``: out, marker folder.
_GATED_SWEEP = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path
    from hazardval.experiments import sweep
    from hazardval.cli import main

    out, markers = sys.argv[1], Path(sys.argv[2])
    real = sweep.run_chunk

    def gated(scenario, methods, seeds, limits=None):
        (markers / f"started-{scenario['structure']}-{seeds[0]}").touch()
        while not (markers / "go").exists():
            time.sleep(0.05)
        return real(scenario, methods, seeds, limits)

    sweep.run_chunk = gated
    main(["sweep", "stage1", "--seeds", "40", "--objective", "shannon", "--set", "grid_size=7",
          "--set", "deployments=3", "--workers", "2", "--no-progress", "--out", out])
""")


@pytest.mark.slow
def test_defect7_sigint_keeps_the_chunks_that_finish_while_winding_down(tmp_path):
    out, markers = tmp_path / "x.nc", tmp_path / "markers"
    markers.mkdir()
    args = [sys.executable, "-c", _GATED_SWEEP, str(out), str(markers)]
    child = subprocess.Popen(args, env=H.env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list(markers.glob("started-*"))) < 2 and time.monotonic() < deadline and child.poll() is None:
            time.sleep(0.05)
        started = sorted(p.name for p in markers.glob("started-*"))
        assert len(started) == 2, (started, child.poll())
        os.killpg(child.pid, signal.SIGINT)  # Ctrl-C: the whole process group
        time.sleep(0.5)
        (markers / "go").touch()  # the two running chunks may now finish
        _, stderr = child.communicate(timeout=120)
    finally:
        H.kill_group(child)
    assert child.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    kept = set(json.loads((tmp_path / "x.nc.partial" / "manifest.json").read_text())["chunks"])
    running = {f"s{['clustered', 'frontier'].index(name.split('-')[1]):03d}_seeds{int(name.split('-')[2]):05d}-"
               f"{int(name.split('-')[2]) + 10:05d}" for name in started}
    assert running <= kept, ("the chunks running at the interrupt were not kept", running, kept)
    assert len(kept) < 8, "the interrupt did not stop the sweep"  # 2 structures x 4 blocks of 10 seeds
    assert {p.stem for p in H.chunk_files(tmp_path / "x.nc.partial")} == kept
    # The resume computes the other chunks only and gives the uninterrupted dataset.
    resumed = H.run_cli(["sweep", "stage1", "--seeds", "40", "--objective", "shannon", "--set", "grid_size=7",
                         "--set", "deployments=3", "--workers", "1", "--no-progress", "--out", str(out)])
    assert resumed.returncode == 0, resumed.stderr
    reference = run_sweep(stage("stage1", seeds=40, objectives=["shannon"], scenario={"grid_size": 7, "deployments": 3}),
                          workers=1, progress=False)
    H.assert_same_dataset(hv.experiments.load_dataset(out), reference)


# --------------------------------------------------------------------------- 8: .partial, inodes, FIFO
def test_defect8_failed_run_leaves_no_checkpoint_that_blocks_other_parameters(tmp_path, capsys, monkeypatch):
    def failing(*args):
        raise OSError(errno.EIO, "simulated failure of the first chunk")

    monkeypatch.setattr(experiments, "run_chunk", failing)
    with pytest.raises(OSError):
        H.run_cli_in_process([*TINY, "--out", str(tmp_path / "x.nc")], capsys)
    assert not (tmp_path / "x.nc.partial").exists(), "a checkpoint without any chunk was left"
    monkeypatch.undo()
    result = H.run_cli_in_process([*TINY, "--set", "horizon=4", "--out", str(tmp_path / "x.nc")], capsys)
    assert result.returncode == 0, result.stderr


def test_defect8_empty_foreign_checkpoint_is_replaced(tmp_path, capsys):
    folder = tmp_path / "x.nc.partial"
    folder.mkdir()
    (folder / "manifest.json").write_text(json.dumps({"fingerprint": "other parameters", "chunks": {}}))
    result = H.run_cli_in_process([*TINY, "--out", str(tmp_path / "x.nc")], capsys)
    assert result.returncode == 0, result.stderr
    assert not folder.exists()


@pytest.mark.parametrize("fresh", [False, True], ids=["resume", "fresh"])
def test_defect8_regular_file_named_partial_is_one_line(tmp_path, capsys, fresh):
    partial = tmp_path / "x.nc.partial"
    partial.write_text("mine")
    result = H.run_cli_in_process([*TINY, "--out", str(tmp_path / "x.nc"), *(["--fresh"] if fresh else [])], capsys)
    _refused(result, str(partial), "must be a folder")
    assert partial.read_text() == "mine" and not (tmp_path / "x.nc").exists()


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EDQUOT], ids=["ENOSPC", "EDQUOT"])
@pytest.mark.parametrize("call", ["mkdir", "open"])
def test_defect8_no_inodes_left_is_one_line(tmp_path, capsys, monkeypatch, code, call):
    real = getattr(os, call)
    target = str(tmp_path / "x.nc")

    def full(path, *args, **kwargs):
        # Every new entry beside the output fails, as on a file system out of inodes (or quota).
        if str(path).startswith(target) or (call == "open" and str(path).startswith(str(tmp_path / ".x.nc"))):
            if call == "mkdir" or (args and args[0] & os.O_CREAT):
                raise OSError(code, os.strerror(code), str(path))
        return real(path, *args, **kwargs)

    monkeypatch.setattr(os, call, full)
    result = H.run_cli_in_process([*TINY, "--out", target], capsys)
    _refused(result, os.strerror(code))
    monkeypatch.undo()
    assert not (tmp_path / "x.nc").exists()


def test_defect8_table_on_a_fifo_refuses_at_once(tmp_path, capsys):
    fifo = tmp_path / "stage1.nc"
    os.mkfifo(fifo)
    done = threading.Event()

    def unblock():  # should the command open the FIFO, it must not block the suite forever
        if not done.wait(30):
            with contextlib.suppress(OSError):
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))

    threading.Thread(target=unblock, daemon=True).start()
    try:
        result = H.run_cli_in_process(["table", str(fifo)], capsys)
    finally:
        done.set()
    H.one_line_error(result, str(fifo), "FIFO")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


# --------------------------------------------------------------------------- 9: values and files
@pytest.mark.parametrize("option", [["--structures", ""], ["--densities", ""], ["--lethalities", ","],
                                    ["--out", ""], ["--objective", ""]], ids=lambda o: o[0] + "=" + repr(o[1]))
def test_defect9_empty_values_are_refused(tmp_path, capsys, monkeypatch, option):
    _no_work(monkeypatch)
    monkeypatch.chdir(tmp_path)
    H.one_line_error(H.run_cli_in_process(["sweep", "stage1", "--no-progress", *option], capsys), option[0])
    assert list(tmp_path.iterdir()) == [], "a refused sweep made something"


@pytest.mark.parametrize("facet", ["structures", "densities", "lethalities", "objectives"])
def test_defect9_empty_facets_in_python_are_refused(monkeypatch, facet):
    _no_work(monkeypatch)
    with pytest.raises(HazardvalError, match=facet):
        run_sweep(stage("stage1", **{facet: []}), progress=False)


def test_defect9_refused_sweep_creates_no_results_folder(tmp_path, capsys, monkeypatch):
    _no_work(monkeypatch)
    monkeypatch.chdir(tmp_path)
    for args in (["--seeds", "100000000"], ["--objective", "nonsense"], ["--set", "horizon=0"]):
        H.one_line_error(H.run_cli_in_process(["sweep", "stage1", "--no-progress", *args], capsys))
    H.one_line_error(H.run_cli_in_process(["calibrate", "--seeds", "100000", "--budget", "100000"], capsys))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("text", ["0.5", "1_0", "0x10", "nan", ""])
def test_defect9_count_limits_are_read_strictly(text):
    with pytest.raises(HazardvalError, match="runs limit"):
        parse_limits([f"runs={text}"])
    assert parse_limits(["runs=2e7"]).runs == 20_000_000


@pytest.mark.parametrize("label", ["behavioral(alpha=1_0,eta=2)", "risk_penalized(eta=0x2)",
                                   "chance_constrained(delta= 0.3_5)"])
def test_defect9_objective_numbers_are_read_strictly(label):
    with pytest.raises(HazardvalError, match="numeric values"):
        parse_objective(label)
    assert parse_objective("behavioral(alpha=1.0,eta=2e0)").label == "behavioral(alpha=1,eta=2)"


def test_defect9_read_only_output_keeps_its_mode_when_replaced(tmp_path, capsys):
    out = tmp_path / "x.nc"
    assert H.run_cli_in_process([*TINY, "--out", str(out)], capsys).returncode == 0
    out.chmod(0o444)
    result = H.run_cli_in_process([*TINY, "--set", "horizon=4", "--out", str(out)], capsys)
    assert result.returncode == 0, result.stderr
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o444
    assert hv.experiments.load_dataset(out).attrs["scenario_parameters"].count('"horizon": 4') == 1


def test_defect9_flipped_byte_in_a_dataset_is_one_line(tmp_path, capsys):
    out = tmp_path / "x.nc"
    dataset = run_sweep(stage("stage1", seeds=3, objectives=["shannon"], scenario={"grid_size": 7, "deployments": 3}),
                        out=out, workers=1, progress=False)
    assert dataset.attrs["content_checksum"] == hv.experiments.load_dataset(out).attrs["content_checksum"]
    data = bytearray(out.read_bytes())
    values = np.ascontiguousarray(dataset["entropy_reduction"].values).tobytes()
    at = data.find(values)
    assert at > 0, "the metric's bytes are not stored as they are"
    data[at + len(values) // 2] ^= 0x10
    out.write_bytes(bytes(data))
    with pytest.raises(HazardvalError, match="damaged") as error:
        hv.experiments.load_dataset(out)
    assert str(out) in str(error.value)
    H.one_line_error(H.run_cli_in_process(["table", str(out)], capsys), str(out), "checksum")


def test_the_dask_probe_silences_logging_only_while_it_runs_and_restores_the_callers_level():
    import logging

    from hazardval.experiments.backends import _quiet_distributed

    logging.disable(logging.INFO)
    try:
        with _quiet_distributed():
            assert logging.root.manager.disable == logging.CRITICAL
        assert logging.root.manager.disable == logging.INFO
    finally:
        logging.disable(logging.NOTSET)
