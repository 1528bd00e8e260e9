"""Tests of hazardval.analysis.theory, hazardval.analysis.casestudy and the two book notebooks.

The helpers are checked against independent computations: the switching boundary
against a brute-force scan over eta of the objective's choice between the two paths,
the Pareto mask against a naive O(n^2) dominance check, the supporting-line maximisers
and rank-1 paths against the exact planner, and the case study's claimed outcome against
the simulator's own trace of the whole Shannon run (Shannon) and the brute-force planner
and plain replay of the draws of tests/naive.py (Behavioral). Each notebook runs once.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import hazardval as hv
from hazardval.analysis import casestudy, theory

import naive  # tests/naive.py: the slow reference implementations

ROOT = Path(__file__).resolve().parents[1]
METHODS = ["shannon", "risk_penalized(eta=2)", "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)"]
ALPHAS = np.round(np.arange(0.2, 2.5001, 0.1), 10)


@pytest.fixture(scope="module")
def decision():
    scenario = hv.Scenario()
    found = casestudy.find_concept_decision(scenario, METHODS, [1, 2], deployments=range(25, 35))
    table = theory.rank_paths(found["belief"], found["world"].lethality, found["start"], METHODS)
    return scenario, found, table


def test_concept_decision_choices_are_the_planners(decision):
    scenario, found, table = decision
    belief, start, lethality = found["belief"], found["start"], found["world"].lethality
    # Re-simulate independently: the belief and start are those of the trace.
    trace = hv.simulate(scenario, found["source"], found["seed"], trace=True).trace
    np.testing.assert_array_equal(trace["belief"].values[found["deployment"]], belief)
    assert int(trace["start"].values[found["deployment"]]) == start
    chosen = set()
    for label in METHODS:
        p = hv.plan(belief, lethality, start, label)
        assert set(found["choices"][label]) == set(p.cells)
        name = table.attrs["objectives"][label]
        best = table.loc[table[f"rank_{name}"] == 1]
        assert len(best) == 1
        assert set(best["cells"].iloc[0]) == set(p.cells)
        assert math.isclose(best[f"J_{name}"].iloc[0], p.value, rel_tol=1e-9, abs_tol=1e-12)
        chosen.add(frozenset(p.cells))
    assert len(chosen) == found["n_distinct"] >= 2


def test_concept_decision_plans_with_the_scenario_readings():
    # The case-study searches plan as the simulator does: with the scenario's readings.
    scenario = hv.Scenario(start_in_path=True, allow_stay=False, self_avoiding=True)
    found = casestudy.find_concept_decision(scenario, METHODS, [1], deployments=range(3, 6))
    trace = hv.simulate(scenario, found["source"], found["seed"], trace=True).trace
    belief = trace["belief"].values[found["deployment"]]
    for label in METHODS:
        p = hv.plan(belief, found["world"].lethality, found["start"], label, scenario=scenario)
        assert found["choices"][label] == p.cells
        assert p.cells[0] == found["start"] and "stay" not in p.actions


def test_a_deployment_count_is_the_first_deployments():
    # The theory page's concept_deployments is a count: the first N deployments (every value failed before).
    scenario = hv.Scenario(grid_size=9, deployments=6)
    by_count = casestudy.find_concept_decision(scenario, METHODS[:2], [0], deployments=3)
    by_index = casestudy.find_concept_decision(scenario, METHODS[:2], [0], deployments=[0, 1, 2])
    assert (by_count["seed"], by_count["deployment"], by_count["searched"]) == \
        (by_index["seed"], by_index["deployment"], by_index["searched"]) and by_count["searched"] == 3
    with pytest.raises(hv.InputError, match="deployments must be an integer <= 6; got 7"):
        casestudy.find_concept_decision(scenario, METHODS[:2], [0], deployments=7)


def test_top_paths_are_sorted_and_distinct(decision):
    _, _, table = decision
    top = theory.top_paths(table, 3)
    for label, rows in top.groupby("objective"):
        assert list(rows["rank"]) == [1, 2, 3]
        assert np.all(np.diff(rows["J"].to_numpy()) <= 1e-12)
        assert len({(round(a, 9), round(b, 9)) for a, b in zip(rows["information"], rows["failure_risk"])}) == 3


def test_prelec_curves_fixed_point_and_identity():
    curves = theory.prelec_curves([0.3, 1.0, 2.0], points=11)
    for alpha, rows in curves.groupby("alpha"):
        w = rows["w"].to_numpy()
        assert w[0] == 0 and w[-1] == 1
        if alpha == 1.0:
            np.testing.assert_array_equal(w, rows["p"].to_numpy())


def _two_path_choice(b1, r1, b2, r2, alpha, eta):
    """Which of the two paths the objective prefers (1 or 2), via hazardval.evaluate."""
    j1, j2 = hv.evaluate(f"behavioral(alpha={alpha!r},eta={eta!r})", [b1, b2], [r1, r2])
    return 1 if j1 > j2 else 2


def test_eta_star_matches_brute_force_flip(decision):
    _, found, table = decision
    belief, lethality = found["belief"], found["world"].lethality
    pair = theory.select_pair(belief, lethality, table, ALPHAS)
    curve = theory.switching_curve(belief, lethality, pair["cells1"], pair["cells2"], ALPHAS)
    assert pair["inside"] > 0
    rows = table.set_index("path")
    etas = np.linspace(0.0, 8.0, 3201)
    checked = 0
    for _, row in curve.iterrows():
        alpha = float(row["alpha"])
        # Independent information and risk of the two paths: candidate_paths at this alpha.
        paths = hv.candidate_paths(belief, lethality, found["start"], alpha=alpha).set_index("actions")
        a1, a2 = rows.loc[pair["path1"], "actions"], rows.loc[pair["path2"], "actions"]
        b1, r1 = paths.loc[a1, "behavioral_information"], paths.loc[a1, "failure_risk"]
        b2, r2 = paths.loc[a2, "behavioral_information"], paths.loc[a2, "failure_risk"]
        assert math.isclose(row["I_B1"], b1, rel_tol=1e-9) and math.isclose(row["I_B2"], b2, rel_tol=1e-9)
        choice = np.array([_two_path_choice(b1, r1, b2, r2, alpha, float(e)) for e in etas])
        flips = np.flatnonzero(np.diff(choice))
        if row["regime"] == "switch" and row["eta_star"] < etas[-1]:
            assert flips.size == 1 and choice[0] == 1 and choice[-1] == 2
            assert etas[flips[0]] <= row["eta_star"] <= etas[flips[0] + 1] + 1e-12
            checked += 1
        else:
            assert flips.size == 0
    assert checked >= 3


def test_preference_grid_is_the_objective_difference(decision):
    _, found, table = decision
    belief, lethality = found["belief"], found["world"].lethality
    pair = theory.select_pair(belief, lethality, table, ALPHAS)
    grid = theory.preference_grid(belief, lethality, pair["cells1"], pair["cells2"], [0.5, 1.3], [0.0, 1.0, 3.5])
    for alpha in (0.5, 1.3):
        gains = hv.behavioral_information_gain(belief, alpha).ravel()
        b = [gains[list(pair[k])].sum() for k in ("cells1", "cells2")]
        r = [1 - np.prod(1 - belief.ravel()[list(pair[k])] * 0.7) for k in ("cells1", "cells2")]
        for eta in (0.0, 1.0, 3.5):
            j = hv.evaluate(f"behavioral(alpha={alpha},eta={eta})", b, r)
            assert math.isclose(float(grid.sel(alpha=alpha, eta=eta)), j[0] - j[1], rel_tol=1e-9, abs_tol=1e-12)
    # The same grid from the switching curve's terms, which must be those of the alphas.
    curve = theory.switching_curve(belief, lethality, pair["cells1"], pair["cells2"], [0.5, 1.3])
    again = theory.preference_grid(belief, lethality, pair["cells1"], pair["cells2"], [0.5, 1.3], [0.0, 1.0, 3.5],
                                   terms=curve)
    np.testing.assert_array_equal(again.values, grid.values)
    with pytest.raises(ValueError, match="^terms must be"):
        theory.preference_grid(belief, lethality, pair["cells1"], pair["cells2"], [0.5], [0.0], terms=curve)


def test_rank_paths_columns_match_the_naive_definitions(decision):
    # Each row against tests/naive.py: the cells its actions enter, their Behavioral
    # information (a sum of per-cell gains, cells being independent), its failure risk
    # and each objective's value; and the ranks against a sort by (-J, sequence order).
    _, found, _ = decision
    belief, lethality, start = found["belief"], found["world"].lethality, found["start"]
    sensor = dict(p_tp=0.8, p_fp=0.1)
    labels = ["behavioral(alpha=0.8,eta=2)", "behavioral(alpha=1.5,eta=1,beta=0.7)", "risk_penalized(eta=2)"]
    table = theory.rank_paths(belief, lethality, start, labels, **sensor)
    assert table.attrs["sensor"] == sensor
    n = belief.shape[0]
    q, risk_lethality = naive.flat(belief), float(np.asarray(lethality).ravel()[0])
    assert np.all(np.asarray(lethality) == risk_lethality)
    index = {name: i for i, name in enumerate(naive.ACTIONS)}
    rng = np.random.default_rng(0)
    rows = sorted(set(rng.choice(len(table), size=min(150, len(table)), replace=False)) | {0, len(table) - 1})
    for i in rows:
        row = table.iloc[i]
        actions = [index[a] for a in row["actions"].split(",")] if row["actions"] else []
        cells = naive.entered_cells(start, naive.walk(start, actions, n))
        assert set(row["cells"]) == set(cells)
        risk = naive.failure_risk(belief, lethality, cells)
        assert math.isclose(row["failure_risk"], risk, rel_tol=1e-12, abs_tol=1e-15)
        shannon = sum(naive.cell_gain(q[c], **sensor) for c in cells)
        for alpha, beta in ((0.8, 1.0), (1.5, 0.7)):
            gain = sum(naive.cell_gain(q[c], alpha=alpha, beta=beta, **sensor) for c in cells)
            assert math.isclose(row[theory.information_column(alpha, beta)], gain, rel_tol=1e-10, abs_tol=1e-13)
        for label in labels:
            m = hv.parse_objective(label)
            info = sum(naive.cell_gain(q[c], alpha=m.get("alpha"), beta=m.get("beta"), **sensor) for c in cells) \
                if m.family == "behavioral" else shannon
            want = naive.objective_value(m.family, dict(m.params), shannon, info, risk)
            assert math.isclose(row[f"J_{table.attrs['objectives'][label]}"], want, rel_tol=1e-10, abs_tol=1e-12)
    # Rank 1..N per objective, the planner's order: J descending, ties (1e-12) to the earlier sequence.
    for label in labels:
        name = table.attrs["objectives"][label]
        ranked = table.sort_values(f"rank_{name}")
        assert list(ranked[f"rank_{name}"]) == list(range(1, len(table) + 1))
        values = ranked[f"J_{name}"].to_numpy()
        assert np.all(np.diff(values) <= naive.TIE)
        tied = np.abs(np.diff(values)) <= naive.TIE
        assert np.all(np.diff(ranked["sequence_rank"].to_numpy())[tied] > 0)


def test_select_pair_uses_the_sensor_and_beta(decision):
    _, found, _ = decision
    belief, lethality, start = found["belief"], found["world"].lethality, found["start"]
    sensor = dict(p_tp=0.8, p_fp=0.1)
    table = theory.rank_paths(belief, lethality, start, METHODS, **sensor)
    eta_max = 8.0
    for beta in (1.0, 0.7):
        pair = theory.select_pair(belief, lethality, table, ALPHAS, beta=beta, eta_max=eta_max)
        assert theory.select_pair(belief, lethality, table, ALPHAS, beta=beta, eta_max=eta_max, **sensor) == pair
        curve = theory.switching_curve(belief, lethality, pair["cells1"], pair["cells2"], ALPHAS, beta=beta, **sensor)
        inside = (curve["dW"] > 0) & (curve["eta_star"] > 0) & (curve["eta_star"] < eta_max)
        assert pair["inside"] == int(inside.sum()) > 0
        rows = table.set_index("path")
        for alpha in (0.5, 1.7):
            reference = hv.candidate_paths(belief, lethality, start, alpha=alpha, beta=beta, **sensor).set_index("actions")
            row = curve.loc[np.isclose(curve["alpha"], alpha)].iloc[0]
            for k in (1, 2):
                b = reference.loc[rows.loc[pair[f"path{k}"], "actions"], "behavioral_information"]
                assert math.isclose(row[f"I_B{k}"], b, rel_tol=1e-9)
    with pytest.raises(ValueError, match="^p_tp must be the table's"):
        theory.select_pair(belief, lethality, table, ALPHAS, p_tp=0.9)


def test_select_pair_without_a_recorded_sensor_needs_both_values(decision):
    _, found, table = decision
    belief, lethality = found["belief"], found["world"].lethality
    bare = table.copy()
    bare.attrs = {}
    with pytest.raises(hv.HazardvalError, match="^p_tp and p_fp must be given: the table records no sensor"):
        theory.select_pair(belief, lethality, bare, ALPHAS)
    with pytest.raises(hv.HazardvalError, match="^p_fp must be given"):
        theory.select_pair(belief, lethality, bare, ALPHAS, p_tp=0.9)
    # Stated explicitly, the table's own sensor gives the table's pair.
    assert theory.select_pair(belief, lethality, bare, ALPHAS, p_tp=0.9, p_fp=0.05) == \
        theory.select_pair(belief, lethality, table, ALPHAS)


def test_transformed_points_needs_the_information_of_its_alpha(decision):
    _, found, _ = decision
    belief, lethality, start = found["belief"], found["world"].lethality, found["start"]
    table = hv.candidate_paths(belief, lethality, start, alpha=0.8, behavioral=[(0.5, 1.0)])
    table.insert(0, "path", np.arange(len(table)))
    # behavioral_information holds alpha = 0.8, but nothing records it: it is never used.
    with pytest.raises(hv.HazardvalError, match=r"^table must hold column 'I_B_alpha0p8' \(the I_B of alpha=0.8, beta=1"):
        theory.transformed_points(table, 0.8)
    with pytest.raises(hv.HazardvalError, match=r"^table must hold column 'I_B_alpha0p5_beta0p7'"):
        theory.transformed_points(table, 0.5, beta=0.7)
    points = theory.transformed_points(table, 0.5)
    np.testing.assert_array_equal(points["I_B"], table["I_B_alpha0p5"])
    with pytest.raises(hv.HazardvalError, match="^table must be a rank_paths table with column 'path'"):
        theory.transformed_points(table.drop(columns="path"), 0.5)


@pytest.mark.parametrize("call, name", [
    (lambda: theory.prelec_curves([0.5], points=0), "points"),
    (lambda: theory.prelec_curves([]), "alphas"),
    (lambda: theory.prelec_curves([0.5, -1.0]), r"alphas\[1\]"),
    (lambda: theory.prelec_curves([0.5], beta=0), "beta"),
    (lambda: theory.pair_values(np.full((5, 5), 0.5), 0.7, [1], [2], []), "alphas"),
    (lambda: theory.preference_grid(np.full((5, 5), 0.5), 0.7, [1], [2], [1.0], [-1.0]), r"etas\[0\]"),
    (lambda: theory.transformed_set(np.full((5, 5), 0.5), 0.7, 0, [0.8], []), "etas"),
    (lambda: theory.information_column(0.0), "alpha"),
    (lambda: theory.sequence_rank("N,up"), "actions"),
    (lambda: theory.pareto_front([0.1, 0.2], [1.0]), "risk and information"),
    (lambda: casestudy.find_case_study(hv.Scenario(), "shannon", "behavioral(alpha=0.8,eta=2)", [0],
                                       max_shannon_fraction=1.5), "max_shannon_fraction"),
    (lambda: casestudy.find_case_study(hv.Scenario(), "shannon", "behavioral(alpha=0.8,eta=2)", [0],
                                       min_shannon_observations=-1), "min_shannon_observations"),
    (lambda: casestudy.find_case_study(hv.Scenario(), "shannon", "behavioral(alpha=0.8,eta=2)", [0],
                                       min_behavioral_observations=2.5), "min_behavioral_observations"),
    (lambda: casestudy.find_case_study(hv.Scenario(), "shannon", "behavioral(alpha=0.8,eta=2)", [0],
                                       shannon_causes=["lava"]), "shannon_causes"),
    (lambda: casestudy.find_case_study(hv.Scenario(), "shannon", "behavioral(alpha=0.8,eta=2)", []), "seeds"),
    (lambda: casestudy.find_case_study(hv.Scenario(), "shannon", "behavioral(alpha=0.8,eta=2)", [-1]), r"seeds\[0\]"),
    (lambda: casestudy.find_concept_decision(hv.Scenario(), METHODS, [0], deployments=[40]), r"deployments\[0\]"),
    (lambda: casestudy.find_concept_decision(hv.Scenario(), [], [0]), "objectives"),
])
def test_bad_inputs_fail_first_with_one_line(call, name, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError("validation must come before any work")

    monkeypatch.setattr(casestudy, "simulate", no_work)
    monkeypatch.setattr(theory, "candidate_paths", no_work)
    with pytest.raises(ValueError, match=f"^{name} ") as error:
        call()
    assert "\n" not in str(error.value)


def _naive_pareto(risk, info):
    n = len(risk)
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        for j in range(n):
            if risk[j] <= risk[i] and info[j] >= info[i] and (risk[j] < risk[i] or info[j] > info[i]):
                keep[i] = False
                break
    return keep


def test_pareto_front_matches_naive_dominance(decision):
    rng = np.random.default_rng(3)
    for _ in range(20):
        risk = rng.integers(0, 6, 40) / 5.0  # ties on purpose
        info = rng.integers(0, 6, 40) / 5.0
        np.testing.assert_array_equal(theory.pareto_front(risk, info), _naive_pareto(risk, info))
    _, found, _ = decision
    points, _ = theory.transformed_set(found["belief"], found["world"].lethality, found["start"], [0.8], [1.0])
    np.testing.assert_array_equal(points["pareto"].to_numpy(),
                                  _naive_pareto(points["w_risk"].round(12).to_numpy(), points["I_B"].round(12).to_numpy()))


def test_supporting_line_maximisers_are_planner_choices_on_the_frontier(decision):
    _, found, _ = decision
    belief, lethality, start = found["belief"], found["world"].lethality, found["start"]
    alphas, etas = [0.5, 0.8, 1.5], [0.0, 0.5, 1.0, 2.0, 4.0]
    points, lines = theory.transformed_set(belief, lethality, start, alphas, etas)
    cells = hv.candidate_paths(belief, lethality, start)["cells"]
    for _, line in lines.iterrows():
        p = hv.plan(belief, lethality, start, f"behavioral(alpha={line['alpha']},eta={line['eta']})")
        assert set(cells.iloc[int(line["path"])]) == set(p.cells)
        assert math.isclose(line["J"], p.value, rel_tol=1e-9, abs_tol=1e-12)
        mine = points[(points["alpha"] == line["alpha"])]
        # Prop. 2: the maximiser is on the Pareto frontier and no point lies above its line.
        assert bool(mine.loc[mine["path"] == line["path"], "pareto"].iloc[0]) or line["eta"] == 0.0
        assert np.all(mine["I_B"] - line["eta"] * mine["w_risk"] <= line["J"] + 1e-12)


def _naive_replay(scenario, world, belief, start, positions, seed, deployment):
    """Execute planned positions with plain loops over the counter-based uniforms, as
    tests/naive.py's run_episode does (streams 0 malfunction, 1 hazard, 2 observation)."""
    key = scenario.execution_key(seed)
    hazards = [bool(v) for v in world.hazards.ravel()]
    lethality = naive.flat(world.lethality)
    belief = naive.flat(belief)
    seen, observations = [], []
    for k, cell in enumerate(positions):
        new = cell != start and cell not in seen
        broke = naive.counter_uniform(key, deployment, k, 0) < scenario.malfunction
        struck = new and hazards[cell] and naive.counter_uniform(key, deployment, k, 1) < lethality[cell]
        if broke or struck:
            cause = "both" if broke and struck else ("hazard" if struck else "malfunction")
            return {"steps": k, "cause": cause, "observations": observations, "cell": cell}
        if new:
            seen.append(cell)
            y = naive.counter_uniform(key, deployment, k, 2) < (scenario.p_tp if hazards[cell] else scenario.p_fp)
            belief[cell] = naive.posterior(belief[cell], y, scenario.p_tp, scenario.p_fp)
            observations.append((cell, int(y)))
    return {"steps": len(positions), "cause": "none", "observations": observations, "cell": -1}


@pytest.mark.slow  # ~4 s: a case-study search over three seeds at horizon 8
def test_case_study_outcome_reverified():
    scenario = hv.Scenario(horizon=8)
    behavioral_label = "behavioral(alpha=0.8,eta=2)"
    case = casestudy.find_case_study(scenario, "shannon", behavioral_label, [20, 21, 22],
                                     min_shannon_observations=1)
    shannon, behavioral = case.objectives
    assert case.source == shannon  # the default source: the Shannon run provides the belief
    d, H = case.deployment, scenario.horizon
    ds = case.to_dataset()

    # Shannon: the whole Shannon run, re-simulated, executed exactly this deployment.
    trace = hv.simulate(scenario, "shannon", case.seed, trace=True).trace
    np.testing.assert_array_equal(trace["belief"].values[d], case.belief)
    assert int(trace["start"].values[d]) == case.start
    planned = [int(c) for c in trace["planned_cells"].values[d]]
    assert planned == [int(c) for c in ds["path_cells"].sel(objective=shannon).values]
    steps, cause = int(trace["executed_steps"].values[d]), str(trace["failure_cause"].values[d])
    observed = int((trace["observation"].values[d] >= 0).sum())
    assert (steps, cause, observed) == (case.outcomes[shannon]["steps"], case.outcomes[shannon]["cause"],
                                        case.outcomes[shannon]["observed"])
    assert cause in ("hazard", "both") and steps < H
    assert 1 <= observed <= 0.25 * case.outcomes[shannon]["planned"]
    fail = int(ds["failure_cell"].sel(objective=shannon))
    assert fail == planned[steps]
    assert trace["hazards"].values.ravel()[fail]  # "hazard" and "both" both mean the hazard struck

    # Behavioral: the brute-force planner of tests/naive.py and a plain replay of the draws.
    world = hv.make_world(scenario, case.seed)
    m = hv.parse_objective(behavioral_label)
    brute = naive.brute_force_plan(case.belief, world.lethality, case.start, m.family, dict(m.params), H,
                                   scenario.connectivity, scenario.p_tp, scenario.p_fp)
    assert brute.action_names == tuple(case.plans[behavioral].actions)
    assert math.isclose(brute.value, case.plans[behavioral].value, rel_tol=1e-9, abs_tol=1e-12)
    replay = _naive_replay(scenario, world, case.belief, case.start, brute.positions, case.seed, d)
    assert replay["cause"] == "none" and replay["steps"] == H
    assert len(replay["observations"]) == len(brute.cells) >= H - 1
    assert case.outcomes[behavioral]["cause"] == "none"
    assert case.outcomes[behavioral]["observed"] == case.outcomes[behavioral]["planned"] == len(brute.cells)
    assert [tuple(o) for o in case.outcomes[behavioral]["observations"]] == replay["observations"]
    assert int(ds["failure_cell"].sel(objective=behavioral)) == -1
    # The same replay of the Shannon path agrees with the simulator's run.
    again = _naive_replay(scenario, world, case.belief, case.start, planned, case.seed, d)
    assert (again["steps"], again["cause"], again["cell"]) == (steps, cause, fail)
    assert list(ds["observed"].values) == [observed, len(brute.cells)]


def test_case_study_not_found_says_so():
    with pytest.raises(casestudy.CaseStudyNotFound, match="no case found among"):
        casestudy.find_case_study(hv.Scenario(deployments=3), "shannon", "behavioral(alpha=0.8,eta=2)", [0],
                                  min_behavioral_observations=99)


NOTEBOOK_RUNS = {
    "01_theory": ({"concept_seeds": [1], "alpha_step": 0.25, "eta_step": 1.0, "frontier_alphas": [0.8, 1.0]},
                  "theory.nc"),
    "02_case_study": ({"seeds": [22], "show_candidates": 3}, "case_study.nc"),
}


@pytest.fixture(scope="module", params=sorted(NOTEBOOK_RUNS))
def executed_notebook(request, tmp_path_factory):
    """Each notebook executed once (papermill, tiny parameters, a temporary folder)."""
    papermill = pytest.importorskip("papermill")
    name = request.param
    parameters, data = NOTEBOOK_RUNS[name]
    folder = tmp_path_factory.mktemp(name)
    papermill.execute_notebook(str(ROOT / "notebooks" / f"{name}.ipynb"), str(folder / f"{name}.ipynb"),
                               parameters=parameters, cwd=str(folder), kernel_name="python3", progress_bar=False)
    return name, folder / "data" / data


@pytest.mark.slow  # runs the notebooks (papermill)
def test_notebook_writes_its_dataset(executed_notebook):
    name, path = executed_notebook
    assert path.exists()
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert "belief" in ds and ds.attrs["seed"] >= 0
        if name == "01_theory":
            assert ds.attrs["path1"] != ds.attrs["path2"] and ds.sizes["alpha"] == len(np.arange(0.2, 2.5001, 0.25))
        else:
            assert list(ds["failure_cause"].values)[1] == "none"
