"""The analysis layer on hand-built datasets whose answers are known."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hazardval import analysis, paper
from hazardval.errors import HazardvalError
from hazardval.analysis import aggregate, compare_with_paper, degenerate, frontier_frequency, frontier_membership
from hazardval.model.objectives import parse_objective
from hazardval.model.scenario import Scenario

from naive import METRICS  # tests/naive.py: the independent restatement of the metrics

# Values of a healthy, non-degenerate policy.
HEALTHY = {"entropy_reduction": 5.0, "hazard_risk": 2.0, "total_risk": 3.0, "losses": 1.0, "hazard_losses": 1.0,
           "malfunction_losses": 0.0, "noops": 0.0, "max_distance": 4.0, "observations": 10.0,
           "planned_observations": 12.0}


def make(per_method, *, structures=("clustered",), densities=(0.1,), lethalities=(0.7,), seeds=2, deployments=40,
         stage="stage1", scenario=None):
    """A sweep-shaped dataset: ``per_method[label][metric]`` is a scalar (same in every
    run) or an array of shape ``(len(structures), seeds)`` (the same for every density
    and lethality) or of the full scenario shape ``(structures, densities, lethalities,
    seeds)``; unspecified metrics are HEALTHY. Objective coordinates and the recorded
    scenario parameters are as in a real sweep."""
    labels = list(per_method)
    full = (len(structures), len(densities), len(lethalities), seeds)
    data = {}
    for metric in METRICS:
        values = np.empty((*full[:3], len(labels), seeds))
        for m, label in enumerate(labels):
            given = np.asarray(per_method[label].get(metric, HEALTHY[metric]), dtype=float)
            if given.ndim == 2:
                given = given[:, None, None, :]
            values[:, :, :, m, :] = np.broadcast_to(given, full)
        data[metric] = (("structure", "density", "lethality", "objective", "seed"), values)
    methods = [parse_objective(label) for label in labels]
    coords = {"structure": list(structures), "density": list(densities), "lethality": list(lethalities),
              "objective": [m.label for m in methods], "seed": np.arange(seeds),
              "family": ("objective", [m.family for m in methods])}
    for name in ("alpha", "eta", "delta", "beta"):
        coords[name] = ("objective", [m.get(name) for m in methods])
    params = Scenario(deployments=deployments, **(scenario or {})).parameters()
    for facet in ("structure", "density", "lethality"):
        params.pop(facet)
    return xr.Dataset(data, coords=coords, attrs={"stage": stage, "scenario_parameters": json.dumps(params, sort_keys=True)})


# --------------------------------------------------------------------------- aggregate
def test_aggregate_means_pool_scenarios_and_seeds():
    a = np.array([[1.0, 2.0, 3.0], [10.0, 20.0, 30.0]])  # 2 structures x 3 seeds
    ds = make({"shannon": {"entropy_reduction": a, "hazard_risk": 0.5},
               "risk_penalized(eta=2)": {"entropy_reduction": a * 2}}, structures=("clustered", "frontier"), seeds=3)
    table = aggregate(ds)
    assert list(table.index) == ["shannon", "risk_penalized(eta=2)"]
    assert list(table.columns.get_level_values(0).unique()) == list(paper.PAPER_COLUMNS)
    assert table.loc["shannon", ("entropy_reduction", "mean")] == pytest.approx(66 / 6)
    assert table.loc["risk_penalized(eta=2)", ("entropy_reduction", "mean")] == pytest.approx(132 / 6)
    assert table.loc["shannon", ("hazard_risk", "mean")] == 0.5
    # Constant data: the interval collapses on the mean.
    assert table.loc["shannon", ("hazard_risk", "low")] == table.loc["shannon", ("hazard_risk", "high")] == 0.5
    # Seeds are resampled within each structure: a resampled mean is the average of the two
    # structures' resampled means, so it lies in [(1 + 10) / 2, (3 + 30) / 2] for shannon.
    for label, scale in (("shannon", 1), ("risk_penalized(eta=2)", 2)):
        low, mean, high = (table.loc[label, ("entropy_reduction", s)] for s in ("low", "mean", "high"))
        assert 5.5 * scale <= low < mean < high <= 16.5 * scale
    # Only some methods and metrics, in the order asked, with canonical labels.
    part = aggregate(ds, ["risk_penalized(eta=2.0)"], metrics=["noops", "entropy_reduction"])
    assert list(part.index) == ["risk_penalized(eta=2)"]
    assert list(part.columns.get_level_values(0).unique()) == ["noops", "entropy_reduction"]


def test_aggregate_interval_contains_the_mean_and_shrinks_with_more_data():
    rng = np.random.default_rng(1)
    widths = []
    for seeds in (10, 100, 1000):
        # Two scenarios with different means and seed-to-seed spread.
        values = np.array([[10.0], [30.0]]) + rng.normal(0.0, [[3.0], [1.0]], size=(2, seeds))
        ds = make({"shannon": {"entropy_reduction": values}}, structures=("clustered", "frontier"), seeds=seeds)
        table = aggregate(ds, n_boot=1000)
        low, mean, high = (table.loc["shannon", ("entropy_reduction", s)] for s in ("low", "mean", "high"))
        assert mean == pytest.approx(values.mean(), rel=1e-12)
        assert low < mean < high
        widths.append(high - low)
        # A normal-theory 95% interval of the stratified mean for comparison: the bootstrap one is close to it.
        half = 1.96 * np.sqrt(values.var(axis=1, ddof=1).sum() / seeds) / 2
        assert 0.6 * 2 * half < high - low < 1.4 * 2 * half
    assert widths[0] > widths[1] > widths[2]
    assert widths[0] / widths[2] > 5  # ~ sqrt(100) = 10


def test_aggregate_differences_between_scenarios_do_not_widen_the_interval():
    # Four scenarios, each constant over its seeds but far apart: nothing varies from seed
    # to seed, so the stratified interval collapses on the mean (a bootstrap of runs pooled
    # over scenarios would be wide here).
    per_scenario = np.array([1.0, 10.0, 100.0, 1000.0])
    values = np.repeat(per_scenario[:, None], 5, axis=1)
    ds = make({"shannon": {"entropy_reduction": values}}, structures=("clustered", "frontier", "uniform", "gradient"),
              seeds=5)
    row = aggregate(ds, metrics=["entropy_reduction"], n_boot=500).loc["shannon", "entropy_reduction"]
    assert row["mean"] == pytest.approx(1111.0 / 4, rel=1e-12)
    assert row["low"] == pytest.approx(row["mean"], rel=1e-12)
    assert row["high"] == pytest.approx(row["mean"], rel=1e-12)


def test_aggregate_width_follows_the_within_scenario_spread():
    # 3 scenarios (means 0, 50, 100; seed-to-seed sd 3) x 200 seeds: the stratified standard
    # error of the mean is sqrt(sum_s 9 / 200) / 3, far below the pooled runs' sd / sqrt(600).
    rng = np.random.default_rng(4)
    seeds = 200
    values = np.array([0.0, 50.0, 100.0])[:, None] + rng.normal(0.0, 3.0, size=(3, seeds))
    ds = make({"shannon": {"entropy_reduction": values}}, structures=("clustered", "frontier", "uniform"), seeds=seeds)
    row = aggregate(ds, metrics=["entropy_reduction"], n_boot=2000).loc["shannon", "entropy_reduction"]
    assert row["low"] < row["mean"] < row["high"]
    stratified = np.sqrt(sum(values[s].var(ddof=1) for s in range(3)) / seeds) / 3
    assert 0.8 * 2 * 1.96 * stratified < row["high"] - row["low"] < 1.2 * 2 * 1.96 * stratified


def test_aggregate_uses_the_same_resamples_for_every_method_and_metric():
    values = np.random.default_rng(5).normal(5.0, 2.0, size=(2, 30))
    ds = make({"shannon": {"entropy_reduction": values, "losses": 3 * values - 1},
               "risk_penalized(eta=2)": {"entropy_reduction": 2 * values + 7}}, structures=("clustered", "frontier"),
              seeds=30)
    table = aggregate(ds, metrics=["entropy_reduction", "losses"], n_boot=300, seed=9)
    base = table.loc["shannon", "entropy_reduction"]
    # An affine map of the runs maps every resampled mean, hence the percentiles, the same way.
    for (label, metric), (a, b) in {("risk_penalized(eta=2)", "entropy_reduction"): (2, 7),
                                    ("shannon", "losses"): (3, -1)}.items():
        for stat in ("mean", "low", "high"):
            assert table.loc[label, (metric, stat)] == pytest.approx(a * base[stat] + b, rel=1e-10)
    # The seed of the resampling matters, and nothing else does.
    other = aggregate(ds, metrics=["entropy_reduction", "losses"], n_boot=300, seed=10)
    assert other.loc["shannon", ("entropy_reduction", "low")] != base["low"]
    assert other.loc["shannon", ("entropy_reduction", "mean")] == base["mean"]


def test_aggregate_confidence_level_and_reproducibility():
    values = np.random.default_rng(2).exponential(2.0, size=(1, 50))
    ds = make({"shannon": {"losses": values}}, seeds=50)
    wide = aggregate(ds, metrics=["losses"], confidence=0.99)
    narrow = aggregate(ds, metrics=["losses"], confidence=0.5)
    assert wide.loc["shannon", ("losses", "low")] < narrow.loc["shannon", ("losses", "low")]
    assert wide.loc["shannon", ("losses", "high")] > narrow.loc["shannon", ("losses", "high")]
    pd.testing.assert_frame_equal(aggregate(ds, seed=3), aggregate(ds, seed=3))
    for bad in [dict(confidence=1.0), dict(confidence=0), dict(n_boot=0), dict(metrics=["nope"]),
                dict(objectives=["behavioral(alpha=0.3,eta=1)"])]:
        with pytest.raises(ValueError):
            aggregate(ds, **bad)


def test_format_table_uses_the_paper_names():
    ds = make({"shannon": {}, "behavioral(alpha=0.8,eta=2)": {"entropy_reduction": 18.456}, "behavioral(alpha=0.5,eta=0)": {}})
    shown = analysis.format_table(aggregate(ds, metrics=["entropy_reduction"]))
    assert list(shown.index) == ["Shannon", "Beh. risk (α=0.8, η=2)", "Beh. IG (α=0.5)"]
    assert shown.loc["Beh. risk (α=0.8, η=2)", "Entropy"] == "18.46 [18.46, 18.46]"


# --------------------------------------------------------------------------- paper comparison
# Paper Table 2 (Stage 1), copied from the SPEC: Entropy, Hazard risk, Total risk, Losses, Hazard loss, Malf. loss.
PAPER_STAGE1_SHANNON = (41.72, 30.96, 33.00, 21.21, 14.62, 7.36)
PAPER_STAGE1_BEH_08 = (18.46, 9.49, 16.39, 11.81, 3.15, 8.79)
PAPER_STAGE2_BEH_05_1 = (31.81, 16.22, 21.60, 13.39, 4.83, 8.81)


def test_paper_tables_match_the_spec():
    assert paper.PAPER_TABLES["stage1"]["shannon"] == PAPER_STAGE1_SHANNON
    assert paper.PAPER_TABLES["stage1"]["behavioral(alpha=0.8,eta=2)"] == PAPER_STAGE1_BEH_08
    assert paper.PAPER_TABLES["stage2"]["behavioral(alpha=0.5,eta=1)"] == PAPER_STAGE2_BEH_05_1
    assert len(paper.PAPER_TABLES["stage1"]) == 5 and len(paper.PAPER_TABLES["stage2"]) == 4


def test_compare_with_paper_deltas():
    ours = {m: float(10 + i) for i, m in enumerate(paper.PAPER_COLUMNS)}  # 10, 11, ..., 15
    ds = make({"behavioral(alpha=0.8,eta=2)": ours, "behavioral(alpha=0.5,eta=0)": {}, "shannon": {"losses": 20.0}})
    table = compare_with_paper(ds)
    # Only the paper's methods, in the paper's order.
    assert list(table.index) == ["shannon", "behavioral(alpha=0.8,eta=2)"]
    for i, metric in enumerate(paper.PAPER_COLUMNS):
        row = table.loc["behavioral(alpha=0.8,eta=2)", metric]
        assert row["ours"] == 10 + i
        assert row["paper"] == PAPER_STAGE1_BEH_08[i]
        assert row["delta"] == pytest.approx(10 + i - PAPER_STAGE1_BEH_08[i], abs=1e-12)
        assert row["low"] == row["high"] == 10 + i
    assert table.loc["shannon", ("losses", "delta")] == pytest.approx(20.0 - 21.21)
    assert table.loc["shannon", ("entropy_reduction", "delta")] == pytest.approx(5.0 - 41.72)


def test_compare_with_paper_stage_choice_and_errors():
    ds = make({"behavioral(alpha=0.5,eta=1)": {"entropy_reduction": 30.0}}, stage="stage2")
    table = compare_with_paper(ds)
    assert table.loc["behavioral(alpha=0.5,eta=1)", ("entropy_reduction", "delta")] == pytest.approx(30.0 - 31.81)
    with pytest.raises(ValueError, match="paper's objectives"):
        compare_with_paper(ds, stage="stage1")  # no Stage 1 paper method in it
    with pytest.raises(ValueError, match="stage"):
        compare_with_paper(ds, stage="stage3")
    no_stage = make({"shannon": {}}, stage="run")
    with pytest.raises(ValueError, match="stage"):
        compare_with_paper(no_stage)
    assert compare_with_paper(no_stage, stage="stage2").loc["shannon", ("hazard_risk", "paper")] == 30.62


# --------------------------------------------------------------------------- degeneracy
def degeneracy_dataset(deployments=40):
    return make({
        "shannon": {},                                                              # healthy
        "behavioral(alpha=0.3,eta=8)": {"entropy_reduction": [[0.2, 1.2]]},         # mean 0.7 < 1
        "chance_constrained(delta=0.1)": {"max_distance": [[1.0, 2.0]]},             # mean 1.5 < 2
        "chance_constrained(delta=0.2)": {"noops": [[24.0, 26.0]]},                 # 25/40 > 0.5
        "risk_penalized(eta=8)": {"entropy_reduction": 1.0, "max_distance": 2.0, "noops": 20.0},  # on every boundary
    }, deployments=deployments)


def _flags(result):
    assert result.dims == ("structure", "density", "lethality", "objective")
    assert result.dtype == bool
    return dict(zip(result["objective"].values, result.values[0, 0, 0]))


def test_degenerate_each_criterion_with_default_thresholds():
    assert analysis.DEGENERACY_DEFAULTS == {"min_entropy_reduction": 1.0, "min_max_distance": 2.0,
                                            "max_noop_fraction": 0.5}
    assert _flags(degenerate(degeneracy_dataset())) == {
        "shannon": False, "behavioral(alpha=0.3,eta=8)": True, "chance_constrained(delta=0.1)": True,
        "chance_constrained(delta=0.2)": True, "risk_penalized(eta=8)": False}


@pytest.mark.parametrize("thresholds, flagged", [
    (dict(min_entropy_reduction=0.5), {"chance_constrained(delta=0.1)", "chance_constrained(delta=0.2)"}),
    (dict(min_entropy_reduction=1.01), {"behavioral(alpha=0.3,eta=8)", "chance_constrained(delta=0.1)",
                                        "chance_constrained(delta=0.2)", "risk_penalized(eta=8)"}),
    (dict(min_max_distance=1.5), {"behavioral(alpha=0.3,eta=8)", "chance_constrained(delta=0.2)"}),
    (dict(min_max_distance=4.5), {"shannon", "behavioral(alpha=0.3,eta=8)", "chance_constrained(delta=0.1)",
                                  "chance_constrained(delta=0.2)", "risk_penalized(eta=8)"}),
    (dict(min_max_distance=3.99), {"behavioral(alpha=0.3,eta=8)", "chance_constrained(delta=0.1)",
                                   "chance_constrained(delta=0.2)", "risk_penalized(eta=8)"}),
    (dict(max_noop_fraction=0.625), {"behavioral(alpha=0.3,eta=8)", "chance_constrained(delta=0.1)"}),
    (dict(max_noop_fraction=0.49), {"behavioral(alpha=0.3,eta=8)", "chance_constrained(delta=0.1)",
                                    "chance_constrained(delta=0.2)", "risk_penalized(eta=8)"}),
    (dict(min_entropy_reduction=0, min_max_distance=0, max_noop_fraction=1), set()),
])
def test_degenerate_thresholds(thresholds, flagged):
    flags = _flags(degenerate(degeneracy_dataset(), **thresholds))
    assert {m for m, f in flags.items() if f} == flagged


def test_degenerate_noop_fraction_uses_the_dataset_deployments():
    flags = _flags(degenerate(degeneracy_dataset(deployments=50)))  # 25/50 = 0.5 is not > 0.5
    assert not flags["chance_constrained(delta=0.2)"]
    assert flags["behavioral(alpha=0.3,eta=8)"] and flags["chance_constrained(delta=0.1)"]
    with pytest.raises(ValueError, match="max_noop_fraction"):
        degenerate(degeneracy_dataset(), max_noop_fraction=1.5)


# --------------------------------------------------------------------------- frontier
def frontier_dataset():
    # Two scenarios (structures); values (entropy_reduction, hazard_risk) per method.
    points = {
        "shannon":                       [(10.0, 5.0), (10.0, 5.0)],
        "risk_penalized(eta=2)":         [(8.0, 5.0), (12.0, 4.0)],   # dominated by shannon | dominates all
        "behavioral(alpha=0.8,eta=2)":   [(12.0, 8.0), (9.0, 5.0)],   # on the front | dominated
        "behavioral(alpha=1,eta=2)":     [(10.0, 5.0), (12.0, 4.0)],  # ties shannon | ties risk_penalized
        "chance_constrained(delta=0.1)": [(20.0, 1.0), (20.0, 1.0)],  # best of all, but degenerate (no-ops)
    }
    per_method = {}
    for label, pts in points.items():
        per_method[label] = {
            "entropy_reduction": np.array([[p[0]] * 2 for p in pts]),
            "hazard_risk": np.array([[p[1] - 0.5, p[1] + 0.5] for p in pts]),  # means as listed
        }
    per_method["chance_constrained(delta=0.1)"]["noops"] = 30.0
    return make(per_method, structures=("clustered", "frontier"))


def _front(table):
    """``{structure: objectives on its frontier}`` of a :func:`frontier_membership` table (one density, lethality)."""
    assert table[["density", "lethality"]].drop_duplicates().shape[0] == 1
    assert set(table["frontier"]) <= {0, 1}
    return {s: set(part.loc[part["frontier"] == 1, "objective"]) for s, part in table.groupby("structure", sort=False)}


def test_nondominated_with_ties_and_a_degenerate_method():
    front = _front(frontier_membership(frontier_dataset()))
    assert front["clustered"] == {"shannon", "behavioral(alpha=1,eta=2)", "behavioral(alpha=0.8,eta=2)"}
    assert front["frontier"] == {"risk_penalized(eta=2)", "behavioral(alpha=1,eta=2)"}


def test_nondominated_counts_the_degenerate_method_when_thresholds_allow_it():
    front = _front(frontier_membership(frontier_dataset(), max_noop_fraction=1.0))
    assert front == {"clustered": {"chance_constrained(delta=0.1)"}, "frontier": {"chance_constrained(delta=0.1)"}}


def test_nondominated_single_method_and_strictness():
    # Better in one objective and equal in the other dominates; equal in both does not.
    ds = make({"shannon": {"entropy_reduction": 5.0, "hazard_risk": 2.0},
               "risk_penalized(eta=1)": {"entropy_reduction": 5.0, "hazard_risk": 1.999},
               "risk_penalized(eta=2)": {"entropy_reduction": 5.0, "hazard_risk": 1.999}})
    assert _front(frontier_membership(ds)) == {"clustered": {"risk_penalized(eta=1)", "risk_penalized(eta=2)"}}
    assert _front(frontier_membership(make({"shannon": {}}))) == {"clustered": {"shannon"}}


def test_frontier_frequency_counts():
    table = frontier_frequency(frontier_dataset())
    want = {  # count, degenerate
        "behavioral(alpha=1,eta=2)": (2, 0),
        "shannon": (1, 0),
        "risk_penalized(eta=2)": (1, 0),
        "behavioral(alpha=0.8,eta=2)": (1, 0),
        "chance_constrained(delta=0.1)": (0, 2),
    }
    assert set(table.index) == set(want)
    for label, (count, bad) in want.items():
        assert table.loc[label, "count"] == count, label
        assert table.loc[label, "degenerate"] == bad, label
        assert table.loc[label, "scenarios"] == 2
        assert table.loc[label, "frequency"] == pytest.approx(count / 2)
    assert table.index[0] == "behavioral(alpha=1,eta=2)"
    assert table.index[-1] == "chance_constrained(delta=0.1)"
    assert list(table["frequency"]) == sorted(table["frequency"], reverse=True)
    relaxed = frontier_frequency(frontier_dataset(), max_noop_fraction=1.0)
    assert relaxed.loc["chance_constrained(delta=0.1)", "count"] == 2
    assert relaxed.loc["chance_constrained(delta=0.1)", "degenerate"] == 0
    assert relaxed["count"].sum() == 2
    # The frontier of frontier_membership gives the same table, without computing it again.
    for options in ({}, {"max_noop_fraction": 1.0}):
        membership = analysis.frontier_membership(frontier_dataset(), **options)
        pd.testing.assert_frame_equal(frontier_frequency(frontier_dataset(), membership=membership),
                                      frontier_frequency(frontier_dataset(), **options))
    with pytest.raises(ValueError, match="^degeneracy thresholds must go to frontier_membership"):
        frontier_frequency(frontier_dataset(), membership=membership, max_noop_fraction=1.0)


# --------------------------------------------------------------------------- pooled points
def pooled_dataset():
    # Two structures x two seeds; the pooled means (over all four runs) are in the comments.
    return make({
        "shannon": {"entropy_reduction": [[10.0, 12.0], [6.0, 8.0]],              # 9
                    "hazard_risk": [[5.0, 5.0], [3.0, 3.0]]},                      # 4
        "risk_penalized(eta=2)": {"entropy_reduction": 8.0,                        # 8
                                  "hazard_risk": [[2.0, 4.0], [2.0, 4.0]]},        # 3
        "behavioral(alpha=0.8,eta=2)": {"entropy_reduction": [[7.0, 7.0], [9.0, 9.0]],  # 8: dominated by risk_penalized
                                        "hazard_risk": [[3.0, 3.0], [4.0, 4.0]]},        # 3.5
        "chance_constrained(delta=0.1)": {"entropy_reduction": [[0.5, 0.5], [1.8, 1.8]],  # 1.15: not degenerate pooled
                                          "hazard_risk": 0.1, "noops": [[10.0, 30.0], [20.0, 20.0]]},  # 20 / 40
        "behavioral(alpha=0.5,eta=0)": {"entropy_reduction": 20.0, "hazard_risk": 1.0,  # best, but
                                        "max_distance": [[1.0, 1.0], [2.0, 2.0]]},     # 1.5 < 2: degenerate
    }, structures=("clustered", "frontier"))


def test_pooled_points_on_means_over_all_runs():
    ds = pooled_dataset()
    points = analysis.pooled_points(ds)
    assert list(points.index) == list(ds["objective"].values)
    assert points.loc["shannon", "entropy_reduction"] == 9.0
    assert points.loc["shannon", "hazard_risk"] == 4.0
    assert points.loc["behavioral(alpha=0.8,eta=2)", "hazard_risk"] == 3.5
    assert points.loc["chance_constrained(delta=0.1)", "entropy_reduction"] == pytest.approx(1.15)
    assert points.loc["chance_constrained(delta=0.1)", "noop_fraction"] == 0.5
    assert points.loc["behavioral(alpha=0.5,eta=0)", "max_distance"] == 1.5
    assert dict(points["status"]) == {
        "shannon": "on frontier", "risk_penalized(eta=2)": "on frontier", "behavioral(alpha=0.8,eta=2)": "dominated",
        "chance_constrained(delta=0.1)": "on frontier", "behavioral(alpha=0.5,eta=0)": "degenerate"}
    assert list(points["degenerate"]) == [False, False, False, False, True]
    assert list(points["frontier"]) == [True, True, False, True, False]
    assert list(points["paper"]) == [True, True, True, False, False]  # rows of the paper's Table 2
    assert list(points["family"]) == ["Shannon", "Risk-penalized Shannon", "Behavioral risk",
                                      "Chance-constrained Shannon", "Behavioral IG"]
    assert points.loc["behavioral(alpha=0.8,eta=2)", "name"] == "Beh. risk (α=0.8, η=2)"
    assert points.loc["behavioral(alpha=0.8,eta=2)", "alpha"] == 0.8
    # Per scenario (Stage 2's view), chance_constrained is degenerate on the clustered structure (0.5 nats).
    per_scenario = degenerate(ds).sel({"objective": "chance_constrained(delta=0.1)"})
    assert list(per_scenario.values.ravel()) == [True, False]
    # The thresholds are parameters.
    strict = analysis.pooled_points(ds, min_entropy_reduction=1.2)
    assert strict.loc["chance_constrained(delta=0.1)", "status"] == "degenerate"
    assert strict.loc["behavioral(alpha=0.8,eta=2)", "status"] == "dominated"
    with pytest.raises(ValueError, match="degeneracy thresholds must be among"):
        analysis.pooled_points(ds, min_entropy=1.0)


# --------------------------------------------------------------------------- regimes
def regimes_dataset(with_shannon=True):
    reference = {"shannon": {"entropy_reduction": 20.0, "hazard_risk": 10.0}} if with_shannon else {
        "behavioral(alpha=1,eta=0)": {"entropy_reduction": 20.0, "hazard_risk": 10.0}}
    return make({
        **reference,
        "behavioral(alpha=0.8,eta=0.5)": {"hazard_risk": [[9.0, 10.0]]},     # 9.5 / 10 = 0.95: aggressive
        "behavioral(alpha=0.8,eta=1)": {"hazard_risk": 9.0},                 # 0.9: aggressive (boundary)
        "behavioral(alpha=0.8,eta=2)": {"hazard_risk": 7.0, "entropy_reduction": 14.0},  # 0.7: intermediate
        "behavioral(alpha=0.8,eta=4)": {"hazard_risk": 6.0},                 # 0.6: conservative (boundary)
        "behavioral(alpha=0.8,eta=8)": {"hazard_risk": 0.5, "entropy_reduction": 0.2},  # degenerate: suppressed
        "behavioral(alpha=2,eta=8)": {"hazard_risk": 0.0, "entropy_reduction": 3.0},    # 0: conservative
        "behavioral(alpha=1.5,eta=1,beta=2)": {},                            # beta != 1: not a regime setting
        "risk_penalized(eta=2)": {},                                         # not Behavioral
    })


def test_behavioral_regimes_rules():
    table = analysis.behavioral_regimes(regimes_dataset())
    assert list(table.index) == ["behavioral(alpha=0.8,eta=0.5)", "behavioral(alpha=0.8,eta=1)",
                                 "behavioral(alpha=0.8,eta=2)", "behavioral(alpha=0.8,eta=4)",
                                 "behavioral(alpha=0.8,eta=8)", "behavioral(alpha=2,eta=8)"]
    assert list(table["regime"]) == ["aggressive", "aggressive", "intermediate", "conservative", "suppressed",
                                     "conservative"]
    assert list(table["risk_fraction"]) == pytest.approx([0.95, 0.9, 0.7, 0.6, 0.05, 0.0])
    assert table.loc["behavioral(alpha=0.8,eta=2)", "information_per_risk"] == pytest.approx(2.0)
    assert table.loc["behavioral(alpha=0.8,eta=1)", "information_per_risk"] == pytest.approx(5.0 / 9.0)
    assert np.isnan(table.loc["behavioral(alpha=2,eta=8)", "information_per_risk"])  # zero risk
    assert list(table["alpha"]) == [0.8] * 5 + [2.0]
    # The fractions and the degeneracy thresholds are parameters.
    moved = analysis.behavioral_regimes(regimes_dataset(), aggressive_risk_fraction=0.96,
                                        conservative_risk_fraction=0.7, min_entropy_reduction=0.1)
    assert list(moved["regime"]) == ["intermediate", "intermediate", "conservative", "conservative", "conservative",
                                     "conservative"]
    # Without Shannon, Beh. IG with alpha = 1 (the same objective) is the reference (and a setting itself).
    alone = analysis.behavioral_regimes(regimes_dataset(with_shannon=False))
    assert list(alone["regime"]) == ["aggressive"] + list(table["regime"])
    assert alone.loc["behavioral(alpha=1,eta=0)", "risk_fraction"] == 1.0
    # Precomputed pooled points give the same table.
    points = analysis.pooled_points(regimes_dataset(), min_entropy_reduction=0.1)
    pd.testing.assert_frame_equal(
        analysis.behavioral_regimes(regimes_dataset(), aggressive_risk_fraction=0.96, conservative_risk_fraction=0.7,
                                    points=points), moved)
    with pytest.raises(ValueError, match="^degeneracy thresholds must go to pooled_points"):
        analysis.behavioral_regimes(regimes_dataset(), points=points, min_entropy_reduction=0.1)


def test_behavioral_regimes_errors():
    with pytest.raises(ValueError, match="conservative_risk_fraction"):
        analysis.behavioral_regimes(regimes_dataset(), aggressive_risk_fraction=0.5, conservative_risk_fraction=0.6)
    with pytest.raises(ValueError, match="Shannon objective"):
        analysis.behavioral_regimes(make({"behavioral(alpha=0.8,eta=1)": {}}))


# --------------------------------------------------------------------------- settings table
def settings_datasets(**scenario):
    stage1 = make({"shannon": {}, "behavioral(alpha=0.8,eta=2)": {}}, structures=("clustered", "frontier"), seeds=3,
                  deployments=scenario.pop("deployments", 40), scenario=scenario)
    stage2 = make({"shannon": {}}, structures=("clustered", "frontier", "uniform", "gradient"),
                  densities=(0.05, 0.1, 0.2), lethalities=(0.5, 0.7, 0.9), seeds=2, stage="stage2",
                  deployments=json.loads(stage1.attrs["scenario_parameters"])["deployments"], scenario=scenario)
    return stage1, stage2


def test_settings_table_paper_column_does_not_follow_our_settings():
    ours = analysis.settings_table(*settings_datasets())
    prior = np.linspace(0.2, 0.8, 21 * 21).reshape(21, 21)
    changed = analysis.settings_table(*settings_datasets(grid_size=21, p_tp=0.8, p_fp=0.1, malfunction=0.1,
                                                         deployments=30, connectivity=8, prior=prior),
                                      n_boot=500, confidence=0.9)
    assert list(changed.columns) == ["paper", "ours"]
    pd.testing.assert_series_equal(changed["paper"], ours["paper"])
    paper = ours["paper"]
    assert paper["Grid and base"].startswith("15×15 grid (Table 1)")
    assert paper["Sensor"].startswith("p_TP = 0.90, p_FP = 0.05 (Table 1)")
    assert paper["Malfunction"].startswith("rate 0.05 (Table 1)")
    assert paper["Runs"] == "40 deployments per run; 100 (Stage 1) and 50 (Stage 2) seeds (Table 1)"
    assert paper["Stage 1 design"] == ("2 hazard structures (clustered, frontier), density 0.10, lethality 0.70, "
                                       "100 seeds (Table 1)")
    assert paper["Stage 2 design"] == ("4 hazard structures, density 0.05/0.10/0.20, lethality 0.5/0.7/0.9, "
                                       "50 seeds (Table 1)")
    # Ours: from the datasets and the parameters passed in.
    mine = changed["ours"]
    assert mine["Grid and base"].startswith("21×21") and "(10, 10)" in mine["Grid and base"]
    assert mine["Sensor"].startswith("p_TP = 0.8, p_FP = 0.1;")
    assert mine["Malfunction"].startswith("probability 0.1 at every step")
    assert mine["Runs"] == "30 deployments per run; Stage 1: 3 seeds; Stage 2: 2 seeds"
    assert mine["Stage 1 design"] == "2 hazard structures (clustered, frontier), density 0.1, lethality 0.7, 3 seeds"
    assert "9^5 sequences" in mine["Action set and horizon"]
    assert mine["Ties"].endswith("(action order stay, N, S, E, W, NE, NW, SE, SW)")
    assert mine["Prior belief"] == "b₀(c) = a 21×21 per-cell map (min 0.2, mean 0.5, max 0.8) for every cell, b₀(base) = 0"
    assert "90% stratified percentile-bootstrap intervals (500 resamples;" in mine["Aggregates"]
    assert "0.05 → 22, 0.1 → 44, 0.2 → 88" in mine["Number of hazards"]  # round(0.1 * 441) = 44
    # The defaults.
    assert ours.loc["Ties", "ours"].endswith("(action order stay, N, S, E, W)")
    assert ours.loc["Prior belief", "ours"] == "b₀(c) = 0.5 for every cell, b₀(base) = 0"
    assert "95% stratified percentile-bootstrap intervals (2000 resamples;" in ours.loc["Aggregates", "ours"]
    assert "0.1 → 22" in ours.loc["Number of hazards", "ours"]  # Python's round(22.5) == 22
    assert ours.loc["Prelec β", "ours"].startswith("β = 1;")
    # Without Stage 2.
    alone = analysis.settings_table(settings_datasets()[0])
    assert alone.loc["Stage 2 design", "ours"] == "no dataset"
    assert alone.loc["Runs", "ours"] == "40 deployments per run; Stage 1: 3 seeds"
    pd.testing.assert_series_equal(alone["paper"], ours["paper"])
    markdown = analysis.settings_markdown(ours)
    assert "- **Sensor.** *Paper:* p_TP = 0.90, p_FP = 0.05 (Table 1)" in markdown


def test_settings_ours_column_is_fed_from_the_recorded_scenario():
    # Every shared setting away from its default; the expected text is worked out from these numbers.
    scenario = dict(grid_size=11, base=(2, 3), frontier_radius=4.5, n_clusters=5, cluster_sigma=2.5, frontier_width=0.5,
                    gradient_power=2.0, horizon=4, connectivity=8, p_tp=0.8, p_fp=0.1, malfunction=0.02, prior=0.3)
    stage1 = make({"shannon": {}, "behavioral(alpha=0.8,eta=2,beta=0.7)": {}}, structures=("clustered", "frontier"),
                  densities=(0.1, 0.2), deployments=12, scenario=scenario)
    mine = analysis.settings_table(stage1)["ours"]
    assert mine["Grid and base"] == ("11×11, cells row-major c = r·n + col; base (start) cell (2, 3); the base and its "
                                     "4-neighbours never hold a hazard")
    assert mine["Action set and horizon"] == ("H = 4 actions from {stay, N, S, E, W, NE, NW, SE, SW}; every sequence "
                                              "that stays on the grid is a candidate (9^4 sequences before the grid "
                                              "constraint)")
    hazards = mine["Hazard structures"]
    for part in ("clustered = 5 Gaussian blobs", "σ = 2.5 cells", "around radius 4.5 (σ = 0.5)", "gradient = distance^2;"):
        assert part in hazards, part
    assert mine["Number of hazards"].endswith(": 0.1 → 12, 0.2 → 24")  # round(12.1), round(24.2) of 121 cells
    assert mine["Prior belief"] == "b₀(c) = 0.3 for every cell, b₀(base) = 0"
    assert mine["Sensor"].startswith("p_TP = 0.8, p_FP = 0.1;")
    assert mine["Malfunction"].startswith("probability 0.02 at every step")
    assert mine["Prelec β"].startswith("β = 0.7;")
    assert mine["Ties"] == ("values within 1e-12 of the maximum tie; the first path in lexicographic order of action "
                            "sequences wins (action order stay, N, S, E, W, NE, NW, SE, SW)")
    assert mine["Runs"] == "12 deployments per run; Stage 1: 2 seeds"
    assert mine["Stage 1 design"] == "2 hazard structures (clustered, frontier), density 0.1/0.2, lethality 0.7, 2 seeds"
    # Without a radius the band lies at n / 2 = 5.5; a base given at the centre is the centre.
    centred = make({"shannon": {}}, scenario={**scenario, "frontier_radius": None, "base": (5, 5)})
    again = analysis.settings_table(centred)["ours"]
    assert "around radius 5.5 (σ = 0.5)" in again["Hazard structures"]
    assert "base (start) cell (5, 5) (the centre);" in again["Grid and base"]
    # No template field is left unfilled (the only braces are the action set's).
    for text in (*mine, *analysis.settings_table(stage1)["paper"]):
        assert "{" not in text.replace("{stay, N, S, E, W, NE, NW, SE, SW}", "")


def test_settings_template_rows_are_the_table_rows():
    table = analysis.settings_table(*settings_datasets())
    assert list(table.index) == [setting for setting, _, _ in analysis.SETTINGS_TEMPLATE]


def test_settings_table_states_per_stage_what_each_stage_recorded():
    stage1, _ = settings_datasets()
    _, stage2 = settings_datasets(horizon=6, malfunction=0.1)
    stage1 = stage1.assign_attrs(analysis_parameters=json.dumps({"n_boot": 50, "confidence": 0.9,
                                                                 "max_noop_fraction": 0.25}))
    stage2 = stage2.assign_attrs(analysis_parameters=json.dumps({"n_boot": 60}))
    mine = analysis.settings_table(stage1, stage2)["ours"]
    one, two = mine["Action set and horizon"].split("; Stage 2: ")
    assert one.startswith("Stage 1: H = 5 actions") and two.startswith("H = 6 actions")
    one, two = mine["Malfunction"].split("; Stage 2: ")
    assert one.startswith("Stage 1: probability 0.05 ") and two.startswith("probability 0.1 ")
    one, two = mine["Aggregates"].split("; Stage 2: ")
    assert "90% stratified percentile-bootstrap intervals (50 resamples;" in one
    assert "95% stratified percentile-bootstrap intervals (60 resamples;" in two
    one, two = mine["Degenerate policies"].split("; Stage 2: ")
    assert "more than 25% no-op deployments" in one and "more than 50% no-op deployments" in two
    assert not mine["Sensor"].startswith("Stage 1:")  # the same for both stages: said once
    assert mine["Regimes (fig. alpha_eta_efficiency)"].startswith("suppressed = degenerate;")  # a Stage 1 analysis
    # Given here, a parameter applies to both stages.
    forced = analysis.settings_table(stage1, stage2, n_boot=7, confidence=0.8)["ours"]["Aggregates"]
    assert not forced.startswith("Stage 1:") and "80% stratified percentile-bootstrap intervals (7 resamples;" in forced


# --------------------------------------------------------------------------- missing inputs raise
def _without_parameter(dataset, name):
    params = json.loads(dataset.attrs["scenario_parameters"])
    del params[name]
    return dataset.assign_attrs(scenario_parameters=json.dumps(params))


def test_missing_deployments_raise_instead_of_a_default():
    ds = _without_parameter(degeneracy_dataset(deployments=50), "deployments")
    for call in (degenerate, frontier_frequency, analysis.pooled_points, frontier_membership):
        with pytest.raises(HazardvalError, match=r"^dataset must record the scenario parameter\(s\) deployments"):
            call(ds)
    with pytest.raises(HazardvalError, match="deployments"):
        analysis.dataset_summary({"x": ds})
    bare = degeneracy_dataset().assign_attrs(scenario_parameters=None)
    del bare.attrs["scenario_parameters"]
    with pytest.raises(HazardvalError, match=r"^dataset must record its scenario parameters \(attrs"):
        degenerate(bare)


def test_settings_need_every_scenario_parameter():
    stage1, _ = settings_datasets()
    with pytest.raises(HazardvalError, match=r"scenario parameter\(s\) horizon"):
        analysis.settings_table(_without_parameter(stage1, "horizon"))
    extra = stage1.assign_attrs(scenario_parameters=json.dumps({**json.loads(stage1.attrs["scenario_parameters"]),
                                                                "speed": 2}))
    with pytest.raises(HazardvalError, match="got speed$"):
        analysis.settings_table(extra)


def test_pooled_points_need_the_stage():
    ds = pooled_dataset()
    del ds.attrs["stage"]
    with pytest.raises(HazardvalError, match=r"^dataset must record its stage"):
        analysis.pooled_points(ds)
    # A stage the paper does not report has no paper rows (not an error).
    assert not analysis.pooled_points(pooled_dataset().assign_attrs(stage="custom"))["paper"].any()


def test_settings_follow_the_scenario_readings():
    # Every reading away from its default (chance_risk='total' needs malfunction_per='step': a second sweep).
    readings = dict(protected="base", self_avoiding=True, hazard_count="bernoulli", hazard_strikes="every_visit",
                    malfunction_per="cell", start_in_path=True, failure_observed=True, restart="base",
                    chance_comparison="<", infeasible="skip", allow_stay=False, prior="density")
    mine = analysis.settings_table(make({"shannon": {}}, scenario=readings))["ours"]
    assert mine["Grid and base"].endswith("(7, 7) (the centre); only the base never holds a hazard")
    assert mine["Action set and horizon"] == (
        "H = 5 actions from {N, S, E, W}; every sequence that stays on the grid and never moves back into a cell it "
        "visited (its start included) is a candidate (4^5 sequences before the grid constraint)")
    assert mine["Ties"].endswith("(action order N, S, E, W)")
    assert "each admissible cell a hazard independently" in mine["Hazard structures"]
    assert mine["Number of hazards"].startswith("round(density·n²) hazard cells expected")
    assert mine["Prior belief"] == "b₀(c) = the scenario's hazard density (0.1) for every cell, b₀(base) = 0"
    assert mine["Lethality"].endswith("a hazard strikes with probability l(c) at every step the robot is in the cell, "
                                      "stays included")
    assert mine["Malfunction"].startswith("probability 0.05 at the steps of a path that enter a new cell only;")
    assert mine["Revisits and the start cell"].endswith("the path's start cell is included (observed again, in the "
                                                        "risk, and the robot can be struck where it stands)")
    assert mine["Failure"].startswith("the cell where the robot fails still yields its observation;")
    assert mine["Failure"].endswith("after a completed path the next deployment starts from the base too")
    assert mine["Chance constraint infeasible"].startswith(
        "paths with R_fail ≥ δ score −∞; when no path is feasible the deployment is skipped (no step, no draw): a no-op")
    assert "(1 − malfunction)^(entered cells)" in mine["Metrics"]
    total = analysis.settings_table(make({"shannon": {}}, scenario=dict(chance_risk="total")))["ours"]
    assert total["Chance constraint infeasible"].startswith(
        "paths with total risk 1 − (1 − R_fail)(1 − malfunction)^H > δ score −∞; when no path is feasible the robot "
        "stays put for H steps (still facing malfunction): a no-op")


def test_every_reading_has_its_prose():
    from hazardval.analysis import report
    from hazardval.model.scenario import READINGS

    assert set(report.READING_PHRASES) | set(report.READINGS_IN_ACTIONS) == set(READINGS)
    for name, phrases in report.READING_PHRASES.items():
        assert set(phrases) == set(READINGS[name][1]), name


def test_settings_of_a_dataset_written_before_the_readings():
    # Such datasets ran every reading at its default: the same prose as a dataset recording the defaults.
    stage1, stage2 = settings_datasets()
    from hazardval.model.scenario import READINGS

    old = [stage1, stage2]
    for name in READINGS:
        old = [_without_parameter(ds, name) for ds in old]
    pd.testing.assert_frame_equal(analysis.settings_table(*old), analysis.settings_table(stage1, stage2))
    # An old Stage 2 beside a new Stage 1 records the same scenario.
    pd.testing.assert_frame_equal(analysis.settings_table(stage1, old[1]), analysis.settings_table(stage1, stage2))
