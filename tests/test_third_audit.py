"""The hard edges of the third reliability audit (issue 22): each test is named after the defect it pins.

Defects (numbered as in the audit): 2 memory bounded by the work (the bootstrap of the
intervals streams); 3 the Python API's limits and Ctrl-C; 4 a full disk on the first
checkpoint; 6 notebook paths inside ``book/``; 8 journal paths relative to the checkout;
9 duplicate JSON keys; 10 quoted input shortened in errors.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import hazardval as hv
from hazardval.model.scenario import check_scenario
from hazardval.analysis import aggregate
from hazardval.analysis import statistics
from hazardval.errors import HazardvalError
from hazardval.model import execution

import sweep_helpers as H


# --------------------------------------------------------------------------- 2: memory bounded by the work
METRICS = ("entropy_reduction", "losses")


def _sweep_like(n_scenarios, n_seeds, metrics=METRICS):
    """A sweep-shaped dataset of ``n_scenarios`` structures, one objective, random runs."""
    rng = np.random.default_rng(7)
    dims = ("structure", "density", "lethality", "objective", "seed")
    shape = (n_scenarios, 1, 1, 1, n_seeds)
    data = {m: (dims, rng.normal(10.0, 3.0, shape)) for m in metrics}
    coords = {"structure": [f"s{i}" for i in range(n_scenarios)], "density": [0.1], "lethality": [0.7],
              "objective": ["shannon"], "seed": np.arange(n_seeds)}
    return xr.Dataset(data, coords=coords)


@pytest.mark.slow  # a 40,000-seed bootstrap: seconds with the JIT, minutes as plain Python
def test_defect2_bootstrap_memory_does_not_grow_with_the_seeds():
    dataset = _sweep_like(2, 8000)  # 2,000 resamples of 16,000 runs: 256 MiB of counts each copy before
    aggregate(dataset, metrics=METRICS, n_boot=20)  # compile the kernel outside the measurement
    tracemalloc.start()
    try:
        aggregate(dataset, metrics=METRICS, n_boot=2000)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 48 * 2**20, f"the bootstrap held {peak / 2**20:.0f} MiB"  # was ~1.3 GiB


def test_defect2_streamed_bootstrap_is_the_same_whatever_the_block_and_close_to_the_whole_one():
    values = np.random.default_rng(3).normal(size=(2 * 3000, 4))
    streamed = [statistics._streamed_means(values, 300, 2, 3000, 5, block) for block in (1, 48_000, 2**30)]
    for other in streamed[1:]:
        assert np.array_equal(streamed[0].view(np.uint64), other.view(np.uint64))
    whole = (statistics.seed_resample_counts(300, 2, 3000, 5) @ values) / 6000  # the same draws
    np.testing.assert_allclose(streamed[0], whole, rtol=1e-12, atol=1e-14)


def test_defect2_small_designs_keep_their_intervals_bit_for_bit():
    dataset = _sweep_like(36, 50)  # Stage 2's shape: the whole counts, as before
    table = aggregate(dataset, metrics=METRICS, n_boot=2000, seed=4)
    values = np.column_stack([statistics.run_values(dataset, m, "shannon").ravel()
                              for m in METRICS])
    boot = (statistics.seed_resample_counts(2000, 36, 50, 4) @ values) / (36 * 50)
    low, high = np.quantile(boot, [0.025, 0.975], axis=0)
    assert table.loc["shannon", ("entropy_reduction", "low")] == low[0]
    assert table.loc["shannon", ("losses", "high")] == high[1]


def test_defect2_the_estimate_covers_the_intervals_of_the_printed_table():
    from hazardval.experiments import estimate_cost, stage

    small, large = (estimate_cost(stage("stage1", seeds=n, objectives=["shannon"]), workers=1) for n in (1, 40_000))
    assert "analysis" in large.memory
    assert large.peak_memory < 2 * small.peak_memory  # bounded: not 24x the estimate any more


# --------------------------------------------------------------------------- 3: the API's limits and Ctrl-C
@pytest.mark.parametrize("settings, words", [
    (dict(deployments=10**9), ["deployments=1,000,000,000", "limits={'deployments'"]),
    (dict(n_clusters=10**9), ["n_clusters=1,000,000,000", "limits={'clusters'"]),
    (dict(horizon=9, connectivity=8), ["11,965,435 sets", "limits={'sets'"]),
])
def test_defect3_api_refuses_what_the_command_line_refuses_at_once(settings, words):
    start = time.monotonic()
    scenario = hv.Scenario(**settings)  # a value: its cost is checked by what runs it
    with pytest.raises(HazardvalError) as error:
        hv.simulate(scenario, "shannon", 0)
    assert time.monotonic() - start < 5
    line = error.value.one_line()
    assert "\n" not in line
    for word in words:
        assert word in line, (word, line)


def test_defect3_raised_limits_admit_the_scenario():
    crowded = hv.Scenario(grid_size=5, n_clusters=20_000, deployments=1, horizon=1)
    with pytest.raises(HazardvalError, match="more than the limit clusters=10,000"):
        hv.make_world(crowded, 0)
    assert hv.make_world(crowded, 0, limits={"clusters": 20_000}).hazards.shape == (5, 5)
    run = hv.simulate(crowded, "shannon", 0, limits={"clusters": 20_000})
    assert np.array_equal(run.world.hazards, hv.make_world(crowded, 0, limits={"clusters": 20_000}).hazards)
    long = hv.Scenario(deployments=2 * 10**8)
    with pytest.raises(HazardvalError, match="deployments=200,000,000"):
        check_scenario(long)
    assert check_scenario(long, limits={"deployments": "2e8"}) is long


def test_defect3_runs_cut_into_kernel_blocks_are_bit_identical(monkeypatch):
    scenario = hv.Scenario(grid_size=9, deployments=30)
    whole = hv.simulate(scenario, "behavioral(alpha=0.8,eta=2)", seed=3, trace=True)
    seeds = execution.simulate_seeds(scenario, "shannon", range(7))
    monkeypatch.setattr(execution, "KERNEL_WORK", 1)  # one deployment (or one run) per kernel call
    cut = hv.simulate(scenario, "behavioral(alpha=0.8,eta=2)", seed=3, trace=True)
    assert cut.metrics == whole.metrics
    assert np.array_equal(cut.final_belief, whole.final_belief)
    xr.testing.assert_identical(cut.trace, whole.trace)
    assert np.array_equal(execution.simulate_seeds(scenario, "shannon", range(7)).view(np.uint64),
                          seeds.view(np.uint64))
    monkeypatch.setattr(execution, "KERNEL_WORK", 623 * 60)  # batches of two 30-deployment runs
    assert np.array_equal(execution.simulate_seeds(scenario, "shannon", range(7)).view(np.uint64),
                          seeds.view(np.uint64))


LONG_CALLS = {
    "one long run": "hv.simulate(hv.Scenario(deployments=10**7), 'shannon', seed=0)",
    "many short runs": "simulate_seeds(scenario, 'shannon', range(5000), worlds)",
}


@pytest.mark.slow  # a real process
@pytest.mark.parametrize("call", list(LONG_CALLS), ids=list(LONG_CALLS))
def test_defect3_ctrl_c_stops_a_long_api_call(call):
    script = textwrap.dedent(f"""
        import hazardval as hv
        from hazardval.model.execution import simulate_seeds
        from hazardval.model.world import make_world
        hv.simulate(hv.Scenario(deployments=2), 'shannon', seed=0)  # compiled or loaded
        scenario = hv.Scenario(deployments=2000)  # 5,000 runs of ~15 ms
        worlds = [make_world(scenario, seed) for seed in range(5000)]
        print('started', flush=True)
        {LONG_CALLS[call]}
        print('finished', flush=True)
    """)
    process = subprocess.Popen([sys.executable, "-c", script], env=H.env(), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        assert process.stdout.readline().strip() == "started"
        time.sleep(1.0)  # inside the long call
        process.send_signal(signal.SIGINT)
        start = time.monotonic()
        out, err = process.communicate(timeout=60)
        stopped = time.monotonic() - start
    finally:
        H.kill_group(process)
    assert "finished" not in out and "KeyboardInterrupt" in err, err[-2000:]
    assert stopped < 3, f"stopped {stopped:.1f} s after Ctrl-C"  # was minutes (ignored until the call ended)


# --------------------------------------------------------------------------- 4: a full disk on the first checkpoint
TINY = ["sweep", "stage1", "--seeds", "2", "--objective", "shannon", "--set", "grid_size=7", "--set", "deployments=3",
        "--no-progress", "--workers", "1"]


def _refused(result, *words):
    """Status 2, the last stderr line the one ``hazardval: error:`` line (after the cost estimate)."""
    assert result.returncode == 2, (result.returncode, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert "Traceback" not in result.stderr
    assert [line for line in lines if line.startswith("hazardval: error:")] == lines[-1:], result.stderr
    for word in words:
        assert word in lines[-1], (word, lines[-1])


def test_defect4_full_disk_on_the_first_checkpoint_leaves_nothing_that_blocks_the_same_command(tmp_path, capsys,
                                                                                               monkeypatch):
    real = os.open
    folder = tmp_path / "x.nc.partial"

    def full(path, flags, *args, **kwargs):  # every new file in the checkpoint folder: no space left
        if str(path).startswith(str(folder)) and flags & os.O_CREAT:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", full)
    result = H.run_cli_in_process([*TINY, "--out", str(tmp_path / "x.nc")], capsys)
    _refused(result, os.strerror(errno.ENOSPC), "nothing was written")
    assert not folder.exists(), "an empty checkpoint folder was left"  # (it blocked the same command)
    monkeypatch.undo()
    again = H.run_cli_in_process([*TINY, "--out", str(tmp_path / "x.nc")], capsys)
    assert again.returncode == 0, again.stderr


def test_defect4_empty_checkpoint_folder_of_an_earlier_run_is_replaced(tmp_path, capsys):
    (tmp_path / "x.nc.partial").mkdir()  # what the earlier versions left after a full disk
    result = H.run_cli_in_process([*TINY, "--out", str(tmp_path / "x.nc")], capsys)
    assert result.returncode == 0, result.stderr
    assert not (tmp_path / "x.nc.partial").exists() and (tmp_path / "x.nc").exists()


# --------------------------------------------------------------------------- 6: notebook paths inside book/
REPO = Path(__file__).resolve().parent.parent


def _repo_copy(tmp_path):
    root = tmp_path / "repo"
    shutil.copytree(REPO / "notebooks", root / "notebooks")
    (root / "book").mkdir()
    shutil.copy2(REPO / "_config.yml", root / "_config.yml")
    return root


def _reproduce_refused(root, capsys, monkeypatch, *args):
    from hazardval.book import reproduce as rp
    from hazardval.cli import main

    def no_kernel(*args, **kwargs):
        raise AssertionError("a notebook started")

    monkeypatch.setattr(rp, "run_notebook", no_kernel)
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--root", str(root), "--no-build", "--no-progress", *args])
    assert done.value.code == 2
    return capsys.readouterr().err


@pytest.mark.parametrize("value, problem", [
    ("~", "~"), ("~/data", "~"), ("~root", "~"), (".", "book/ itself"), ("./", "book/ itself"), ("data/..", ".."),
    ("_build", "_build"), ("_build/html", "_build"), ("/tmp", "absolute"), ("../data", ".."),
])
@pytest.mark.parametrize("notebook", ["03_stage1", "05_reproduction_report"])
def test_defect6_data_dir_must_be_a_folder_inside_book(tmp_path, capsys, monkeypatch, notebook, value, problem):
    root = _repo_copy(tmp_path)
    err = _reproduce_refused(root, capsys, monkeypatch, "--only", notebook, "-p", f"{notebook}:data_dir={value}")
    H.one_line_error_text(err, "data_dir must be a folder inside book/", problem)
    assert sorted(p.name for p in root.iterdir()) == ["_config.yml", "book", "notebooks"]
    assert list((root / "book").iterdir()) == []


def test_defect6_data_dir_through_a_link_out_of_the_book_is_refused(tmp_path, capsys, monkeypatch):
    root = _repo_copy(tmp_path)
    (tmp_path / "elsewhere").mkdir()
    (root / "book" / "out").symlink_to(tmp_path / "elsewhere")
    err = _reproduce_refused(root, capsys, monkeypatch, "--only", "03_stage1", "-p", "03_stage1:data_dir=out/data")
    H.one_line_error_text(err, "data_dir must be a folder inside book/", "resolves outside")
    assert list((tmp_path / "elsewhere").iterdir()) == []


# --------------------------------------------------------------------------- 8: journal paths relative to the checkout
class _Killed(BaseException):
    """Stands for SIGKILL between writing the journal and making its moves."""


def test_defect8_a_copied_checkout_finishes_its_own_publish_never_the_originals(tmp_path, monkeypatch):
    from hazardval.book import build as B

    original = tmp_path / "original"
    book, staged = original / "book", original / ".book-staging"
    for folder, text in ((book, "old"), (staged, "new")):
        folder.mkdir(parents=True)
        (folder / "03_stage1.ipynb").write_text(f"{text} page")
    monkeypatch.setattr(B, "finish_publish", lambda root: (_ for _ in ()).throw(_Killed))
    with pytest.raises(_Killed):
        B.publish(original, [(staged / "03_stage1.ipynb", book / "03_stage1.ipynb")])
    monkeypatch.undo()
    copy = tmp_path / "copy"
    shutil.copytree(original, copy)
    assert B.finish_publish(copy)
    assert (copy / "book" / "03_stage1.ipynb").read_text() == "new page"
    assert (book / "03_stage1.ipynb").read_text() == "old page", "the copy finished the original's publish"
    assert (staged / "03_stage1.ipynb").read_text() == "new page" and (original / B.JOURNAL).exists()
    assert "original" not in (original / B.JOURNAL).read_text()  # relative paths only


def test_defect8_a_journal_naming_another_checkout_is_one_line(tmp_path):
    from hazardval.book import build as B

    (tmp_path / B.JOURNAL).write_text(json.dumps({"moves": [
        {"source": "/elsewhere/.book-staging/a", "target": "/elsewhere/book/a", "old": "/elsewhere/t/0"}],
        "remove": []}))
    with pytest.raises(HazardvalError) as error:
        B.finish_publish(tmp_path)
    assert "outside this checkout" in str(error.value) and "\n" not in error.value.one_line()


# --------------------------------------------------------------------------- 9: duplicate JSON keys
@pytest.mark.parametrize("item", ['03_stage1:scenario={"horizon": 5, "horizon": 6}',
                                  "03_stage1:scenario={'horizon': 5, 'horizon': 6}",
                                  '03_stage1:limits={"sets": "6e6", "sets": "7e6"}'])
def test_defect9_repeated_key_in_a_notebook_dict_is_refused(tmp_path, capsys, monkeypatch, item):
    root = _repo_copy(tmp_path)
    err = _reproduce_refused(root, capsys, monkeypatch, "--only", "03_stage1", "-p", item)
    H.one_line_error_text(err, "must not repeat a key", "is given twice")


@pytest.mark.parametrize("args, words", [
    (["--set", 'prior={"a": 1, "a": 2}'], ["must not repeat a key", "'a' is given twice"]),
    (["--set", "horizon=5", "--set", "horizon=6"], ["'horizon' is given twice"]),
    (["--limit", "sets=6000000", "--limit", "sets=7000000"], ["limit 'sets' is given twice"]),
])
def test_defect9_repeated_keys_on_the_command_line_are_refused(capsys, monkeypatch, args, words):
    from hazardval.experiments import sweep as experiments

    monkeypatch.setattr(experiments, "run_chunk", lambda *a: (_ for _ in ()).throw(AssertionError("work started")))
    H.one_line_error(H.run_cli_in_process(["sweep", "stage1", "--seeds", "1", "--workers", "1", *args], capsys), *words)


# --------------------------------------------------------------------------- 10: quoted input shortened
@pytest.mark.parametrize("args", [
    ["--objective", "x" * 100_000],
    ["--objective", f"behavioral(alpha={'1' * 5000},eta=2)"],
    ["--set", f"grid_size={'9' * 5000}"],
    ["--structures", "gradient", "--set", "gradient_power=1e308"],
    ["--densities", "0.1," + "x" * 10_000],
])
def test_defect10_errors_quote_at_most_about_80_characters_of_the_input(tmp_path, capsys, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    line = H.one_line_error(H.run_cli_in_process(["sweep", "stage1", "--seeds", "1", *args], capsys))
    assert len(line) < 400, f"{len(line)} characters: {line[:200]}"
    assert list(tmp_path.iterdir()) == []


def test_defect10_shown_keeps_start_and_end():
    from hazardval.errors import shown

    assert shown("abc") == "'abc'"
    long = shown("a" * 50 + "b" * 100 + "z")
    assert len(long) == 80 and long.startswith("'aaa") and long.endswith("bz'") and "..." in long
    assert "digits" in shown(10**5000)  # not even Python's str() converts it
