"""Shared helpers of the experiments / CLI / analysis tests.

Nothing here computes expected values: those come from the public single-run API
(``hazardval.simulate``) or are written out by hand in the tests.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import xarray as xr

from hazardval.paper import PAPER_TABLES
from hazardval.experiments import VOLATILE_ATTRS

#: The paper's five Stage 1 methods (the book's headline rows); test input only.
PAPER_METHODS = tuple(PAPER_TABLES["stage1"])

#: Tiny scenario settings that keep every sweep of the suite fast.
TINY = {"grid_size": 7, "deployments": 5}

HAZARDVAL = [sys.executable, "-m", "hazardval.cli"]


def drop_volatile(dataset: xr.Dataset) -> xr.Dataset:
    out = dataset.copy()
    # The content checksum covers every attribute, the volatile ones (time, command) too.
    out.attrs = {k: v for k, v in dataset.attrs.items() if k not in (*VOLATILE_ATTRS, "content_checksum")}
    return out


def assert_same_dataset(a: xr.Dataset, b: xr.Dataset):
    """Identical but for the volatile provenance attributes, arrays bit for bit."""
    a, b = drop_volatile(a), drop_volatile(b)
    xr.testing.assert_identical(a, b)  # same variables, coordinates, attributes and values
    for name in a.data_vars:  # ... and the metrics bit for bit (-0.0 vs 0.0, NaN payloads)
        x, y = a[name].values, b[name].values
        assert x.dtype == y.dtype == np.float64, name
        assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), f"{name} differs bitwise"


def one_line_error_text(stderr: str, *words) -> str:
    """``stderr`` is one ``hazardval: error:`` line, no traceback, naming every word; the line."""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    assert lines[0].startswith("hazardval: error:"), lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def one_line_error(result: subprocess.CompletedProcess, *words) -> str:
    """A command that failed with status 2 and :func:`one_line_error_text` on stderr."""
    assert result.returncode == 2, (result.returncode, result.stderr)
    return one_line_error_text(result.stderr, *words)


def env():
    """Environment of the subprocesses: UTF-8 output, the package importable."""
    out = dict(os.environ)
    out["PYTHONIOENCODING"] = "utf-8"
    root = str(Path(__file__).resolve().parent.parent)
    out["PYTHONPATH"] = root + (os.pathsep + out["PYTHONPATH"] if out.get("PYTHONPATH") else "")
    return out


def run_cli(args, *, cwd=None, timeout=120):
    """Run the command line in a subprocess: ``CompletedProcess`` with text output."""
    return subprocess.run([*HAZARDVAL, *args], cwd=cwd, env=env(), capture_output=True, text=True,
                          timeout=timeout)


def run_cli_in_process(args, capsys):
    """Run the command line in this process (``hazardval.cli.main``), its output caught by
    pytest's ``capsys``: a ``CompletedProcess`` as :func:`run_cli` returns, without the
    second or two a new Python process takes to import the package."""
    from hazardval import cli

    capsys.readouterr()  # drop anything printed before
    try:
        cli.main(list(args))
        status = 0
    except SystemExit as done:
        status = done.code if isinstance(done.code, int) else (0 if done.code is None else 1)
    out = capsys.readouterr()
    return subprocess.CompletedProcess([*HAZARDVAL, *args], status, out.out, out.err)


def kill_group(process: subprocess.Popen):
    """SIGKILL a process started with ``start_new_session=True`` and all its children."""
    if process.poll() is None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, signal.SIGKILL)
    with contextlib.suppress(Exception):
        process.wait(timeout=120)


def chunk_files(folder: Path):
    return sorted(p for p in Path(folder).glob("*.npy")) if Path(folder).is_dir() else []


@contextlib.contextmanager
def dask_processes(tmp_path: Path, n_workers: int = 2, timeout: float = 60.0):
    """A ``dask scheduler`` and ``n_workers`` single-threaded ``dask worker`` processes on
    127.0.0.1 (free ports), each its own process (no nanny, so a SIGKILL really loses the
    worker). Yields ``(address, [worker Popen, ...])``; everything is killed on exit.
    """
    file = tmp_path / "scheduler.json"
    log = tmp_path / "dask-logs"
    log.mkdir()
    started = []

    def spawn(name, args):
        handle = open(log / f"{name}.log", "wb")
        process = subprocess.Popen([sys.executable, "-m", *args], stdout=handle, stderr=subprocess.STDOUT,
                                   env=env(), cwd=tmp_path, start_new_session=True)
        handle.close()
        started.append(process)
        return process

    try:
        spawn("scheduler", ["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                            "--no-dashboard", "--scheduler-file", str(file)])
        workers = [
            spawn(f"worker{i}", ["distributed.cli.dask_worker", "--scheduler-file", str(file), "--nthreads", "1",
                                 "--no-nanny", "--no-dashboard", "--host", "127.0.0.1", "--death-timeout", "60",
                                 "--name", f"w{i}"])
            for i in range(n_workers)
        ]
        deadline = time.monotonic() + timeout
        address = None
        while time.monotonic() < deadline:
            if file.exists():
                with contextlib.suppress(ValueError):
                    address = json.loads(file.read_text())["address"]
                    break
            time.sleep(0.05)
        assert address, "dask scheduler did not start:\n" + _logs(log)
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(n_workers, timeout=max(1.0, deadline - time.monotonic()))
        yield address, workers
    finally:
        for process in reversed(started):
            kill_group(process)


def _logs(folder: Path) -> str:
    return "\n".join(f"--- {p.name}\n{p.read_text(errors='replace')[-2000:]}" for p in sorted(folder.glob("*.log")))


def parameters_cell(path) -> dict:
    """``{name: (annotation as written, default as written)}`` of a notebook's papermill parameters cell;
    every statement of the cell must be ``name: type = default``."""
    import ast

    import nbformat

    cells = [c.source for c in nbformat.read(str(path), as_version=4).cells
             if c.cell_type == "code" and "parameters" in c.metadata.get("tags", [])]
    assert len(cells) == 1, path
    out = {}
    for node in ast.parse(cells[0]).body:
        assert isinstance(node, ast.AnnAssign) and node.value is not None, ast.unparse(node)
        out[node.target.id] = (ast.unparse(node.annotation), ast.get_source_segment(cells[0], node.value))
    return out
