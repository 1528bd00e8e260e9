"""Analysis layer: aggregate tables, the paper comparison, degeneracy and the frontier.

Functions take the sweep datasets of :mod:`hazardval.experiments` and return pandas or
xarray objects; notebooks and the CLI call them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from ._validation import check_int, check_real
from .objectives import parse_method

SCENARIO_DIMS = ("structure", "density", "lethality")

# The paper's column order (Tables 2 and 3).
PAPER_COLUMNS = ("entropy_reduction", "hazard_risk", "total_risk", "losses", "hazard_losses", "malfunction_losses")
COLUMN_TITLES = {
    "entropy_reduction": "Entropy",
    "hazard_risk": "Hazard risk",
    "total_risk": "Total risk",
    "losses": "Losses",
    "hazard_losses": "Hazard loss",
    "malfunction_losses": "Malf. loss",
}

# The paper's reported numbers (Tables 2 and 3), in PAPER_COLUMNS order.
PAPER_TABLES = {
    "stage1": {
        "shannon": (41.72, 30.96, 33.00, 21.21, 14.62, 7.36),
        "risk_penalized(eta=2)": (38.90, 21.10, 25.37, 16.22, 8.00, 8.55),
        "behavioral(alpha=1,eta=2)": (38.89, 21.19, 25.44, 16.11, 7.97, 8.53),
        "behavioral(alpha=0.8,eta=2)": (18.46, 9.49, 16.39, 11.81, 3.15, 8.79),
        "chance_constrained(delta=0.35)": (8.18, 5.20, 13.07, 9.96, 1.27, 8.76),
    },
    "stage2": {
        "shannon": (44.15, 30.62, 32.74, 19.94, 12.87, 7.72),
        "risk_penalized(eta=2)": (41.66, 21.68, 25.82, 15.20, 7.20, 8.32),
        "behavioral(alpha=1,eta=2)": (42.10, 21.79, 25.91, 14.80, 7.25, 7.92),
        "behavioral(alpha=0.5,eta=1)": (31.81, 16.22, 21.60, 13.39, 4.83, 8.81),
    },
}

# Degeneracy thresholds (paper sec. 6.2 names the criteria, not the numbers).
DEGENERACY_DEFAULTS = {"min_entropy_reduction": 1.0, "min_max_distance": 2.0, "max_noop_fraction": 0.5}


def display_name(label: str) -> str:
    """The paper's name of a method, e.g. ``Beh. risk (α=0.8, η=2)``."""
    m = parse_method(label)
    if m.objective == "shannon":
        return "Shannon"
    if m.objective == "risk_penalized":
        return f"Risk-pen. Shannon (η={m.get('eta'):g})"
    if m.objective == "chance_constrained":
        return f"Chance Shannon (δ={m.get('delta'):g})"
    if m.objective == "behavioral":
        if m.get("eta") == 0:
            return f"Beh. IG (α={m.get('alpha'):g})"
        extra = "" if m.get("beta") == 1 else f", β={m.get('beta'):g}"
        return f"Beh. risk (α={m.get('alpha'):g}, η={m.get('eta'):g}{extra})"
    return m.label


def _methods(dataset, methods):
    available = list(dataset["method"].values)
    if methods is None:
        return available
    labels = [parse_method(m).label for m in methods]
    missing = [m for m in labels if m not in available]
    if missing:
        raise ValueError(f"methods must be in the dataset; missing {', '.join(missing)}")
    return labels


def _runs(dataset, metric, label):
    # Every run of a method, pooled over scenarios and seeds.
    return dataset[metric].sel({"method": label}).values.ravel()  # sel(method=...) would set the fill method


def aggregate(dataset, methods=None, metrics=PAPER_COLUMNS, *, confidence=0.95, n_boot=2000, seed=0):
    """Means over all runs (scenarios x seeds) per method with bootstrap confidence intervals.

    Parameters
    ----------
    dataset : xarray.Dataset
        A sweep dataset.
    methods : list of str, optional
        Method labels (default: all, in dataset order).
    metrics : sequence of str
        Columns, in order (default: the paper's).
    confidence : float, default 0.95
        Level of the percentile bootstrap interval.
    n_boot : int, default 2000
        Bootstrap resamples (of runs, with replacement; the same resamples for every
        method and metric, drawn from ``numpy.random.default_rng(seed)``).

    Returns
    -------
    pandas.DataFrame
        Index: method labels; columns: ``(metric, 'mean' | 'low' | 'high')``.
    """
    confidence = check_real("confidence", confidence, low=0.0, high=1.0, low_open=True, high_open=True)
    n_boot = check_int("n_boot", n_boot, low=1)
    labels = _methods(dataset, methods)
    metrics = list(metrics)
    for metric in metrics:
        if metric not in dataset:
            raise ValueError(f"metrics must be variables of the dataset; got {metric!r}")
    n_runs = _runs(dataset, metrics[0], labels[0]).size
    resample = np.random.default_rng(seed).integers(0, n_runs, size=(n_boot, n_runs))
    tail = (1 - confidence) / 2
    rows = {}
    for label in labels:
        row = {}
        for metric in metrics:
            runs = _runs(dataset, metric, label)
            means = runs[resample].mean(axis=1)
            row[(metric, "mean")] = runs.mean()
            row[(metric, "low")] = np.quantile(means, tail)
            row[(metric, "high")] = np.quantile(means, 1 - tail)
        rows[label] = row
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.columns = pd.MultiIndex.from_tuples(table.columns, names=["metric", "statistic"])
    table.index.name = "method"
    return table


def format_table(table, digits=2):
    """A display table: one ``mean [low, high]`` string per metric, paper column titles."""
    out = pd.DataFrame(index=[display_name(m) for m in table.index])
    for metric in table.columns.get_level_values(0).unique():
        cols = table[metric]
        out[COLUMN_TITLES.get(metric, metric)] = [
            f"{m:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]" for m, lo, hi in zip(cols["mean"], cols["low"], cols["high"])
        ]
    out.index.name = "Method"
    return out


def compare_with_paper(dataset, stage=None, **aggregate_options):
    """Our means beside the paper's Table 2 (stage1) or Table 3 (stage2), with deltas.

    Returns a DataFrame indexed by method label with columns ``(metric, 'ours' |
    'paper' | 'delta' | 'low' | 'high')``; ``delta = ours - paper``.
    """
    stage = stage or dataset.attrs.get("stage")
    if stage not in PAPER_TABLES:
        raise ValueError(f"stage must be one of {', '.join(PAPER_TABLES)}; got {stage!r}")
    paper = PAPER_TABLES[stage]
    available = set(dataset["method"].values)
    labels = [m for m in paper if m in available]
    if not labels:
        raise ValueError(f"dataset must contain at least one of the paper's methods: {', '.join(paper)}")
    ours = aggregate(dataset, labels, **aggregate_options)
    rows = {}
    for label in labels:
        row = {}
        for i, metric in enumerate(PAPER_COLUMNS):
            row[(metric, "ours")] = ours.loc[label, (metric, "mean")]
            row[(metric, "low")] = ours.loc[label, (metric, "low")]
            row[(metric, "high")] = ours.loc[label, (metric, "high")]
            row[(metric, "paper")] = paper[label][i]
            row[(metric, "delta")] = row[(metric, "ours")] - paper[label][i]
        rows[label] = row
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.columns = pd.MultiIndex.from_tuples(table.columns, names=["metric", "value"])
    table.index.name = "method"
    return table


def scenario_means(dataset):
    """Means over seeds: one value per (scenario, method)."""
    return dataset.mean("seed", keep_attrs=True)


def degenerate(dataset, *, min_entropy_reduction=DEGENERACY_DEFAULTS["min_entropy_reduction"],
               min_max_distance=DEGENERACY_DEFAULTS["min_max_distance"],
               max_noop_fraction=DEGENERACY_DEFAULTS["max_noop_fraction"]):
    """Degenerate policies per (scenario, method), from means over seeds (paper sec. 6.2).

    A policy is degenerate when its mean entropy reduction is below
    ``min_entropy_reduction`` nats (near-zero exploration), its mean farthest distance
    from the base is below ``min_max_distance`` cells (near-base behaviour), or more than
    ``max_noop_fraction`` of its deployments are no-ops.

    Returns
    -------
    xarray.DataArray of bool, dims (structure, density, lethality, method)
    """
    min_entropy_reduction = check_real("min_entropy_reduction", min_entropy_reduction)
    min_max_distance = check_real("min_max_distance", min_max_distance)
    max_noop_fraction = check_real("max_noop_fraction", max_noop_fraction, low=0.0, high=1.0)
    means = scenario_means(dataset)
    deployments = float(dataset.attrs.get("scenario_deployments", 40))
    flag = (
        (means["entropy_reduction"] < min_entropy_reduction)
        | (means["max_distance"] < min_max_distance)
        | (means["noops"] / deployments > max_noop_fraction)
    )
    flag.name = "degenerate"
    return flag


def nondominated(dataset, **degeneracy):
    """Frontier membership per (scenario, method).

    A method is on a scenario's frontier when it is not degenerate and no other
    non-degenerate method has at least its mean entropy reduction and at most its mean
    hazard risk, with one of the two strictly better.

    Returns
    -------
    xarray.DataArray of bool, dims (structure, density, lethality, method)
    """
    means = scenario_means(dataset)
    bad = degenerate(dataset, **degeneracy)
    gain = means["entropy_reduction"].transpose(*SCENARIO_DIMS, "method").values
    risk = means["hazard_risk"].transpose(*SCENARIO_DIMS, "method").values
    ok = ~bad.transpose(*SCENARIO_DIMS, "method").values
    # dominated[..., i, j]: method j dominates method i.
    better_or_equal = (gain[..., None, :] >= gain[..., :, None]) & (risk[..., None, :] <= risk[..., :, None])
    strictly = (gain[..., None, :] > gain[..., :, None]) | (risk[..., None, :] < risk[..., :, None])
    dominated = np.any(better_or_equal & strictly & ok[..., None, :], axis=-1)
    front = xr.DataArray(ok & ~dominated, coords=bad.transpose(*SCENARIO_DIMS, "method").coords,
                         dims=(*SCENARIO_DIMS, "method"), name="nondominated")
    return front


def frontier_frequency(dataset, **degeneracy):
    """How often each method is on the filtered non-degenerate frontier, over scenarios.

    Returns
    -------
    pandas.DataFrame
        Index: method; columns ``count``, ``scenarios``, ``frequency``, ``degenerate``
        (scenarios where the method was filtered out), sorted by frequency.
    """
    front = nondominated(dataset, **degeneracy)
    bad = degenerate(dataset, **degeneracy)
    n_scenarios = int(np.prod([front.sizes[d] for d in SCENARIO_DIMS]))
    count = front.sum(SCENARIO_DIMS).to_series()
    table = pd.DataFrame({
        "count": count.astype(int),
        "scenarios": n_scenarios,
        "frequency": count / n_scenarios,
        "degenerate": bad.sum(SCENARIO_DIMS).to_series().astype(int),
    })
    table.index.name = "method"
    return table.sort_values(["frequency", "count"], ascending=False, kind="mergesort")
