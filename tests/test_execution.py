"""Failure-truncated execution and run metrics against the naive episode loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hazardval as hv

import naive

STRUCTURES = ("clustered", "frontier", "uniform", "gradient")
LABELS = (
    "shannon",
    "behavioral(alpha=0.5,eta=0)",
    "behavioral(alpha=0.8,eta=2)",
    "behavioral(alpha=1.5,eta=1)",
    "behavioral(alpha=0.65,eta=1,beta=0.7)",
    "risk_penalized(eta=2)",
    "chance_constrained(delta=0.35)",
    "chance_constrained(delta=0.05)",
)
SMALL = dict(grid_size=7, horizon=3, deployments=8, density=0.2, malfunction=0.1)


def naive_run(scenario, label, seed):
    world = hv.make_world(scenario, seed)
    m = hv.parse_objective(label)
    return naive.run_episode(
        world.hazards, scenario.lethality_map, scenario.prior_map, scenario.base, scenario.execution_key(seed),
        m.family, dict(m.params), horizon=scenario.horizon, deployments=scenario.deployments,
        connectivity=scenario.connectivity, p_tp=scenario.p_tp, p_fp=scenario.p_fp,
        malfunction=scenario.malfunction, readings=dict(scenario.readings),
    )


def assert_matches_naive(scenario, label, seed):
    got = hv.simulate(scenario, label, seed, trace=True)
    ref = naive_run(scenario, label, seed)
    context = f"{label} seed={seed} {scenario.structure} {scenario.readings}"
    assert set(got.metrics) == set(hv.METRICS) == set(naive.METRICS)
    for name in hv.METRICS:
        assert got.metrics[name] == pytest.approx(ref.metrics[name], abs=1e-9), (name, context)
    np.testing.assert_allclose(got.final_belief.ravel(), ref.final_belief, rtol=0, atol=1e-12, err_msg=context)
    t = got.trace
    assert t.start.values.tolist() == ref.starts, context
    assert t.planned_cells.values.tolist() == ref.planned_cells, context
    assert t.executed_steps.values.tolist() == ref.executed_steps, context
    assert t.failure_cause.values.tolist() == ref.causes, context
    np.testing.assert_allclose(t.planned_information.values, ref.planned_information, atol=1e-12)
    np.testing.assert_allclose(t.planned_risk.values, ref.planned_risk, atol=1e-12)
    np.testing.assert_allclose(t.belief.values.reshape(scenario.deployments, -1), ref.beliefs, atol=1e-12)
    assert t.observation.values.tolist() == ref.observations, context
    return got, ref


# ----------------------------------------------------------------------------- vs naive
@pytest.mark.parametrize("structure", STRUCTURES)
@pytest.mark.parametrize("label", LABELS)
def test_simulate_matches_naive_episode(structure, label):
    scenario = hv.Scenario(structure=structure, **SMALL)
    for seed in (0, 1, 2):
        assert_matches_naive(scenario, label, seed)


@pytest.mark.jit_subset
@pytest.mark.parametrize(
    "changes",
    [
        dict(connectivity=8, horizon=2),
        dict(connectivity=8, horizon=3, deployments=5),
        dict(horizon=4, deployments=6),
        dict(base=(0, 0)),
        dict(base=(6, 3), structure="gradient"),
        dict(p_tp=0.7, p_fp=0.2, malfunction=0.3),
        dict(p_tp=1.0, p_fp=0.0),
        dict(malfunction=0.0, lethality=1.0, density=0.3),
        dict(grid_size=5, horizon=2, deployments=12, malfunction=0.5),
        dict(prior=0.2, lethality=0.5, structure="frontier"),
        dict(prior=0.1, horizon=4, deployments=10, structure="uniform"),
    ],
    ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()),
)
@pytest.mark.parametrize("label", ["shannon", "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)"])
def test_simulate_matches_naive_variants(changes, label):
    scenario = hv.Scenario(**{**SMALL, **changes})
    for seed in (3, 4):
        assert_matches_naive(scenario, label, seed)


@pytest.mark.jit_subset
def test_simulate_matches_naive_with_maps():
    rng = np.random.default_rng(7)
    lethality = rng.random((7, 7))
    prior = rng.random((7, 7))
    prior[0, 0], prior[6, 6], prior[1, 5] = 0.0, 1.0, 0.0
    scenario = hv.Scenario(lethality=lethality, prior=prior, **SMALL)
    assert scenario.prior_map[3, 3] == 0.0  # the base prior is forced to 0
    for label in ("shannon", "behavioral(alpha=0.5,eta=1)", "risk_penalized(eta=1)"):
        for seed in (0, 5):
            assert_matches_naive(scenario, label, seed)


@pytest.mark.jit_subset
def test_simulate_matches_naive_tiny():
    scenario = hv.Scenario(grid_size=4, horizon=2, deployments=4, density=0.2, malfunction=0.2)
    for label in ("shannon", "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)"):
        assert_matches_naive(scenario, label, 0)


# ----------------------------------------------------------------------------- bit-for-bit identities
def _runs(scenario, label, seeds):
    results = [hv.simulate(scenario, label, seed) for seed in seeds]
    metrics = hv.simulate_seeds(scenario, label, seeds)
    return metrics, [r.final_belief for r in results]


@pytest.mark.parametrize(
    "scenario",
    [
        hv.Scenario(),
        hv.Scenario(structure="frontier"),
        hv.Scenario(structure="gradient", density=0.2, lethality=0.9, connectivity=8, horizon=3),
        hv.Scenario(grid_size=9, structure="uniform", horizon=4, deployments=25, p_tp=0.8, p_fp=0.1),
    ],
    ids=["default", "frontier", "gradient8", "uniform9"],
)
def test_alpha_one_reproduces_shannon_baselines_bit_for_bit(scenario):
    seeds = list(range(6))
    for eta in (0.25, 2, 8):
        metrics_b, beliefs_b = _runs(scenario, f"behavioral(alpha=1,eta={eta})", seeds)
        metrics_r, beliefs_r = _runs(scenario, f"risk_penalized(eta={eta})", seeds)
        assert np.array_equal(metrics_b, metrics_r), eta
        assert all(np.array_equal(a, b) for a, b in zip(beliefs_b, beliefs_r)), eta
    metrics_b, beliefs_b = _runs(scenario, "behavioral(alpha=1,eta=0)", seeds)
    metrics_s, beliefs_s = _runs(scenario, "shannon", seeds)
    assert np.array_equal(metrics_b, metrics_s)
    assert all(np.array_equal(a, b) for a, b in zip(beliefs_b, beliefs_s))
    # and the comparison is not vacuous: a real risk penalty changes the run
    assert not np.array_equal(metrics_s, hv.simulate_seeds(scenario, "risk_penalized(eta=8)", seeds))


@pytest.mark.jit_subset
def test_alpha_one_bit_for_bit_tiny():
    scenario = hv.Scenario(grid_size=4, horizon=2, deployments=4)
    for seed in (0, 1):
        a = hv.simulate(scenario, "behavioral(alpha=1,eta=2)", seed)
        b = hv.simulate(scenario, "risk_penalized(eta=2)", seed)
        assert a.metrics == b.metrics and np.array_equal(a.final_belief, b.final_belief)
        a = hv.simulate(scenario, "behavioral(alpha=1,eta=0)", seed)
        b = hv.simulate(scenario, "shannon", seed)
        assert a.metrics == b.metrics and np.array_equal(a.final_belief, b.final_belief)


# ----------------------------------------------------------------------------- reproducibility
def test_same_seed_same_result():
    scenario = hv.Scenario(structure="frontier", horizon=4, deployments=20)
    for label in ("shannon", "behavioral(alpha=0.8,eta=2)"):
        a = hv.simulate(scenario, label, 11, trace=True)
        b = hv.simulate(scenario, label, 11, trace=True)
        c = hv.simulate(scenario, label, 11)
        assert a.metrics == b.metrics == c.metrics
        assert np.array_equal(a.final_belief, b.final_belief) and np.array_equal(a.final_belief, c.final_belief)
        assert a.trace.identical(b.trace)


def test_simulate_seeds_matches_simulate_in_any_order_and_with_worlds():
    scenario = hv.Scenario(grid_size=11, horizon=4, deployments=15)
    seeds = [5, 0, 9, 2, 7]
    label = "behavioral(alpha=0.5,eta=1)"
    rows = hv.simulate_seeds(scenario, label, seeds)
    assert rows.shape == (len(seeds), len(hv.METRICS))
    for row, seed in zip(rows, seeds):
        metrics = hv.simulate(scenario, label, seed).metrics
        assert row.tolist() == [metrics[name] for name in hv.METRICS]
    assert np.array_equal(hv.simulate_seeds(scenario, label, seeds[::-1]), rows[::-1])
    worlds = [hv.make_world(scenario, s) for s in seeds]
    assert np.array_equal(hv.simulate_seeds(scenario, label, seeds, worlds=worlds), rows)
    assert np.array_equal(hv.simulate_seeds(scenario, hv.parse_objective(label), seeds), rows)


def test_different_seeds_differ():
    scenario = hv.Scenario(grid_size=11, horizon=4, deployments=15)
    rows = hv.simulate_seeds(scenario, "shannon", list(range(8)))
    assert len({tuple(r) for r in rows}) > 1


def test_methods_meet_the_same_world_and_luck():
    scenario = hv.Scenario(structure="clustered", deployments=10)
    worlds = [hv.simulate(scenario, label, 4).world for label in LABELS]
    for world in worlds[1:]:
        assert np.array_equal(world.hazards, worlds[0].hazards)
        assert np.array_equal(world.lethality, worlds[0].lethality)
    assert scenario.execution_key(4) != scenario.execution_key(5)
    # Methods whose first path coincides meet the same first-deployment fate (same draws).
    risky = scenario.replace(malfunction=0.15)
    fates = set()
    for seed in range(12):
        first = {}
        for label in ("shannon", "risk_penalized(eta=0.25)", "behavioral(alpha=0.5,eta=0)", "behavioral(alpha=2,eta=0)"):
            t = hv.simulate(risky, label, seed, trace=True).trace
            path = tuple(t.planned_cells.values[0].tolist())
            fate = (int(t.executed_steps.values[0]), str(t.failure_cause.values[0]), tuple(t.observation.values[0].tolist()))
            first.setdefault(path, set()).add(fate)
        assert all(len(v) == 1 for v in first.values()), first
        fates |= {f for v in first.values() for f in v}
    assert len({f[1] for f in fates}) >= 2  # some failures and some completed paths among the seeds


# ----------------------------------------------------------------------------- trace consistency
def check_trace_consistency(scenario, label, seed):
    result = hv.simulate(scenario, label, seed, trace=True)
    m, t = result.metrics, result.trace
    n, H, D = scenario.grid_size, scenario.horizon, scenario.deployments
    base = scenario.base[0] * n + scenario.base[1]
    cells = t.planned_cells.values
    steps = t.executed_steps.values
    cause = t.failure_cause.values.tolist()
    obs = t.observation.values
    start = t.start.values
    beliefs = t.belief.values.reshape(D, n * n)
    hazards = result.world.hazards.ravel()
    assert t.attrs["objective"] == hv.parse_objective(label).label and t.attrs["seed"] == seed
    assert np.array_equal(t.hazards.values, result.world.hazards)
    assert all((s == H) == (c == "none") for s, c in zip(steps, cause))
    assert m["losses"] == sum(c != "none" for c in cause)
    assert m["hazard_losses"] == sum(c in ("hazard", "both") for c in cause)
    assert m["malfunction_losses"] == sum(c in ("malfunction", "both") for c in cause)
    assert m["losses"] <= m["hazard_losses"] + m["malfunction_losses"]
    assert m["hazard_risk"] == pytest.approx(t.planned_risk.values.sum(), abs=1e-9)
    total = sum(1 - (1 - r) * (1 - scenario.malfunction) ** H for r in t.planned_risk.values)
    assert m["total_risk"] == pytest.approx(total, abs=1e-9)
    assert start[0] == base
    observed = planned = noops = 0
    max_distance = 0
    for d in range(D):
        if d + 1 < D:
            expected_start = base if cause[d] != "none" else cells[d, H - 1]
            assert start[d + 1] == expected_start
        # the path is a walk of legal moves from its start
        previous = start[d]
        for k in range(H):
            dr, dc = abs(cells[d, k] // n - previous // n), abs(cells[d, k] % n - previous % n)
            assert (dr + dc <= 1) if scenario.connectivity == 4 else max(dr, dc) <= 1
            previous = cells[d, k]
        entered = naive.entered_cells(int(start[d]), cells[d].tolist())
        planned += len(entered)
        noops += not entered
        seen, update = [], {}
        for k in range(steps[d]):
            cell = int(cells[d, k])
            new = cell != start[d] and cell not in seen
            assert (obs[d, k] >= 0) == new
            if new:
                seen.append(cell)
                update[cell] = bool(obs[d, k])
            max_distance = max(max_distance, abs(cell // n - base // n) + abs(cell % n - base % n))
        observed += len(seen)
        if steps[d] < H:
            assert obs[d, steps[d]] == -1  # no observation where the robot failed
            cell = int(cells[d, steps[d]])
            if cause[d] in ("hazard", "both"):  # a hazard strike needs a first entry of a hazard cell
                assert hazards[cell] and cell != start[d] and cell not in seen
        # belief trace: Bayes update of the observed cells
        expected = beliefs[d].copy()
        for cell, y in update.items():
            expected[cell] = naive.posterior(expected[cell], y, scenario.p_tp, scenario.p_fp)
        after = beliefs[d + 1] if d + 1 < D else result.final_belief.ravel()
        np.testing.assert_allclose(after, expected, atol=1e-15)
        # planned information is the path information at the deployment's belief
        m_ = hv.parse_objective(label)
        alpha, beta = naive.information_kind(m_.family, dict(m_.params))
        info = sum(naive.cell_gain(beliefs[d][c], scenario.p_tp, scenario.p_fp, alpha, beta) for c in entered)
        assert t.planned_information.values[d] == pytest.approx(info, abs=1e-12)
        assert t.planned_risk.values[d] == pytest.approx(naive.failure_risk(beliefs[d], scenario.lethality_map, entered), abs=1e-12)
    assert m["observations"] == observed
    assert m["planned_observations"] == planned
    assert m["noops"] == noops
    assert m["max_distance"] == max_distance
    prior = scenario.prior_map.ravel()
    assert np.array_equal(beliefs[0], prior)
    entropy = sum(naive.entropy(q) for q in prior) - sum(naive.entropy(q) for q in result.final_belief.ravel())
    assert m["entropy_reduction"] == pytest.approx(entropy, abs=1e-9)
    return result


@pytest.mark.jit_subset
@pytest.mark.parametrize("structure", STRUCTURES)
@pytest.mark.parametrize("label", ["shannon", "behavioral(alpha=0.8,eta=2)", "behavioral(alpha=0.5,eta=0)",
                                   "chance_constrained(delta=0.2)"])
def test_trace_is_consistent_with_metrics(structure, label):
    scenario = hv.Scenario(structure=structure, malfunction=0.1)
    for seed in (0, 1):
        check_trace_consistency(scenario, label, seed)
    check_trace_consistency(scenario.replace(connectivity=8, horizon=3, grid_size=9), label, 2)


@pytest.mark.jit_subset
def test_trace_has_no_observation_after_a_failure():
    # malfunction = 1: every deployment fails at step 0; later steps were never executed.
    scenario = hv.Scenario(grid_size=5, horizon=4, deployments=30, malfunction=1.0)
    obs = hv.simulate(scenario, "shannon", 0, trace=True).trace.observation.values
    assert (obs == -1).all(), obs[obs != -1][:10]
    # and in ordinary runs: nothing observed at or after the failure step
    for seed in range(4):
        t = hv.simulate(scenario.replace(malfunction=0.3, prior=0.2), "shannon", seed, trace=True).trace
        for d, steps in enumerate(t.executed_steps.values):
            assert (t.observation.values[d, steps:] == -1).all()


# ----------------------------------------------------------------------------- closed forms
@pytest.mark.jit_subset
def test_certain_malfunction_closed_form():
    scenario = hv.Scenario(grid_size=5, horizon=2, deployments=7, malfunction=1.0, lethality=0.0)
    m = hv.simulate(scenario, "shannon", 0).metrics
    assert m["losses"] == m["malfunction_losses"] == 7
    assert m["hazard_losses"] == 0 and m["hazard_risk"] == 0.0
    assert m["total_risk"] == 7.0
    assert m["observations"] == 0 and m["entropy_reduction"] == 0.0 and m["max_distance"] == 0
    assert m["planned_observations"] == 7 * 2 and m["noops"] == 0


@pytest.mark.jit_subset
def test_no_risk_no_loss_closed_form():
    scenario = hv.Scenario(grid_size=5, horizon=2, deployments=6, malfunction=0.0, lethality=0.0, p_tp=1.0, p_fp=0.0)
    r = hv.simulate(scenario, "shannon", 3)
    m = r.metrics
    assert m["losses"] == 0 and m["hazard_risk"] == 0.0 and m["total_risk"] == 0.0
    assert m["observations"] == m["planned_observations"] == 12  # two fresh cells per deployment
    # A perfect sensor resolves every observed cell to its true state.
    final, hazards, prior = r.final_belief, r.world.hazards, scenario.prior_map
    observed = final != prior
    assert observed.sum() == 12
    assert np.array_equal(final[observed], hazards[observed].astype(float))
    # Each resolved cell removes ln 2 nats.
    assert m["entropy_reduction"] == pytest.approx(12 * math.log(2), abs=1e-12)


@pytest.mark.jit_subset
def test_staying_put_closed_form():
    # chance_constrained(delta=0) with prior 0.5 and lethality 0.7: no move is feasible.
    scenario = hv.Scenario(grid_size=7, horizon=4, deployments=30, malfunction=0.1)
    r = hv.simulate(scenario, "chance_constrained(delta=0)", 2, trace=True)
    m = r.metrics
    assert m["noops"] == 30 and m["observations"] == 0 and m["planned_observations"] == 0
    assert m["hazard_risk"] == 0.0 and m["hazard_losses"] == 0 and m["max_distance"] == 0
    assert m["entropy_reduction"] == 0.0
    assert m["total_risk"] == pytest.approx(30 * (1 - 0.9**4), abs=1e-12)
    key = scenario.execution_key(2)
    lost = sum(any(naive.counter_uniform(key, d, k, 0) < 0.1 for k in range(4)) for d in range(30))
    assert m["losses"] == m["malfunction_losses"] == lost


def test_metric_bounds_over_many_runs():
    scenario = hv.Scenario(grid_size=9, horizon=4, deployments=20, structure="frontier", density=0.2)
    names = list(hv.METRICS)
    for label in ("shannon", "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)"):
        rows = hv.simulate_seeds(scenario, label, list(range(10)))
        get = {name: rows[:, i] for i, name in enumerate(names)}
        D, H = scenario.deployments, scenario.horizon
        assert np.all(get["losses"] <= D)
        assert np.all(get["losses"] <= get["hazard_losses"] + get["malfunction_losses"])
        assert np.all(np.maximum(get["hazard_losses"], get["malfunction_losses"]) <= get["losses"])
        assert np.all(get["observations"] <= get["planned_observations"])
        assert np.all(get["planned_observations"] <= D * H)
        assert np.all(get["noops"] <= D)
        assert np.all(get["hazard_risk"] <= get["total_risk"] + 1e-12)
        assert np.all(get["total_risk"] <= D)
        assert np.all(get["max_distance"] <= D * H)


@pytest.mark.parametrize("label", ["shannon", "behavioral(alpha=0.65,eta=1)", "risk_penalized(eta=4)",
                                   "chance_constrained(delta=0.2)"])
def test_numpy_reference_model_agrees_with_the_kernels(label):
    # The benchmark's ratios compare against hazardval.reference: it must be the same model.
    from hazardval import reference

    scenario = hv.Scenario(grid_size=9, deployments=12, horizon=4, structure="frontier")
    chosen = hv.parse_objective(label)
    paths = reference.Paths(scenario.horizon, scenario.connectivity)
    for seed in range(3):
        slow = reference.simulate(scenario, chosen, seed, paths)
        fast = np.array([hv.simulate(scenario, label, seed).metrics[m] for m in hv.METRICS])
        np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-9)


def test_execute_path_checks_its_inputs():
    scenario = hv.Scenario(grid_size=5, deployments=2)
    world = hv.make_world(scenario, 0)
    belief = scenario.prior_map
    cases = [
        (dict(world=hv.make_world(hv.Scenario(grid_size=7), 0)), "world"),
        (dict(belief=np.full((4, 4), 0.5)), "belief"),
        (dict(start=(0, 7)), "start col"),
        (dict(deployment=-1), "deployment"),
        (dict(actions=("N", "up")), "actions"),
    ]
    for change, name in cases:
        args = dict(world=world, belief=belief, start=12, actions=("N", "N"), seed=0, deployment=0, **{})
        args.update(change)
        with pytest.raises(ValueError, match=name) as info:
            hv.execute_path(scenario, args["world"], args["belief"], args["start"], args["actions"],
                            args["seed"], args["deployment"])
        assert "\n" not in str(info.value)
