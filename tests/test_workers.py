"""Workers die with their parent, and dask failures end in bounded time with one line and
the checkpoint kept for a resume (issue 8 items 4 and 7).

Every wait here has a deadline of seconds: a regression shows as a failure, never as a hang.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
import xarray as xr

from hazardval.experiments import run_sweep
from hazardval.experiments.stages import stage

import sweep_helpers as H

REPO = Path(__file__).resolve().parents[1]


def _descendants_after(process: subprocess.Popen, count: int, timeout=120.0):
    deadline = time.monotonic() + timeout
    while True:
        assert process.poll() is None, f"ended before its workers started: {process.communicate()}"
        children = psutil.Process(process.pid).children(recursive=True)
        if len(children) >= count:
            return children
        assert time.monotonic() < deadline, "the workers did not start"
        time.sleep(0.05)


def _wait_gone(processes, timeout=120.0):
    deadline = time.monotonic() + timeout
    alive = list(processes)
    while alive and time.monotonic() < deadline:
        alive = [p for p in alive if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
        time.sleep(0.05)
    return alive


@pytest.mark.slow  # a real process
def test_sigkill_of_the_sweep_kills_its_pool_workers(tmp_path):
    process = subprocess.Popen([*H.HAZARDVAL, "sweep", "stage1", "--seeds", "300", "--workers", "2", "--no-progress",
                                "--out", str(tmp_path / "x.nc")], env=H.env(), cwd=tmp_path,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        workers = _descendants_after(process, 2)
        os.kill(process.pid, signal.SIGKILL)  # the parent only, as the OOM killer or `kill -9` would
        assert process.wait(120) == -signal.SIGKILL
        alive = _wait_gone(workers)
        assert not alive, f"pool workers outlived their parent: {[p.pid for p in alive]}"
    finally:
        H.kill_group(process)


def _mini_root(tmp_path):
    root = tmp_path / "repo"
    shutil.copytree(REPO / "notebooks", root / "notebooks")
    (root / "book").mkdir()
    shutil.copy2(REPO / "_config.yml", root / "_config.yml")
    return root


@pytest.mark.slow
def test_sigkill_of_reproduce_leaves_no_kernel_or_worker(tmp_path):
    root = _mini_root(tmp_path)
    process = subprocess.Popen([*H.HAZARDVAL, "reproduce", "--root", str(root), "--only", "03_stage1", "--no-build",
                                "--no-progress", "--workers", "2", "-p", "03_stage1:seeds=300"], env=H.env(),
                               cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        # reproduce -> kernel -> two pool workers (the kernel runs in its own session).
        everything = _descendants_after(process, 3, timeout=120)
        os.kill(process.pid, signal.SIGKILL)
        assert process.wait(120) == -signal.SIGKILL
        alive = _wait_gone(everything)  # the kernel polls its parent every second
        assert not alive, f"left alive: {[(p.pid, p.name()) for p in alive]}"
    finally:
        H.kill_group(process)
    # The book is untouched; the next run recovers the checkpoint from the staging copy.
    assert sorted(p.name for p in (root / "book").iterdir()) == []


# --------------------------------------------------------------------------- dask
def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow  # a real process
def test_unreachable_scheduler_is_one_line_within_the_timeout(tmp_path):
    start = time.monotonic()
    result = H.run_cli([*["sweep", "stage1", "--seeds", "2", "--set", "grid_size=7", "--no-progress"],
                        "--scheduler", f"tcp://127.0.0.1:{_free_port()}", "--dask-timeout", "2",
                        "--out", str(tmp_path / "x.nc")], cwd=tmp_path)
    assert time.monotonic() - start < 120
    assert result.returncode == 2 and "Traceback" not in result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("hazardval: error: scheduler tcp://127.0.0.1:") and "within 2 s" in last


DASK_SWEEP = dict(seeds=100, scenario={"grid_size": 9, "deployments": 60})
DASK_ARGS = ["sweep", "stage1", "--seeds", "100", "--set", "grid_size=9", "--set", "deployments=60", "--no-progress"]


@pytest.fixture(scope="module")
def dask_reference():
    return run_sweep(stage("stage1", **DASK_SWEEP), workers=2, progress=False)


def _scheduler_pid(tmp_path):
    for process in psutil.process_iter(["cmdline"]):
        cmdline = " ".join(process.info["cmdline"] or [])
        if "distributed.cli.dask_scheduler" in cmdline and str(tmp_path) in cmdline:
            return process.pid
    raise AssertionError("no scheduler process")


@pytest.mark.slow
@pytest.mark.parametrize("lose", ["all workers", "the scheduler"])
def test_dask_failure_ends_in_one_line_and_the_sweep_resumes(tmp_path, dask_reference, lose):
    out = tmp_path / "d.nc"
    with H.dask_processes(tmp_path, n_workers=1) as (address, workers):
        process = subprocess.Popen([*H.HAZARDVAL, *DASK_ARGS, "--scheduler", address, "--dask-timeout", "3",
                                    "--out", str(out)], env=H.env(), cwd=tmp_path, stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True, start_new_session=True)
        try:
            deadline = time.monotonic() + 120
            while len(H.chunk_files(tmp_path / "d.nc.partial")) < 2:
                assert process.poll() is None and time.monotonic() < deadline, process.communicate()
                time.sleep(0.02)
            os.kill(workers[0].pid if lose == "all workers" else _scheduler_pid(tmp_path), signal.SIGKILL)
            start = time.monotonic()
            _, stderr = process.communicate(timeout=180)
            assert time.monotonic() - start < 120
        finally:
            H.kill_group(process)
    assert process.returncode == 2, stderr
    assert "Traceback" not in stderr and "ERROR" not in stderr, stderr
    lines = stderr.strip().splitlines()
    assert lines[0].startswith("cost estimate:") and len(lines) == 2, stderr
    assert "no workers for 3 s" in lines[1] if lose == "all workers" else "scheduler" in lines[1]
    assert "chunks done, checkpointed in" in lines[1] and "run the same command again to resume" in lines[1]
    kept = len(H.chunk_files(tmp_path / "d.nc.partial"))
    assert kept >= 2
    # The same sweep, now locally, resumes from the checkpoint and gives the uninterrupted dataset.
    result = H.run_cli([*DASK_ARGS, "--workers", "2", "--out", str(out)], cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr
    with xr.open_dataset(out) as back:
        H.assert_same_dataset(back.load(), dask_reference)
