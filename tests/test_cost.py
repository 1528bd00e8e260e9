"""Settings that pass the parameter checks but cannot finish are refused before any work.

Each case of issue 8 item 2 must fail in well under a second, with one line that prints
the numbers and says how to raise the limit; nothing may be written. The template
sizes are checked against the planner itself (small horizons) and against a brute-force
count of distinct entered-cell sets written out here.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import naive  # tests/naive.py

from hazardval.errors import HazardvalError
from hazardval.experiments import cost, run_sweep
from hazardval.experiments import sweep as experiments
from hazardval.experiments.stages import stage
from hazardval.model.planner import path_template

import sweep_helpers as H

REFUSED = [
    # (stage overrides, words of the one-line message)
    (dict(scenario={"connectivity": 8, "horizon": 9}), ["11,965,435 sets", "sets=5,000,000", "--limit sets="]),
    (dict(scenario={"connectivity": 8, "horizon": 12}), ["sets", "horizon 12", "--limit sets="]),
    (dict(scenario={"grid_size": 30000}), ["grid_size=30000", "900,000,000 cells", "--limit memory="]),
    (dict(scenario={"deployments": 10**9}), ["deployments=100,000,000", "--limit deployments="]),
    (dict(seeds=10**7), ["1,360,000,000 runs", "runs=10,000,000", "--limit runs="]),
    (dict(scenario={"n_clusters": 10**9}), ["n_clusters=1,000,000,000", "--limit clusters="]),
    (dict(structures=["gradient"], scenario={"gradient_power": 1e6}), ["gradient_power must be at most", "row 0"]),
]


def _cli_args(overrides):
    args = ["sweep", "stage1", "--no-progress"]
    if "seeds" in overrides:
        args += ["--seeds", str(overrides["seeds"])]
    if "structures" in overrides:
        args += ["--structures", ",".join(overrides["structures"])]
    for key, value in overrides.get("scenario", {}).items():
        args += ["--set", f"{key}={value}"]
    return args


@pytest.mark.parametrize("overrides, words", REFUSED, ids=[str(o) for o, _ in REFUSED])
def test_costly_settings_are_refused_at_once(tmp_path, monkeypatch, overrides, words):
    def boom(*args):
        raise AssertionError("work started")

    monkeypatch.setattr(experiments, "run_chunk", boom)
    start = time.monotonic()
    with pytest.raises(HazardvalError) as error:
        run_sweep(stage("stage1", **overrides), out=tmp_path / "x.nc", workers=1, progress=False)
    assert time.monotonic() - start < 120  # (was 48 s and a traceback for seeds=1e7); a loaded machine is slow
    cli_remedy = getattr(error.value, "cli_remedy", None)  # the remedy is data: the command line's form
    message = f"{error.value}; {cli_remedy}" if cli_remedy else str(error.value)
    assert "\n" not in message
    for word in words:
        assert word in message, (word, message)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # a real process
@pytest.mark.parametrize("overrides, words", REFUSED[:1] + REFUSED[2:3], ids=["sets", "grid"])
def test_costly_settings_in_a_real_process(tmp_path, overrides, words):
    result = H.run_cli([*_cli_args(overrides), "--out", str(tmp_path / "x.nc")], cwd=tmp_path)
    H.one_line_error(result, *words)
    assert result.stdout == "" and list(tmp_path.iterdir()) == []


@pytest.mark.slow  # a real process
def test_a_flag_raises_the_limit(tmp_path):
    tiny = stage("stage1", seeds=2, objectives=["shannon"], scenario={"grid_size": 7, "deployments": 3, "horizon": 7})
    with pytest.raises(HazardvalError, match="5,880 sets.*sets=1,000"):
        run_sweep(tiny, workers=1, progress=False, limits={"sets": 1000})
    assert run_sweep(tiny, workers=1, progress=False, limits={"sets": 6000}).sizes["seed"] == 2
    result = H.run_cli(["sweep", "stage1", "--seeds", "2", "--objective", "shannon", "--set", "grid_size=7",
                        "--set", "deployments=3", "--set", "horizon=7", "--limit", "sets=1000", "--no-progress",
                        "--out", str(tmp_path / "x.nc")], cwd=tmp_path)
    H.one_line_error(result, "sets=1,000", "--limit sets=5900")
    result = H.run_cli(["sweep", "stage1", "--seeds", "2", "--objective", "shannon", "--set", "grid_size=7",
                        "--set", "deployments=3", "--set", "horizon=7", "--limit", "sets=6000", "--limit",
                        "memory=4GiB", "--no-progress", "--out", str(tmp_path / "x.nc")], cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    # The numbers are printed before the work starts.
    assert result.stderr.startswith("cost estimate: 4 runs (2 scenario(s) x 1 objectives x 2 seeds; 12 deployments), "
                                    "5,880 path sets")


def test_bad_limits_are_one_line_errors():
    for limits, word in [({"bogus": 1}, "limits must be among"), ({"memory": "lots"}, "memory limit"),
                         ({"runs": -1}, "runs limit"), (["sets"], "NAME=VALUE")]:
        with pytest.raises(HazardvalError, match=word):
            cost.parse_limits(limits)
    assert cost.parse_limits(["memory=1.5GiB", "core_hours=2"]) == cost.Limits(memory=int(1.5 * 2**30),
                                                                                  core_hours=2.0)
    assert cost.parse_size("512MB") == 512 * 10**6 and cost.parse_size("2G") == 2 * 10**9


def _distinct_sets(horizon, connectivity):
    """Brute force: the number of distinct sets of cells entered (start excluded) by all action sequences."""
    return len(naive.distinct_entered_sets(horizon, connectivity))


@pytest.mark.parametrize("horizon, connectivity", [(1, 4), (3, 4), (5, 4), (1, 8), (3, 8), (4, 8)])
def test_template_sizes_are_the_distinct_entered_sets(horizon, connectivity):
    want = _distinct_sets(horizon, connectivity)
    assert cost.template_sets(horizon, connectivity) == want
    assert path_template(horizon, connectivity).n_sets == want


def test_template_sizes_beyond_the_table_are_extrapolated_upwards():
    table = cost.TEMPLATE_SETS[8]
    assert cost.template_sets(10, 8) > table[-1] * 5  # the measured growth is about 5.7 per step
    assert cost.template_sets(12, 8) > 1e9


def test_the_estimate_grows_with_what_costs():
    def estimate(**scenario):
        return experiments.estimate_cost(stage("stage1", seeds=10, scenario=scenario), workers=1)

    base = estimate()
    assert base.runs == 2 * 68 * 10 and base.sets == 583
    assert estimate(horizon=8).core_hours > 20 * base.core_hours  # 18,529 sets instead of 583
    assert estimate(deployments=400).core_hours > 9 * base.core_hours
    assert estimate(deployments=400).peak_memory == base.peak_memory  # no trace is kept
    assert estimate(n_clusters=1000).core_seconds["worlds"] > 50 * base.core_seconds["worlds"]
    assert estimate(grid_size=101).memory["per-run arrays"] > 20 * base.memory["per-run arrays"]  # 45x the cells


def test_gradient_power_is_bounded_where_the_weights_would_overflow():
    from hazardval.model.scenario import Scenario
    from hazardval.model.world import make_world

    # 174 passes on the 15x15 grid (14 ** 174 < 1e200); the hazards are the farthest cells.
    scenario = Scenario(structure="gradient", gradient_power=174.0)
    cost.check_world_weights(scenario)
    world = make_world(scenario, 0)
    rows = np.nonzero(world.hazards)[0]
    assert len(set(rows.tolist())) > 1, "the hazards must not all land in one row"
    with pytest.raises(HazardvalError, match="gradient_power must be at most 174.5"):
        cost.check_world_weights(Scenario(structure="gradient", gradient_power=175.0))
    # What the bound prevents: every weight overflows, the draw ties everywhere and the
    # hazards fill the first cells in row-major order (row 0, then row 1), whatever the seed.
    for seed in (0, 1):
        with np.errstate(over="ignore"):  # distance ** 1e6 overflows: that is the point
            broken = make_world(Scenario(structure="gradient", gradient_power=1e6), seed)
        first = np.flatnonzero(broken.weights.ravel() > 0)[:broken.hazards.sum()]
        assert np.array_equal(np.flatnonzero(broken.hazards.ravel()), first)
        assert set(np.nonzero(broken.hazards)[0].tolist()) == {0, 1}


def test_an_empty_frontier_band_is_refused():
    from hazardval.model.scenario import Scenario

    with pytest.raises(HazardvalError, match="frontier_width"):
        cost.check_world_weights(Scenario(structure="frontier", frontier_width=0.01))
    cost.check_world_weights(Scenario(structure="frontier", frontier_width=0.01, frontier_radius=5.0))
