"""The readings of which cells are safe: ``protected='none'`` and ``prior_safe='protected'``.

Each is checked against a computation written from its description (plain loops over the
counter-based uniforms, a hand-built prior map) and against the naive episode loop.
"""

from __future__ import annotations

import numpy as np
import pytest

import hazardval as hv
from hazardval.model.kernels import counter_uniform

from test_execution import assert_matches_naive

SMALL = dict(grid_size=7, horizon=3, deployments=10, density=0.2)


def naive_uniform_world(scenario, seed):
    """Hazards of the ``uniform`` structure with no protected cell: the ``round(density n^2)``
    cells with the largest uniform ``u_c`` (Efraimidis-Spirakis with equal weights)."""
    key = scenario.world_key(seed)
    n = scenario.grid_size
    u = [counter_uniform(key, 2, c, 0) for c in range(n * n)]
    chosen = sorted(range(n * n), key=lambda c: -u[c])[: round(scenario.density * n * n)]
    hazards = np.zeros(n * n, dtype=bool)
    hazards[chosen] = True
    return hazards.reshape(n, n)


def test_protected_none_draws_over_every_cell_the_base_included():
    scenario = hv.Scenario(structure="uniform", protected="none", grid_size=9, density=0.5)
    hit_base = 0
    for seed in range(40):
        world = hv.make_world(scenario, seed)
        np.testing.assert_array_equal(world.hazards, naive_uniform_world(scenario, seed))
        hit_base += bool(world.hazards[scenario.base])
    assert 10 <= hit_base <= 30  # about half the seeds put a hazard on the base (density 0.5)
    # Under the default only the base and its 4 neighbours are excluded: never a hazard there.
    default = hv.Scenario(structure="uniform", grid_size=9, density=0.5)
    assert not any(hv.make_world(default, seed).hazards[default.base] for seed in range(40))


def test_prior_safe_zeroes_the_prior_of_the_protected_cells_only():
    expected = np.full((15, 15), 0.5)
    for cell in [(7, 7), (6, 7), (8, 7), (7, 6), (7, 8)]:
        expected[cell] = 0.0
    np.testing.assert_array_equal(hv.Scenario(prior_safe="protected").prior_map, expected)
    only_base = np.full((15, 15), 0.5)
    only_base[7, 7] = 0.0
    np.testing.assert_array_equal(hv.Scenario(prior_safe="protected", protected="base").prior_map, only_base)
    np.testing.assert_array_equal(hv.Scenario(prior_safe="protected", protected="none").prior_map, only_base)
    np.testing.assert_array_equal(hv.Scenario().prior_map, only_base)
    density = np.where(expected == 0.0, 0.0, 0.2)
    np.testing.assert_array_equal(hv.Scenario(prior_safe="protected", prior="density", density=0.2).prior_map, density)


def test_the_safe_cell_readings_keep_the_random_keys_and_defaults():
    defaults = hv.Scenario()
    for changes in ({"prior_safe": "protected"}, {"protected": "none"}):
        other = hv.Scenario(**changes)
        assert other != defaults
        assert other.world_key(5) == defaults.world_key(5) and other.execution_key(5) == defaults.execution_key(5)
    assert "prior_safe" not in defaults.canonical_parameters() and "protected" not in defaults.canonical_parameters()


@pytest.mark.parametrize("changes", [{"prior_safe": "protected"}, {"protected": "none"},
                                     {"protected": "none", "start_in_path": True},
                                     {"prior_safe": "protected", "restart": "base"}],
                         ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()))
@pytest.mark.parametrize("label", ["shannon", "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)"])
def test_safe_cell_readings_match_the_naive_episode(changes, label):
    for structure, seed in (("clustered", 0), ("frontier", 1), ("uniform", 2)):
        assert_matches_naive(hv.Scenario(structure=structure, **SMALL, **changes), label, seed)


def test_the_prior_that_knows_the_protected_cells_changes_the_chance_planner():
    # Under our defaults a cell next to the base carries b0 l = 0.35 = delta; known safe, it carries 0.
    default = hv.Scenario(structure="clustered")
    known = default.replace(prior_safe="protected")
    label = "chance_constrained(delta=0.35)"
    runs = [(hv.simulate(default, label, seed).metrics, hv.simulate(known, label, seed).metrics) for seed in range(5)]
    assert any(a["hazard_risk"] != b["hazard_risk"] for a, b in runs)
