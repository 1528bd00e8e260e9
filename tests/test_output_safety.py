"""Outputs are written safely: never through a non-regular path, locked, atomic, and a full
disk or an I/O error is one line with nothing temporary left behind (issue 8 items 1, 3, 5).
"""

from __future__ import annotations

import os
import shutil
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from hazardval.errors import HazardvalError
from hazardval.experiments import files, run_sweep
from hazardval.experiments.stages import stage

import sweep_helpers as H

TINY_ARGS = ["sweep", "stage1", "--seeds", "2", "--objective", "shannon", "--set", "grid_size=7", "--set",
             "deployments=3", "--no-progress", "--workers", "1"]


# --------------------------------------------------------------------------- non-regular paths
@pytest.mark.slow  # a real process
def test_dev_null_is_refused_and_left_a_device(tmp_path):
    before = os.stat("/dev/null")
    result = H.run_cli([*TINY_ARGS, "--out", "/dev/null"], cwd=tmp_path)
    H.one_line_error(result, "out must be a regular file or a new path", "/dev/null is a character device")
    after = os.lstat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
    assert not Path("/dev/null.partial").exists() and not Path("/dev/.null.lock").exists()


@pytest.mark.slow  # a real process
def test_fifo_is_refused_and_left_a_fifo(tmp_path):
    fifo = tmp_path / "x.nc"
    os.mkfifo(fifo)
    result = H.run_cli([*TINY_ARGS, "--out", str(fifo)], cwd=tmp_path)
    H.one_line_error(result, "is a FIFO")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.nc"]


@pytest.mark.slow  # a real process
def test_symlink_is_refused_and_its_target_untouched(tmp_path):
    target = tmp_path / "target.nc"
    target.write_bytes(b"keep me")
    link = tmp_path / "link.nc"
    link.symlink_to(target)
    result = H.run_cli([*TINY_ARGS, "--out", str(link)], cwd=tmp_path)
    H.one_line_error(result, "is a symbolic link")
    assert link.is_symlink() and target.read_bytes() == b"keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.nc", "target.nc"]


def test_atomic_write_checks_the_target_again_before_the_rename(tmp_path):
    # A FIFO that appears after the early check is not replaced either.
    out = tmp_path / "x.bin"
    os.mkfifo(out)
    with pytest.raises(HazardvalError, match="is a FIFO"):
        files.atomic_write(out, b"data")
    assert stat.S_ISFIFO(os.lstat(out).st_mode) and sorted(p.name for p in tmp_path.iterdir()) == ["x.bin"]


def test_atomic_write_replaces_a_regular_file(tmp_path):
    out = tmp_path / "x.bin"
    out.write_bytes(b"old")
    files.atomic_write(out, b"new" * 1000)
    assert out.read_bytes() == b"new" * 1000 and sorted(p.name for p in tmp_path.iterdir()) == ["x.bin"]


@pytest.mark.slow  # a real process
def test_writer_killed_mid_write_leaves_no_file(tmp_path):
    # 1 GiB written in a child, SIGKILLed after a moment: the target never appears; the
    # hidden temporary file is removed by the next run onto the same output.
    script = textwrap.dedent(f"""
        import sys
        from hazardval.experiments import files
        print("start", flush=True)
        files.atomic_write({str(tmp_path / 'big.bin')!r}, bytes(2**30))
    """)
    child = subprocess.Popen([sys.executable, "-c", script], env=H.env(), stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "start"
        time.sleep(0.5)
        assert child.poll() is None, "the write finished before the kill; make it bigger"
        child.send_signal(signal.SIGKILL)
        assert child.wait(120) == -signal.SIGKILL
    finally:
        H.kill_group(child)
    assert [p.name for p in tmp_path.iterdir() if not (p.name.startswith(".big.bin.") and p.name.endswith(".tmp"))] == []
    files.remove_stale_temporaries(tmp_path / "big.bin")
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- locks
@pytest.mark.slow  # a real process
def test_second_sweep_onto_a_locked_output_stops_with_a_clear_message(tmp_path):
    out = tmp_path / "x.nc"
    with files.output_lock(out):
        start = time.monotonic()
        result = H.run_cli([*TINY_ARGS, "--out", str(out)], cwd=tmp_path)
        assert time.monotonic() - start < 120
    H.one_line_error(result, f"out {out} is in use by another hazardval process", "wait for it")
    assert not out.exists() and not (tmp_path / "x.nc.partial").exists()
    # Released: the lock file is gone and the same command now works.
    assert not files.lock_path(out).exists()
    assert H.run_cli([*TINY_ARGS, "--out", str(out)], cwd=tmp_path).returncode == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.nc"]


@pytest.mark.slow  # a real process
def test_concurrent_sweeps_onto_one_output(tmp_path):
    out = tmp_path / "x.nc"
    slow = ["sweep", "stage1", "--seeds", "3000", "--set", "grid_size=9", "--workers", "1", "--no-progress",
            "--out", str(out)]
    first = subprocess.Popen([*H.HAZARDVAL, *slow], env=H.env(), cwd=tmp_path, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not H.chunk_files(tmp_path / "x.nc.partial"):
            assert first.poll() is None and time.monotonic() < deadline, first.communicate()
            time.sleep(0.02)
        second = H.run_cli(slow, cwd=tmp_path)
        assert first.poll() is None, "the first sweep ended before the second one tried; make it longer"
        H.one_line_error(second, "is in use by another hazardval process")
    finally:
        H.kill_group(first)
    # The lock file the killed sweep left is not held: another sweep takes the output (it
    # gets as far as the checkpoint, made with other parameters, then starts afresh).
    H.one_line_error(H.run_cli([*TINY_ARGS, "--out", str(out)], cwd=tmp_path), "different parameters")
    assert H.run_cli([*TINY_ARGS, "--fresh", "--out", str(out)], cwd=tmp_path).returncode == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.nc"]


# --------------------------------------------------------------------------- full disk
@pytest.fixture
def small_disk(tmp_path):
    """A 256 KiB tmpfs: mounted where this process may (root, CAP_SYS_ADMIN), else a skip
    that says why."""
    mount = tmp_path / "disk"
    mount.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root and mount(8); cannot simulate a full disk here")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mount)], capture_output=True,
                          text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs to simulate a full disk: {done.stderr.strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


@pytest.mark.slow  # a real process
def test_full_disk_at_the_final_write_is_one_line_and_keeps_the_checkpoint(small_disk):
    # 2 x 20 seeds x 68 methods: the checkpoint chunks fit, the final netCDF file does not.
    out = small_disk / "x.nc"
    result = H.run_cli(["sweep", "stage1", "--seeds", "20", "--set", "grid_size=7", "--set", "deployments=3",
                        "--workers", "1", "--no-progress", "--out", str(out)], cwd=small_disk)
    line = H.one_line_error_text(result.stderr.splitlines()[-1] + "\n", "could not write", "No space left on device")
    assert result.returncode == 2 and result.stderr.count("\n") == 2, result.stderr  # the estimate, then the error
    assert f"could not write {out}" in line
    leftovers = sorted(p.name for p in small_disk.iterdir())
    assert leftovers == ["x.nc.partial"], leftovers  # no temporary file, no lock, the checkpoint for a resume
    assert len(H.chunk_files(small_disk / "x.nc.partial")) == 4


def test_full_disk_while_checkpointing_is_one_line(small_disk):
    out = small_disk / "x.nc"
    (small_disk / "filler").write_bytes(bytes(200 * 1024))  # leaves room for the manifest, not for a chunk
    with pytest.raises(files.WriteError, match="could not write .*s000_seeds00000-00010.npy: No space left"):
        run_sweep(stage("stage1", seeds=10, scenario={"grid_size": 7, "deployments": 3}), out=out, workers=1,
                  progress=False)
    # The first chunk failed: no checkpoint is left to block the same command (issue 22, defect 4).
    assert sorted(p.name for p in small_disk.iterdir()) == ["filler"]


def test_io_errors_are_one_line(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    with pytest.raises(files.WriteError, match="could not write .*nothing was written"):
        files.atomic_write(folder / "x.bin", lambda name: (_ for _ in ()).throw(OSError(5, "Input/output error")))
    assert list(folder.iterdir()) == []
