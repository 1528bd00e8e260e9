"""Tests of hazardval.theory, hazardval.casestudy and the two book notebooks.

The helpers are checked against independent computations: the switching boundary
against a brute-force scan over eta of the objective's choice between the two paths,
the Pareto mask against a naive O(n^2) dominance check, the supporting-line maximisers
and rank-1 paths against the exact planner, and the case study's claimed outcome by
re-planning, re-executing and re-simulating it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import hazardval as hv
from hazardval import casestudy, theory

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
        name = table.attrs["methods"][label]
        best = table.loc[table[f"rank_{name}"] == 1]
        assert len(best) == 1
        assert set(best["cells"].iloc[0]) == set(p.cells)
        assert math.isclose(best[f"J_{name}"].iloc[0], p.value, rel_tol=1e-9, abs_tol=1e-12)
        chosen.add(frozenset(p.cells))
    assert len(chosen) == found["n_distinct"] >= 2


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
    assert math.isclose(float(hv.prelec_weight(1 / math.e, 0.3)), 1 / math.e, rel_tol=1e-12)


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


def test_case_study_outcome_reverified():
    scenario = hv.Scenario(horizon=8)
    case = casestudy.find_case_study(scenario, "shannon", "behavioral(alpha=0.8,eta=2)", [20, 21, 22],
                                     min_shannon_observations=1)
    shannon, behavioral = case.methods
    trace = hv.simulate(scenario, case.source, case.seed, trace=True).trace
    d = case.deployment
    np.testing.assert_array_equal(trace["belief"].values[d], case.belief)
    assert int(trace["start"].values[d]) == case.start
    world = hv.make_world(scenario, case.seed)
    outcomes = {}
    for label in case.methods:
        p = hv.plan(case.belief, world.lethality, case.start, label, horizon=8)
        assert p.actions == case.plans[label].actions
        outcomes[label] = hv.execute_path(scenario, world, case.belief, case.start, p.actions, case.seed, d)
        assert outcomes[label]["observed"] == case.outcomes[label]["observed"]
    # Shannon is the source: its executed deployment in the run is exactly the replay.
    assert int(trace["executed_steps"].values[d]) == outcomes[shannon]["steps"]
    assert str(trace["failure_cause"].values[d]) == outcomes[shannon]["cause"]
    assert outcomes[shannon]["cause"] in ("hazard", "both")
    assert 1 <= outcomes[shannon]["observed"] <= 0.25 * outcomes[shannon]["planned"]
    assert outcomes[behavioral]["cause"] == "none"
    assert outcomes[behavioral]["observed"] == outcomes[behavioral]["planned"] >= 7
    ds = case.to_dataset()
    assert list(ds["observed"].values) == [outcomes[shannon]["observed"], outcomes[behavioral]["observed"]]
    fail = int(ds["failure_cell"].sel(objective=shannon))
    assert world.hazards.ravel()[fail] if outcomes[shannon]["cause"] == "hazard" else True
    assert int(ds["failure_cell"].sel(objective=behavioral)) == -1


def test_case_study_not_found_says_so():
    with pytest.raises(casestudy.CaseStudyNotFound, match="no case found among"):
        casestudy.find_case_study(hv.Scenario(deployments=3), "shannon", "behavioral(alpha=0.8,eta=2)", [0],
                                  min_behavioral_observations=99)


@pytest.mark.parametrize("name, parameters, data", [
    ("01_theory", {"concept_seeds": [1], "alpha_step": 0.25, "eta_step": 1.0, "frontier_alphas": [0.8, 1.0]},
     "theory.nc"),
    ("02_case_study", {"seeds": [22], "show_candidates": 3}, "case_study.nc"),
])
def test_notebook_runs(tmp_path, name, parameters, data):
    papermill = pytest.importorskip("papermill")
    xr = pytest.importorskip("xarray")
    out = tmp_path / f"{name}.ipynb"
    papermill.execute_notebook(str(ROOT / "notebooks" / f"{name}.ipynb"), str(out), parameters=parameters,
                               cwd=str(tmp_path), kernel_name="python3", progress_bar=False)
    path = tmp_path / "data" / data
    assert path.exists()
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert "belief" in ds and ds.attrs["seed"] >= 0
