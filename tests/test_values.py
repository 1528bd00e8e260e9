"""Scenario is a value; cached arrays are read-only; the objective registry refuses silent overwrites."""

from __future__ import annotations

import numpy as np
import pytest

import hazardval as hv
from hazardval.model.objectives import OBJECTIVES, nonnegative, register
from hazardval.model.planner import bind_objective, path_template


def test_scenario_copies_the_callers_map():
    lethality = np.full((5, 5), 0.7)
    scenario = hv.Scenario(grid_size=5, lethality=lethality)
    key = scenario.execution_key(1)
    lethality[0, 0] = 0.1  # mutating the caller's array afterwards changes nothing
    assert scenario.lethality_map[0, 0] == 0.7
    assert scenario.execution_key(1) == key
    with pytest.raises(ValueError, match="read-only"):
        scenario.lethality_map[0, 0] = 0.2
    with pytest.raises(ValueError, match="read-only"):
        scenario.prior_map[0, 0] = 0.2


def test_scenarios_compare_and_hash_by_their_canonical_parameters():
    a = hv.Scenario(grid_size=5, lethality=np.full((5, 5), 0.7))
    b = hv.Scenario(grid_size=5, lethality=0.7)  # a constant map is its scalar
    c = hv.Scenario(grid_size=5, lethality=0.6)
    assert a == b and hash(a) == hash(b)
    assert a != c
    assert len({a, b, c}) == 2
    assert hv.Scenario(frontier_radius=7.5) == hv.Scenario()  # the default radius is n / 2
    assert hv.Scenario() != "not a scenario"


def test_cached_template_and_penalty_arrays_are_read_only():
    template = path_template(3, 4)
    for array in (template.parent, template.offset, template.rank, template.end, template.size):
        assert not array.flags.writeable
    assert not bind_objective("behavioral(alpha=0.8,eta=2)").penalty.flags.writeable


def test_register_refuses_an_existing_name_and_replace_clears_the_caches():
    with pytest.raises(hv.HazardvalError, match="^name must not be a registered objective"):
        @register("shannon", information="shannon")
        def shannon_again(information, failure_risk, params):
            return information

    name = "test_values_penalised"
    try:
        @register(name, information="shannon", parameters={"eta": nonnegative})
        def first(information, failure_risk, params):
            return information - params[0] * failure_risk

        belief = np.full((5, 5), 0.5)
        belief[2, 2] = 0.0
        label = f"{name}(eta=100)"
        assert hv.plan(belief, 0.7, (2, 2), label, horizon=2).cells == ()  # a large penalty: stay
        before = bind_objective(label).penalty

        @register(name, information="shannon", parameters={"eta": nonnegative}, replace=True)
        def second(information, failure_risk, params):
            return information - params[0] * failure_risk * 0.0  # the penalty vanishes

        assert len(hv.plan(belief, 0.7, (2, 2), label, horizon=2).cells) == 2  # the new score, not a cached table
        assert bind_objective(label).penalty.max() == 0.0 and before.max() == 100.0
    finally:
        OBJECTIVES.pop(name, None)
