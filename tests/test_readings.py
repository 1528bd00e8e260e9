"""Every reading of what the paper leaves unstated, against the naive oracle.

``hazardval.model.scenario.READINGS`` lists the readings (start in the path's visited set,
infeasible deployments, the chance constraint's risk and comparison, the restart cell,
hazard strikes, the failure cell's observation, malfunction per step or per cell, stay and
self-avoidance, the world's hazard count and protected cells). ``tests/naive.py``
implements each one from its description with plain loops and a brute-force planner; the
fast kernels must agree run for run, trace for trace.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import hazardval as hv
import naive  # tests/naive.py
from hazardval.model.scenario import READINGS

from test_execution import assert_matches_naive  # the shared run-for-run, trace-for-trace comparison

LABELS = ["shannon", "behavioral(alpha=0.8,eta=2)", "risk_penalized(eta=2)", "chance_constrained(delta=0.35)",
          "chance_constrained(delta=0.1)"]
SMALL = dict(grid_size=7, horizon=3, deployments=10, density=0.2)

# One non-default value per reading, and a few combinations the calibration visits.
SINGLE = [{name: value} for name, (default, allowed) in READINGS.items() for value in allowed if value != default]
COMBINED = [
    {"start_in_path": True, "infeasible": "skip"},
    {"start_in_path": True, "chance_risk": "total", "chance_comparison": "<"},
    {"allow_stay": False, "self_avoiding": True},
    {"allow_stay": False, "start_in_path": True, "restart": "base"},
    {"hazard_strikes": "every_visit", "failure_observed": True, "malfunction_per": "cell"},
]


def naive_readings(scenario):
    return dict(scenario.readings)


@pytest.mark.parametrize("changes", SINGLE + COMBINED, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()))
@pytest.mark.parametrize("label", LABELS)
def test_every_reading_matches_the_naive_episode(changes, label):
    for structure, seed in (("clustered", 0), ("frontier", 1), ("uniform", 2)):
        scenario = hv.Scenario(structure=structure, **SMALL, **changes)
        assert_matches_naive(scenario, label, seed)


def test_the_readings_change_what_happens():
    """Each run-time reading changes some metric on some seed (the option is not a no-op).

    A deployment can only be infeasible when the start is in the path (or stays are not
    allowed), so ``infeasible`` is tried with ``start_in_path``."""
    runtime = [c for c in SINGLE if not set(c) & {"hazard_count", "protected"}]
    for changes in runtime:
        base = hv.Scenario(structure="clustered", **{**SMALL, "horizon": 5}, start_in_path="infeasible" in changes)
        changed = False
        for seed, label in itertools.product(range(40), LABELS):  # some readings matter only on rare events
            a = hv.simulate(base, label, seed).metrics
            b = hv.simulate(base.replace(**changes), label, seed).metrics
            if a != b:
                changed = True
                break
        assert changed, changes


@pytest.mark.parametrize("changes", [{}, {"start_in_path": True}, {"allow_stay": False}, {"self_avoiding": True},
                                     {"allow_stay": False, "self_avoiding": True},
                                     {"chance_risk": "total"}, {"chance_comparison": "<"}],
                         ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()) or "defaults")
@pytest.mark.parametrize("label", LABELS + ["behavioral(alpha=0.5,eta=1)"])
def test_planner_readings_match_brute_force(changes, label):
    rng = np.random.default_rng(7)
    m = hv.parse_objective(label)
    for horizon in (1, 2, 4):
        scenario = hv.Scenario(grid_size=6, horizon=horizon, **changes)
        for _ in range(4):
            belief = rng.random((6, 6)) * rng.choice([0.3, 1.0])
            start = int(rng.integers(36))
            got = hv.plan(belief, scenario.lethality_map, start, m, scenario=scenario)
            ref = naive.brute_force_plan(belief, scenario.lethality_map, start, m.family, dict(m.params), horizon,
                                         readings=naive_readings(scenario), malfunction=scenario.malfunction)
            context = f"{label} H={horizon} {changes} start={start}"
            if ref is None:
                assert not got.feasible and got.value == -math.inf, context
                continue
            assert got.feasible, context
            assert got.actions == ref.action_names, context
            assert list(got.cells) == ref.cells, context
            assert got.value == pytest.approx(ref.value, abs=1e-12), context
            assert got.failure_risk == pytest.approx(ref.failure_risk, abs=1e-12), context


def test_chance_knife_edge_follows_the_comparison():
    """delta = 0.35 equals b0 * l = 0.5 * 0.7: one cell is feasible with <= and not with <."""
    belief = np.full((5, 5), 0.5)
    belief[2, 2] = 0.0
    lenient = hv.plan(belief, 0.7, (2, 2), "chance_constrained(delta=0.35)", horizon=1)
    strict = hv.plan(belief, 0.7, (2, 2), "chance_constrained(delta=0.35)", scenario=hv.Scenario(
        grid_size=5, horizon=1, chance_comparison="<"))
    assert lenient.failure_risk == 0.5 * 0.7 and len(lenient.cells) == 1
    assert strict.cells == () and strict.failure_risk == 0.0


def test_total_risk_chance_bound_is_the_paper_total_risk():
    """On the total risk, a path is feasible iff 1 - (1 - R)(1 - m)^H <= delta (closed form)."""
    scenario = hv.Scenario(grid_size=5, horizon=2, chance_risk="total", malfunction=0.05)
    belief = np.full((5, 5), 0.2)
    belief[2, 2] = 0.0
    for delta in (0.05, 0.1, 0.2, 0.3, 0.4, 0.5):
        got = hv.plan(belief, 0.7, (2, 2), f"chance_constrained(delta={delta})", scenario=scenario)
        total = 1 - (1 - got.failure_risk) * 0.95 ** 2 if got.feasible else None
        if (1 - 0.95 ** 2) > delta:  # even the empty path breaks the bound
            assert not got.feasible
        else:
            assert total <= delta + 1e-15
            # No more informative feasible path was left out: one more cell would break the bound.
            assert len(got.cells) == 2 or 1 - (1 - 0.14) ** (len(got.cells) + 1) * 0.95 ** 2 > delta


def test_protected_and_hazard_count_readings_of_the_world():
    for seed in range(20):
        scenario = hv.Scenario(structure="clustered", protected="base", grid_size=9, density=0.3)
        world = hv.make_world(scenario, seed)
        assert not world.hazards[scenario.base]
        assert world.hazards.sum() == round(0.3 * 81)
    # Bernoulli count: expected count equals the exact count (mean over many seeds within 4 sigma).
    scenario = hv.Scenario(structure="uniform", hazard_count="bernoulli", grid_size=9, density=0.2)
    counts = [hv.make_world(scenario, seed).hazards.sum() for seed in range(400)]
    admissible = 81 - 5
    p = round(0.2 * 81) / admissible
    sigma = math.sqrt(admissible * p * (1 - p) / len(counts))
    assert abs(np.mean(counts) - round(0.2 * 81)) < 4 * sigma
    assert len(set(counts)) > 3  # the count varies
    for seed in range(20):
        assert not hv.make_world(scenario, seed).hazards[scenario.base]


def test_readings_default_to_the_spec_and_share_the_random_keys():
    """Readings at their defaults leave the canonical parameters as before; no reading changes the
    random keys (common random numbers across readings), but every reading changes the scenario."""
    defaults = hv.Scenario()
    assert defaults.readings == {name: default for name, (default, _) in READINGS.items()}
    assert not set(READINGS) & set(defaults.canonical_parameters())
    for changes in SINGLE:
        other = defaults.replace(**changes)
        assert other.execution_key(3) == defaults.execution_key(3) and other.world_key(3) == defaults.world_key(3), changes
        assert other != defaults and set(changes) <= set(other.canonical_parameters()), changes
    assert hv.Scenario(frontier_width=1.5).world_key(3) != defaults.world_key(3)  # a shape is not a reading


@pytest.mark.parametrize("name", list(READINGS))
def test_bad_reading_values_are_refused_in_one_line(name):
    with pytest.raises(hv.HazardvalError, match=f"^{name} must be") as error:
        hv.Scenario(**{name: "nonsense"})
    assert "\n" not in str(error.value)


def test_total_chance_risk_needs_malfunction_per_step():
    with pytest.raises(hv.HazardvalError, match="chance_risk='total' needs malfunction_per='step'"):
        hv.Scenario(chance_risk="total", malfunction_per="cell")


def test_prior_density_reading():
    scenario = hv.Scenario(prior="density", density=0.2)
    expected = np.full((15, 15), 0.2)
    expected[7, 7] = 0.0
    np.testing.assert_array_equal(scenario.prior_map, expected)
    assert scenario == hv.Scenario(prior=0.2, density=0.2)  # the same behaviour, the same scenario
    with pytest.raises(hv.HazardvalError, match="^prior must be"):
        hv.Scenario(prior="uniform")
