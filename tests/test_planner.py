"""The valuation layer and the exact planner, against brute-force enumeration.

The brute force (``naive.brute_force_plan``) scores every action sequence of
``itertools.product(range(A), repeat=H)`` that stays on the grid and returns the first
whose J is within 1e-12 of the maximum, exactly the SPEC tie rule.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hazardval as hv
from hazardval.model.objectives import bind_parameters

import naive

# Every objective family, with eta = 0, alpha = 1, beta != 1 and tight deltas.
METHOD_LABELS = [
    "shannon",
    "behavioral(alpha=0.3,eta=0.5)",
    "behavioral(alpha=0.5,eta=0)",
    "behavioral(alpha=0.5,eta=2)",
    "behavioral(alpha=0.8,eta=2)",
    "behavioral(alpha=0.8,eta=8)",
    "behavioral(alpha=1,eta=0)",
    "behavioral(alpha=1,eta=2)",
    "behavioral(alpha=1.5,eta=1)",
    "behavioral(alpha=2,eta=0)",
    "behavioral(alpha=2,eta=4)",
    "behavioral(alpha=0.65,eta=1,beta=0.7)",
    "behavioral(alpha=1.25,eta=0.25,beta=2)",
    "risk_penalized(eta=0)",
    "risk_penalized(eta=0.5)",
    "risk_penalized(eta=2)",
    "risk_penalized(eta=8)",
    "chance_constrained(delta=0)",
    "chance_constrained(delta=0.05)",
    "chance_constrained(delta=0.2)",
    "chance_constrained(delta=0.35)",
    "chance_constrained(delta=1)",
]
METHODS = [hv.parse_objective(label) for label in METHOD_LABELS]

probabilities = st.one_of(
    st.sampled_from([0.0, 1.0, 0.5, 0.05, 0.95]),
    st.floats(0.0, 1.0, allow_nan=False),
)


def params_of(m):
    return dict(m.params)


def check_against_brute_force(belief, lethality, start, m, horizon, connectivity, p_tp=0.9, p_fp=0.05):
    got = hv.plan(belief, lethality, start, m, horizon=horizon, connectivity=connectivity, p_tp=p_tp, p_fp=p_fp)
    ref = naive.brute_force_plan(belief, lethality, start, m.family, params_of(m), horizon, connectivity, p_tp, p_fp)
    context = f"{m.label} H={horizon} conn={connectivity} start={start}"
    assert got.value == pytest.approx(ref.value, abs=1e-12), context
    assert got.actions == ref.action_names, context
    assert list(got.cells) == ref.cells, context
    assert got.end == ref.end, context
    assert got.information == pytest.approx(ref.information, abs=1e-12), context
    assert got.failure_risk == pytest.approx(ref.failure_risk, abs=1e-12), context
    # The plan's own J is its objective at its own information and risk.
    alpha, beta = naive.information_kind(m.family, params_of(m))
    info = sum(naive.cell_gain(q, p_tp, p_fp, alpha, beta) for q in np.asarray(belief).ravel()[list(got.cells)])
    risk = naive.failure_risk(belief, lethality, got.cells)
    assert got.value == pytest.approx(naive.objective_value(m.family, params_of(m), info, info, risk), abs=1e-12)
    if m.family == "chance_constrained":
        assert got.failure_risk <= m.get("delta") + 1e-15
    return got, ref


def random_case(rng, n, special=0.3):
    belief = rng.random((n, n))
    mask = rng.random((n, n)) < special
    belief[mask] = rng.choice([0.0, 1.0, 0.5], size=mask.sum())
    if rng.random() < 0.5:
        lethality = float(rng.choice([0.7, 1.0, 0.3]))
    else:
        lethality = rng.random((n, n))
        lethality[rng.random((n, n)) < 0.2] = 1.0
    return belief, lethality


# ----------------------------------------------------------------------------- objectives
def test_method_labels_are_canonical():
    assert hv.make_objective("behavioral", alpha=0.8, eta=2).label == "behavioral(alpha=0.8,eta=2)"
    assert hv.make_objective("behavioral", alpha=0.8, eta=2, beta=1.0).label == "behavioral(alpha=0.8,eta=2)"
    assert hv.make_objective("behavioral", alpha=0.8, eta=2, beta=0.5).label == "behavioral(alpha=0.8,eta=2,beta=0.5)"
    assert hv.make_objective("behavioral", alpha=1, eta=0).label == "behavioral(alpha=1,eta=0)"
    assert hv.make_objective("risk_penalized", eta=2).label == "risk_penalized(eta=2)"
    assert hv.make_objective("chance_constrained", delta=0.35).label == "chance_constrained(delta=0.35)"
    assert hv.make_objective("shannon").label == "shannon"
    assert str(hv.make_objective("risk_penalized", eta=0.25)) == "risk_penalized(eta=0.25)"


def test_labels_parse_back():
    stage1 = (
        ["shannon"]
        + [f"behavioral(alpha={a},eta={e})" for a in (0.3, 0.5, 0.65, 0.8, 1.0, 1.25, 1.5, 2.0)
           for e in (0, 0.25, 0.5, 1, 2, 4, 8)]
        + [f"risk_penalized(eta={e})" for e in (0.25, 0.5, 1, 2, 4, 8)]
        + [f"chance_constrained(delta={d})" for d in (0.1, 0.2, 0.35, 0.5, 0.7)]
    )
    methods = [hv.parse_objective(label) for label in stage1]
    labels = [m.label for m in methods]
    assert len(set(labels)) == 68
    for m in methods:
        assert hv.parse_objective(m.label) == m
    assert hv.parse_objective(" behavioral( alpha = 0.8 , eta = 2 ) ") == hv.make_objective("behavioral", alpha=0.8, eta=2)
    assert hv.parse_objective("behavioral(eta=2,alpha=0.8)") == hv.make_objective("behavioral", alpha=0.8, eta=2)
    assert hv.parse_objective("behavioral(alpha=1.0,eta=2.0)").label == "behavioral(alpha=1,eta=2)"
    assert hv.parse_objective("shannon()") == hv.make_objective("shannon")


@given(
    info=st.floats(-2.0, 10.0),
    risk=probabilities,
    alpha=st.floats(0.1, 3.0),
    beta=st.floats(0.2, 3.0),
    eta=st.floats(0.0, 10.0),
    delta=probabilities,
)
@settings(max_examples=150)
def test_scores_match_naive(info, risk, alpha, beta, eta, delta):
    cases = [
        ("shannon", {}),
        ("behavioral", {"alpha": alpha, "eta": eta, "beta": beta}),
        ("risk_penalized", {"eta": eta}),
        ("chance_constrained", {"delta": delta}),
    ]
    for name, params in cases:
        m = hv.make_objective(name, **params)
        got = hv.OBJECTIVES[name].score(info, risk, bind_parameters(m))
        expected = naive.objective_value(name, params, info, info, risk)
        if expected == -math.inf:
            assert got == -math.inf
        else:
            assert got == pytest.approx(expected, rel=1e-12, abs=1e-12)
            assert got <= info  # the planner's pruning bound


def test_objectives_registry():
    assert {"shannon", "behavioral", "risk_penalized", "chance_constrained"} <= set(hv.OBJECTIVES)
    assert hv.make_objective("behavioral", alpha=0.8, eta=2).gain_kind == (True, 0.8, 1.0)
    assert hv.make_objective("risk_penalized", eta=2).gain_kind == (False, 1.0, 1.0)


# ----------------------------------------------------------------------------- path set
@pytest.mark.jit_subset
def test_walk():
    positions, entered = hv.walk(12, ["N", "E", "S", "W", "stay"], 5)
    assert positions == [7, 8, 13, 12, 12]
    assert entered == [7, 8, 13]  # the start (12) is excluded
    positions, entered = hv.walk(0, ["SE", "SE", "NW"], 4, connectivity=8)
    assert positions == [5, 10, 5]
    assert entered == [5, 10]
    with pytest.raises(ValueError, match="grid"):
        hv.walk(0, ["N"], 5)
    with pytest.raises(ValueError, match="grid"):
        hv.walk(4, ["E"], 5)


@pytest.mark.jit_subset
@pytest.mark.parametrize("horizon,connectivity", [(1, 4), (2, 4), (3, 4), (4, 4), (5, 4), (6, 4), (1, 8), (2, 8), (3, 8)])
def test_template_lists_every_distinct_set_with_its_first_sequence(horizon, connectivity):
    template = hv.path_template(horizon, connectivity)
    first = naive.distinct_entered_sets(horizon, connectivity)
    assert template.n_sets == len(first)
    n = 2 * horizon + 3
    start = (n // 2) * n + n // 2
    found = {}
    for node in range(template.n_sets):
        actions = [int(a) for a in template.actions(node)]
        _, cells = hv.walk(start, actions, n, connectivity)
        key = frozenset(divmod(c, n) for c in cells)
        key = frozenset((r - n // 2, c - n // 2) for r, c in key)
        assert key not in found
        found[key] = tuple(actions)
        assert template.size[node] == len(key)
    assert found == first


@pytest.mark.jit_subset
def test_template_small_counts():
    # H = 1: {}, {N}, {S}, {E}, {W}; with diagonals 9 sets.
    assert hv.path_template(1, 4).n_sets == 5
    assert hv.path_template(1, 8).n_sets == 9
    # H = 2, 4-connected: {} + 4 singletons + pairs: 4 straight lines + 4 L-shapes... counted by brute force.
    assert hv.path_template(2, 4).n_sets == len(naive.distinct_entered_sets(2, 4)) == 17


# ----------------------------------------------------------------------------- hand-made plans
@pytest.mark.jit_subset
def test_tie_rule_hand_cases():
    # Uniform 0.5 belief, lethality 0: every single move ties; the first is N.
    belief = np.full((3, 3), 0.5)
    got = hv.plan(belief, 0.0, (1, 1), "shannon", horizon=1)
    assert got.actions == ("N",)
    assert got.cells == (1,)
    # H = 2 from the centre of a 3x3: N,N leaves the grid, N,stay / N,N... enter one cell,
    # N,S returns; the first two-cell path is N,E.
    got = hv.plan(belief, 0.0, (1, 1), "shannon", horizon=2)
    assert got.actions == ("N", "E")
    assert got.cells == (1, 2)
    assert got.end == 2
    # From the corner (0,0): N and W leave the grid, so S is first.
    got = hv.plan(belief, 0.0, 0, "shannon", horizon=1)
    assert got.actions == ("S",)
    # 8-connected, H = 1 from a corner: S first (order stay, N, S, E, W, NE, NW, SE, SW).
    got = hv.plan(belief, 0.0, 0, "shannon", horizon=1, connectivity=8)
    assert got.actions == ("S",)


@pytest.mark.jit_subset
def test_single_informative_cell_is_reached():
    belief = np.zeros((5, 5))
    belief[4, 4] = 0.5
    got = hv.plan(belief, 0.7, (2, 2), "shannon", horizon=4)
    assert 24 in got.cells
    # First lexicographic path entering (4,4) in 4 moves: S,S,E,E.
    assert got.actions == ("S", "S", "E", "E")
    assert got.information == pytest.approx(naive.cell_gain(0.5, 0.9, 0.05), abs=1e-15)
    assert got.failure_risk == pytest.approx(0.35, abs=1e-15)
    # Out of reach in 3 moves: nothing to gain, so the empty path (all stay).
    got = hv.plan(belief, 0.7, (2, 2), "shannon", horizon=3)
    assert got.actions == ("stay",) * 3
    assert got.cells == () and got.end == 12 and got.value == 0.0


@pytest.mark.jit_subset
def test_chance_constrained_with_no_feasible_move_stays():
    belief = np.full((5, 5), 0.5)
    belief[2, 2] = 0.0
    got = hv.plan(belief, 0.7, (2, 2), "chance_constrained(delta=0.3)", horizon=3)
    assert got.actions == ("stay",) * 3 and got.cells == () and got.failure_risk == 0.0
    # delta = 0.35 admits exactly one uncertain cell (R = 0.35).
    got = hv.plan(belief, 0.7, (2, 2), "chance_constrained(delta=0.35)", horizon=3)
    assert len(got.cells) == 1 and got.failure_risk == pytest.approx(0.35)


def test_risk_penalty_switching_boundary():
    """Prop. 1: one uncertain cell vs staying; the switch is at eta* = I / R."""
    belief = np.zeros((3, 3))
    belief[0, 1] = 0.5
    gain = naive.cell_gain(0.5, 0.9, 0.05)
    eta_star = gain / 0.35
    assert hv.plan(belief, 0.7, 4, f"risk_penalized(eta={eta_star * 0.999})", horizon=1).actions == ("N",)
    assert hv.plan(belief, 0.7, 4, f"risk_penalized(eta={eta_star * 1.001})", horizon=1).actions == ("stay",)
    alpha = 0.5
    bgain = naive.cell_gain(0.5, 0.9, 0.05, alpha)
    eta_star = bgain / naive.prelec(0.35, alpha)
    assert hv.plan(belief, 0.7, 4, f"behavioral(alpha={alpha},eta={eta_star * 0.999})", horizon=1).actions == ("N",)
    assert hv.plan(belief, 0.7, 4, f"behavioral(alpha={alpha},eta={eta_star * 1.001})", horizon=1).actions == ("stay",)


def test_start_as_pair_or_flat_and_method_or_label():
    rng = np.random.default_rng(5)
    belief, leth = random_case(rng, 6)
    m = hv.make_objective("behavioral", alpha=0.8, eta=2)
    a = hv.plan(belief, leth, (2, 3), m, horizon=3)
    b = hv.plan(belief, leth, 2 * 6 + 3, m.label, horizon=3)
    assert a == b


# ----------------------------------------------------------------------------- brute force
@pytest.mark.jit_subset
@pytest.mark.parametrize("m", METHODS, ids=METHOD_LABELS)
def test_planner_matches_brute_force_every_family(m):
    rng = np.random.default_rng(zlib.crc32(m.label.encode()))
    for connectivity, horizons in ((4, (1, 2, 3, 4, 5)), (8, (1, 2, 3, 4))):
        for horizon in horizons:
            n = int(rng.integers(5, 8))
            belief, leth = random_case(rng, n)
            corner = [(0, 0), (0, n - 1), (n - 1, 0), (n - 1, n - 1)][int(rng.integers(4))]
            for start in (int(rng.integers(n * n)), corner):
                check_against_brute_force(belief, leth, start, m, horizon, connectivity)


@st.composite
def planning_cases(draw, max_h4=5, max_h8=4, min_h=1, connectivities=(4, 8)):
    n = draw(st.integers(3, 7))
    belief = np.array(draw(st.lists(probabilities, min_size=n * n, max_size=n * n))).reshape(n, n)
    if draw(st.booleans()):
        lethality = draw(probabilities)
    else:
        lethality = np.array(draw(st.lists(probabilities, min_size=n * n, max_size=n * n))).reshape(n, n)
    connectivity = draw(st.sampled_from(connectivities))
    horizon = draw(st.integers(min_h, max_h4 if connectivity == 4 else max_h8))
    start = draw(st.integers(0, n * n - 1))
    m = draw(st.sampled_from(METHODS))
    if draw(st.booleans()):
        p_fp = draw(st.floats(0.0, 0.4))
        p_tp = draw(st.floats(p_fp + 0.05, 1.0))
    else:
        p_tp, p_fp = 0.9, 0.05
    return belief, lethality, start, m, horizon, connectivity, p_tp, p_fp


@pytest.mark.jit_subset
@given(case=planning_cases())
@settings(max_examples=250)
def test_planner_matches_brute_force_random(case):
    check_against_brute_force(*case)


@given(case=planning_cases(max_h4=6, min_h=6, connectivities=(4,)))
@settings(max_examples=20)
def test_planner_matches_brute_force_horizon_6(case):
    check_against_brute_force(*case)


@pytest.mark.jit_subset
@pytest.mark.parametrize("label", ["shannon", "behavioral(alpha=0.5,eta=1)", "risk_penalized(eta=2)",
                                   "chance_constrained(delta=0.2)"])
def test_planner_matches_brute_force_tiny(label):
    m = hv.parse_objective(label)
    rng = np.random.default_rng(11)
    for connectivity, horizon in ((4, 1), (4, 2), (4, 3), (8, 1), (8, 2)):
        belief, leth = random_case(rng, 4)
        for start in (0, 5, 15):
            check_against_brute_force(belief, leth, start, m, horizon, connectivity)


@pytest.mark.jit_subset
@given(case=planning_cases())
@settings(max_examples=80)
def test_alpha_one_plans_equal_linear_baselines(case):
    belief, lethality, start, _, horizon, connectivity, p_tp, p_fp = case
    for eta in (0.0, 0.5, 2.0):
        behavioral = hv.plan(belief, lethality, start, f"behavioral(alpha=1,eta={eta})", horizon=horizon,
                             connectivity=connectivity, p_tp=p_tp, p_fp=p_fp)
        linear = hv.plan(belief, lethality, start, f"risk_penalized(eta={eta})", horizon=horizon,
                         connectivity=connectivity, p_tp=p_tp, p_fp=p_fp)
        assert behavioral == linear
    shannon = hv.plan(belief, lethality, start, "shannon", horizon=horizon, connectivity=connectivity,
                      p_tp=p_tp, p_fp=p_fp)
    pure = hv.plan(belief, lethality, start, "behavioral(alpha=1,eta=0)", horizon=horizon,
                   connectivity=connectivity, p_tp=p_tp, p_fp=p_fp)
    assert pure == shannon


def test_longer_horizon_is_at_least_as_good():
    """Paths of H actions embed in H + 1 (append a stay): the optimum cannot decrease."""
    rng = np.random.default_rng(3)
    for label in ("shannon", "behavioral(alpha=0.8,eta=2)", "risk_penalized(eta=1)", "chance_constrained(delta=0.35)"):
        belief, leth = random_case(rng, 9)
        values = [hv.plan(belief, leth, 40, label, horizon=h).value for h in range(1, 9)]
        assert all(b >= a - 1e-12 for a, b in zip(values, values[1:])), (label, values)


def test_an_objective_breaking_the_pruning_contract_is_refused():
    from hazardval.model.objectives import OBJECTIVES, nonnegative, register

    @register("rewards_risk", information="shannon", parameters={"eta": nonnegative})
    def rewards_risk(information, failure_risk, params):
        return information + params[0] * failure_risk

    try:
        belief = np.full((5, 5), 0.5)
        with pytest.raises(ValueError, match="rewards_risk must have the form") as info:
            hv.plan(belief, 0.7, 12, "rewards_risk(eta=1)", horizon=2)
        assert "\n" not in str(info.value)
    finally:
        del OBJECTIVES["rewards_risk"]
