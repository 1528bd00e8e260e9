"""The analysis layer on hand-built datasets whose answers are known."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from hazardval import analysis
from hazardval.analysis import aggregate, compare_with_paper, degenerate, frontier_frequency, nondominated

METRICS = ("entropy_reduction", "hazard_risk", "total_risk", "losses", "hazard_losses", "malfunction_losses",
           "noops", "max_distance", "observations", "planned_observations")
# Values of a healthy, non-degenerate policy.
HEALTHY = {"entropy_reduction": 5.0, "hazard_risk": 2.0, "total_risk": 3.0, "losses": 1.0, "hazard_losses": 1.0,
           "malfunction_losses": 0.0, "noops": 0.0, "max_distance": 4.0, "observations": 10.0,
           "planned_observations": 12.0}


def make(per_method, *, structures=("clustered",), seeds=2, deployments=40, stage="stage1"):
    """A sweep-shaped dataset: ``per_method[label][metric]`` is a scalar (same in every
    run) or an array of shape ``(len(structures), seeds)``; unspecified metrics are HEALTHY."""
    labels = list(per_method)
    shape = (len(structures), 1, 1, len(labels), seeds)
    data = {}
    for metric in METRICS:
        values = np.empty(shape)
        for m, label in enumerate(labels):
            values[:, 0, 0, m, :] = np.broadcast_to(per_method[label].get(metric, HEALTHY[metric]),
                                                    (len(structures), seeds))
        data[metric] = (("structure", "density", "lethality", "method", "seed"), values)
    return xr.Dataset(data, coords={"structure": list(structures), "density": [0.1], "lethality": [0.7],
                                    "method": labels, "seed": np.arange(seeds)},
                      attrs={"stage": stage, "scenario_deployments": deployments})


# --------------------------------------------------------------------------- aggregate
def test_aggregate_means_pool_scenarios_and_seeds():
    a = np.array([[1.0, 2.0, 3.0], [10.0, 20.0, 30.0]])  # 2 structures x 3 seeds
    ds = make({"shannon": {"entropy_reduction": a, "hazard_risk": 0.5},
               "risk_penalized(eta=2)": {"entropy_reduction": a * 2}}, structures=("clustered", "frontier"), seeds=3)
    table = aggregate(ds)
    assert list(table.index) == ["shannon", "risk_penalized(eta=2)"]
    assert list(table.columns.get_level_values(0).unique()) == list(analysis.PAPER_COLUMNS)
    assert table.loc["shannon", ("entropy_reduction", "mean")] == pytest.approx(66 / 6)
    assert table.loc["risk_penalized(eta=2)", ("entropy_reduction", "mean")] == pytest.approx(132 / 6)
    assert table.loc["shannon", ("hazard_risk", "mean")] == 0.5
    # Constant data: the interval collapses on the mean.
    assert table.loc["shannon", ("hazard_risk", "low")] == table.loc["shannon", ("hazard_risk", "high")] == 0.5
    for label in table.index:
        low, mean, high = (table.loc[label, ("entropy_reduction", s)] for s in ("low", "mean", "high"))
        assert 1.0 <= low < mean < high <= 60.0  # inside the range of the data
    # Only some methods and metrics, in the order asked, with canonical labels.
    part = aggregate(ds, ["risk_penalized(eta=2.0)"], metrics=["noops", "entropy_reduction"])
    assert list(part.index) == ["risk_penalized(eta=2)"]
    assert list(part.columns.get_level_values(0).unique()) == ["noops", "entropy_reduction"]


def test_aggregate_interval_contains_the_mean_and_shrinks_with_more_data():
    rng = np.random.default_rng(1)
    widths = []
    for seeds in (10, 100, 1000):
        values = rng.normal(10.0, 3.0, size=(1, seeds))
        table = aggregate(make({"shannon": {"entropy_reduction": values}}, seeds=seeds), n_boot=1000)
        low, mean, high = (table.loc["shannon", ("entropy_reduction", s)] for s in ("low", "mean", "high"))
        assert mean == pytest.approx(values.mean(), rel=1e-12)
        assert low < mean < high
        widths.append(high - low)
        # A normal-theory 95% interval for comparison: the bootstrap one is close to it.
        half = 1.96 * values.std(ddof=1) / np.sqrt(seeds)
        assert 0.6 * 2 * half < high - low < 1.4 * 2 * half
    assert widths[0] > widths[1] > widths[2]
    assert widths[0] / widths[2] > 5  # ~ sqrt(100) = 10


def test_aggregate_confidence_level_and_reproducibility():
    values = np.random.default_rng(2).exponential(2.0, size=(1, 50))
    ds = make({"shannon": {"losses": values}}, seeds=50)
    wide = aggregate(ds, metrics=["losses"], confidence=0.99)
    narrow = aggregate(ds, metrics=["losses"], confidence=0.5)
    assert wide.loc["shannon", ("losses", "low")] < narrow.loc["shannon", ("losses", "low")]
    assert wide.loc["shannon", ("losses", "high")] > narrow.loc["shannon", ("losses", "high")]
    pd.testing.assert_frame_equal(aggregate(ds, seed=3), aggregate(ds, seed=3))
    for bad in [dict(confidence=1.0), dict(confidence=0), dict(n_boot=0), dict(metrics=["nope"]),
                dict(methods=["behavioral(alpha=0.3,eta=1)"])]:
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
    assert analysis.PAPER_TABLES["stage1"]["shannon"] == PAPER_STAGE1_SHANNON
    assert analysis.PAPER_TABLES["stage1"]["behavioral(alpha=0.8,eta=2)"] == PAPER_STAGE1_BEH_08
    assert analysis.PAPER_TABLES["stage2"]["behavioral(alpha=0.5,eta=1)"] == PAPER_STAGE2_BEH_05_1
    assert len(analysis.PAPER_TABLES["stage1"]) == 5 and len(analysis.PAPER_TABLES["stage2"]) == 4


def test_compare_with_paper_deltas():
    ours = {m: float(10 + i) for i, m in enumerate(analysis.PAPER_COLUMNS)}  # 10, 11, ..., 15
    ds = make({"behavioral(alpha=0.8,eta=2)": ours, "behavioral(alpha=0.5,eta=0)": {}, "shannon": {"losses": 20.0}})
    table = compare_with_paper(ds)
    # Only the paper's methods, in the paper's order.
    assert list(table.index) == ["shannon", "behavioral(alpha=0.8,eta=2)"]
    for i, metric in enumerate(analysis.PAPER_COLUMNS):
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
    with pytest.raises(ValueError, match="paper's methods"):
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
    assert result.dims == ("structure", "density", "lethality", "method")
    assert result.dtype == bool
    return dict(zip(result["method"].values, result.values[0, 0, 0]))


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


def _front(result):
    assert result.dims == ("structure", "density", "lethality", "method")
    return {s: {m for m, on in zip(result["method"].values, result.sel(structure=s).values[0, 0]) if on}
            for s in result["structure"].values}


def test_nondominated_with_ties_and_a_degenerate_method():
    front = _front(nondominated(frontier_dataset()))
    assert front["clustered"] == {"shannon", "behavioral(alpha=1,eta=2)", "behavioral(alpha=0.8,eta=2)"}
    assert front["frontier"] == {"risk_penalized(eta=2)", "behavioral(alpha=1,eta=2)"}


def test_nondominated_counts_the_degenerate_method_when_thresholds_allow_it():
    front = _front(nondominated(frontier_dataset(), max_noop_fraction=1.0))
    assert front == {"clustered": {"chance_constrained(delta=0.1)"}, "frontier": {"chance_constrained(delta=0.1)"}}


def test_nondominated_single_method_and_strictness():
    # Better in one objective and equal in the other dominates; equal in both does not.
    ds = make({"shannon": {"entropy_reduction": 5.0, "hazard_risk": 2.0},
               "risk_penalized(eta=1)": {"entropy_reduction": 5.0, "hazard_risk": 1.999},
               "risk_penalized(eta=2)": {"entropy_reduction": 5.0, "hazard_risk": 1.999}})
    assert _front(nondominated(ds)) == {"clustered": {"risk_penalized(eta=1)", "risk_penalized(eta=2)"}}
    assert _front(nondominated(make({"shannon": {}}))) == {"clustered": {"shannon"}}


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
