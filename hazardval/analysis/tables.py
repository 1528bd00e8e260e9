"""Analysis layer: aggregate tables, the paper comparison, degeneracy and the frontier.

Functions take the sweep datasets of :mod:`hazardval.experiments` and return pandas or
xarray objects; notebooks and the CLI call them.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import xarray as xr

from ..errors import HazardvalError
from ..model.validation import check_int, check_real
from ..experiments.schema import METHOD_DIM, SCENARIO_DIMS, scenario_parameters
from ..model.objectives import method, parse_method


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

#: Per stage: its display name, the paper's table and that table's short name.
STAGE_NAMES = {"stage1": ("Stage 1", "Table 2", "S1"), "stage2": ("Stage 2", "Table 3", "S2")}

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
    available = list(dataset[METHOD_DIM].values)
    if methods is None:
        return available
    labels = [parse_method(m).label for m in methods]
    missing = [m for m in labels if m not in available]
    if missing:
        raise HazardvalError(f"methods must be in the dataset; missing {', '.join(missing)}")
    return labels


def _n_scenarios(dataset) -> int:
    """Number of scenarios of a sweep (structures x densities x lethalities)."""
    return int(np.prod([dataset.sizes[d] for d in SCENARIO_DIMS]))


def _noop_fraction(noops, dataset):
    """No-op deployments as a fraction of the deployments of each run of ``dataset``."""
    return noops / float(scenario_parameters(dataset)["deployments"])


def _values(dataset, metric, label):
    # One method's runs as a (scenario, seed) array, scenarios in dataset order.
    data = dataset[metric].sel({METHOD_DIM: label})
    data = data.transpose(*SCENARIO_DIMS, "seed").values
    return data.reshape(-1, data.shape[-1])


def aggregate(dataset, methods=None, metrics=PAPER_COLUMNS, *, confidence=0.95, n_boot=2000, seed=0):
    """Means over all runs (scenarios x seeds) per method with bootstrap confidence intervals.

    The interval is a stratified percentile bootstrap: a sweep is a fixed design of
    scenarios (Stage 2: 36) with the same seeds in each, so every resample draws, within
    each scenario independently, as many seeds as it has, with replacement, and averages
    all the drawn runs. Differences between scenarios are part of the design, not
    sampling noise, and do not widen the interval; only the seed-to-seed variation within
    scenarios does. The same resamples (drawn from ``numpy.random.default_rng(seed)``)
    serve every method and metric, so the methods' intervals share their luck like the
    runs do (common random numbers).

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
        Bootstrap resamples (of seeds within each scenario, see above).
    seed : int, default 0
        Seed of the resampling.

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
            raise HazardvalError(f"metrics must be variables of the dataset; got {metric!r}")
    n_scenarios = _n_scenarios(dataset)
    n_seeds = dataset.sizes["seed"]
    # counts[b, s * n_seeds + k]: how often resample b drew seed k of scenario s.
    draws = np.random.default_rng(seed).integers(0, n_seeds, size=(n_boot, n_scenarios, n_seeds))
    flat = (np.arange(n_boot)[:, None, None] * n_scenarios + np.arange(n_scenarios)[None, :, None]) * n_seeds + draws
    counts = np.bincount(flat.ravel(), minlength=n_boot * n_scenarios * n_seeds).reshape(n_boot, -1).astype(float)
    columns = [(label, metric) for label in labels for metric in metrics]
    values = np.column_stack([_values(dataset, metric, label).ravel() for label, metric in columns])
    boot = (counts @ values) / (n_scenarios * n_seeds)  # (n_boot, column): resampled means
    tail = (1 - confidence) / 2
    low, high = np.quantile(boot, [tail, 1 - tail], axis=0)
    rows = {label: {} for label in labels}
    for j, (label, metric) in enumerate(columns):
        rows[label][(metric, "mean")] = values[:, j].mean()
        rows[label][(metric, "low")] = low[j]
        rows[label][(metric, "high")] = high[j]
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
        raise HazardvalError(f"stage must be one of {', '.join(PAPER_TABLES)}; got {stage!r}")
    paper = PAPER_TABLES[stage]
    available = set(dataset[METHOD_DIM].values)
    labels = [m for m in paper if m in available]
    if not labels:
        raise HazardvalError(f"dataset must contain at least one of the paper's methods: {', '.join(paper)}")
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


def _thresholds(*, min_entropy_reduction=DEGENERACY_DEFAULTS["min_entropy_reduction"],
                min_max_distance=DEGENERACY_DEFAULTS["min_max_distance"],
                max_noop_fraction=DEGENERACY_DEFAULTS["max_noop_fraction"]):
    """The checked degeneracy thresholds of :func:`degenerate` as a dict."""
    return {"min_entropy_reduction": check_real("min_entropy_reduction", min_entropy_reduction),
            "min_max_distance": check_real("min_max_distance", min_max_distance),
            "max_noop_fraction": check_real("max_noop_fraction", max_noop_fraction, low=0.0, high=1.0)}


def _frontier(dataset, options):
    """``(means, degenerate, frontier)`` per (scenario, method) of a sweep.

    ``means``: :func:`scenario_means`; ``options``: thresholds of :func:`_thresholds`;
    the two flags as in :func:`degenerate` and :func:`nondominated`.
    """
    means = scenario_means(dataset)
    bad = (
        (means["entropy_reduction"] < options["min_entropy_reduction"])
        | (means["max_distance"] < options["min_max_distance"])
        | (_noop_fraction(means["noops"], dataset) > options["max_noop_fraction"])
    )
    bad.name = "degenerate"
    dims = (*SCENARIO_DIMS, METHOD_DIM)
    gain = means["entropy_reduction"].transpose(*dims).values
    risk = means["hazard_risk"].transpose(*dims).values
    ok = ~bad.transpose(*dims).values
    # dominated[..., i, j]: method j dominates method i.
    better_or_equal = (gain[..., None, :] >= gain[..., :, None]) & (risk[..., None, :] <= risk[..., :, None])
    strictly = (gain[..., None, :] > gain[..., :, None]) | (risk[..., None, :] < risk[..., :, None])
    dominated = np.any(better_or_equal & strictly & ok[..., None, :], axis=-1)
    front = xr.DataArray(ok & ~dominated, coords=bad.transpose(*dims).coords, dims=dims, name="nondominated")
    return means, bad, front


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
    options = _thresholds(min_entropy_reduction=min_entropy_reduction, min_max_distance=min_max_distance,
                          max_noop_fraction=max_noop_fraction)
    return _frontier(dataset, options)[1]


def nondominated(dataset, **degeneracy):
    """Frontier membership per (scenario, method).

    A method is on a scenario's frontier when it is not degenerate and no other
    non-degenerate method has at least its mean entropy reduction and at most its mean
    hazard risk, with one of the two strictly better.

    Returns
    -------
    xarray.DataArray of bool, dims (structure, density, lethality, method)
    """
    return _frontier(dataset, _thresholds(**degeneracy))[2]


def frontier_frequency(dataset, *, membership=None, **degeneracy):
    """How often each method is on the filtered non-degenerate frontier, over scenarios.

    Parameters
    ----------
    dataset : xarray.Dataset
    membership : pandas.DataFrame, optional
        :func:`frontier_membership` of ``dataset``, whose frontier is reused (then pass
        the thresholds to it, not here).
    **degeneracy
        Thresholds of :func:`degenerate`.

    Returns
    -------
    pandas.DataFrame
        Index: method; columns ``count``, ``scenarios``, ``frequency``, ``degenerate``
        (scenarios where the method was filtered out), sorted by frequency.
    """
    n_scenarios = _n_scenarios(dataset)
    if membership is None:
        _, bad, front = _frontier(dataset, _thresholds(**degeneracy))
        count = front.sum(SCENARIO_DIMS).to_series()
        filtered = bad.sum(SCENARIO_DIMS).to_series()
    else:
        if degeneracy:
            raise HazardvalError("degeneracy thresholds must go to frontier_membership when membership is given")
        if len(membership) != n_scenarios * dataset.sizes[METHOD_DIM]:
            raise HazardvalError("membership must be the frontier_membership table of dataset (one row per scenario "
                             "and method)")
        by_method = membership.groupby("method", sort=False)
        labels = [str(m) for m in dataset[METHOD_DIM].values]
        count = by_method["frontier"].sum().reindex(labels)
        filtered = by_method["degenerate"].sum().reindex(labels)
    table = pd.DataFrame({
        "count": count.astype(int),
        "scenarios": n_scenarios,
        "frequency": count / n_scenarios,
        "degenerate": filtered.astype(int),
    })
    table.index.name = "method"
    return table.sort_values(["frequency", "count"], ascending=False, kind="mergesort")


# ---------------------------------------------------------------------------
# Tables of the Stage 1 / Stage 2 / reproduction-report notebooks
# ---------------------------------------------------------------------------

REGIME_DEFAULTS = {"aggressive_risk_fraction": 0.9, "conservative_risk_fraction": 0.6}
#: The analysis parameters a stage notebook records in its dataset, with their defaults.
ANALYSIS_DEFAULTS = {"n_boot": 2000, "confidence": 0.95, **DEGENERACY_DEFAULTS, **REGIME_DEFAULTS}


def recorded_analysis(dataset) -> dict:
    """The analysis parameters recorded with a sweep dataset, over :data:`ANALYSIS_DEFAULTS`.

    The stage notebooks record what they used (``run_stage(..., analysis=...)``, attribute
    ``analysis_parameters``); a dataset without the record (e.g. from ``hazardval sweep``)
    gets the defaults, and ``recorded`` says which case it is.
    """
    text = dataset.attrs.get("analysis_parameters")
    found = json.loads(text) if text else {}
    return {**ANALYSIS_DEFAULTS, **{k: v for k, v in found.items() if k in ANALYSIS_DEFAULTS},
            "recorded": bool(found)}


def _pick(options, names):
    return {name: options[name] for name in names}


def family(label: str) -> str:
    """The method family of a label (pure Behavioral IG, ``eta = 0``, is its own family)."""
    m = parse_method(label)
    if m.objective == "behavioral":
        return "Behavioral IG" if m.get("eta") == 0 else "Behavioral risk"
    return {"shannon": "Shannon", "risk_penalized": "Risk-penalized Shannon",
            "chance_constrained": "Chance-constrained Shannon"}.get(m.objective, m.objective)


def _degeneracy(options):
    options = dict(options)
    unknown = set(options) - set(DEGENERACY_DEFAULTS)
    if unknown:
        raise HazardvalError(f"degeneracy thresholds must be among ({', '.join(DEGENERACY_DEFAULTS)}); got {', '.join(sorted(unknown))}")
    return {**DEGENERACY_DEFAULTS, **options}


def pooled(dataset):
    """Means over all runs (every scenario and seed) as a one-scenario, one-seed dataset.

    The analysis functions (:func:`~hazardval.analysis.degenerate`,
    :func:`~hazardval.analysis.nondominated`) then apply to the pooled means.
    """
    dims = (*SCENARIO_DIMS, "seed")
    means = dataset.mean(dims, keep_attrs=True)
    return means.expand_dims(structure=["pooled"], density=[np.nan], lethality=[np.nan], seed=[0]).transpose(
        *SCENARIO_DIMS, METHOD_DIM, "seed")


def pooled_points(dataset, **degeneracy):
    """One row per method: means pooled over all runs, family, and frontier status.

    The means pool every scenario and seed of the dataset (both structures of Stage 1,
    all 36 scenarios of Stage 2). ``degenerate`` and ``frontier`` are computed on these
    pooled means (thresholds as in :func:`hazardval.analysis.degenerate`), unlike
    :func:`nondominated` and :func:`frontier_frequency`, which work per scenario on means
    over seeds. ``paper`` marks the methods of the paper's table for the dataset's stage.

    Returns
    -------
    pandas.DataFrame
        Index: method label.
    """
    options = _thresholds(**_degeneracy(degeneracy))
    data = pooled(dataset)
    table = data.isel(structure=0, density=0, lethality=0, seed=0, drop=True).to_dataframe()
    table = table[[v for v in dataset.data_vars]]
    _, bad, front = _frontier(data, options)
    table["degenerate"] = bad.values.ravel()
    table["frontier"] = front.values.ravel()
    for coord in ("objective", "alpha", "eta", "delta", "beta"):
        table[coord] = dataset[coord].values
    table["name"] = [display_name(m) for m in table.index]
    table["family"] = [family(m) for m in table.index]
    table["noop_fraction"] = _noop_fraction(table["noops"], dataset)
    table["paper"] = [m in PAPER_TABLES.get(dataset.attrs.get("stage"), {}) for m in table.index]
    table["status"] = np.where(table["degenerate"], "degenerate", np.where(table["frontier"], "on frontier", "dominated"))
    table.index.name = "method"
    return table


def _reference(points):
    for label in ("shannon", "behavioral(alpha=1,eta=0)"):
        if label in points.index:
            return points.loc[label]
    raise HazardvalError("dataset must contain the Shannon method (shannon or behavioral(alpha=1,eta=0)) as the risk reference")


def behavioral_regimes(dataset, *, aggressive_risk_fraction=REGIME_DEFAULTS["aggressive_risk_fraction"],
                       conservative_risk_fraction=REGIME_DEFAULTS["conservative_risk_fraction"], points=None,
                       **degeneracy):
    """The regime of every Behavioral setting (``beta = 1``) of a sweep.

    ``points``: the :func:`pooled_points` of ``dataset``, reused when given (then pass
    the degeneracy thresholds to it, not here).

    Rules, on means over all runs, with Shannon's mean hazard risk as the reference:

    * ``suppressed``: the setting is degenerate (:func:`hazardval.analysis.degenerate`
      on the pooled means);
    * ``aggressive``: hazard risk at least ``aggressive_risk_fraction`` of Shannon's;
    * ``conservative``: hazard risk at most ``conservative_risk_fraction`` of Shannon's;
    * ``intermediate``: the rest.

    Returns
    -------
    pandas.DataFrame
        One row per setting: ``alpha``, ``eta``, the means, ``risk_fraction``,
        ``information_per_risk`` (entropy reduction per unit hazard risk; NaN at zero
        risk), ``regime``, ``frontier``.
    """
    aggressive = float(aggressive_risk_fraction)
    conservative = float(conservative_risk_fraction)
    if not 0 < conservative < aggressive:
        raise HazardvalError(f"conservative_risk_fraction must be in (0, aggressive_risk_fraction); got {conservative!r}")
    if points is None:
        points = pooled_points(dataset, **degeneracy)
    elif degeneracy:
        raise HazardvalError("degeneracy thresholds must go to pooled_points when points are given")
    reference = _reference(points)["hazard_risk"]
    table = points[(points["objective"] == "behavioral") & (points["beta"] == 1)].copy()
    table["risk_fraction"] = table["hazard_risk"] / reference
    with np.errstate(divide="ignore", invalid="ignore"):
        table["information_per_risk"] = np.where(table["hazard_risk"] > 0,
                                                 table["entropy_reduction"] / table["hazard_risk"], np.nan)
    table["regime"] = np.select(
        [table["degenerate"], table["risk_fraction"] >= aggressive, table["risk_fraction"] <= conservative],
        ["suppressed", "aggressive", "conservative"], "intermediate")
    return table


def frontier_membership(dataset, **degeneracy):
    """Frontier membership per (scenario, method), long format, for the Stage 2 charts.

    Returns
    -------
    pandas.DataFrame
        Columns ``method``, ``name``, ``family``, ``structure``, ``density``,
        ``lethality``, ``frontier`` and ``degenerate`` (0/1), ``entropy_reduction`` and
        ``hazard_risk`` (means over seeds).
    """
    means, bad, front = _frontier(dataset, _thresholds(**_degeneracy(degeneracy)))
    front = front.to_dataframe()["nondominated"]
    bad = bad.to_dataframe()["degenerate"]
    means = means[["entropy_reduction", "hazard_risk"]].to_dataframe()
    table = pd.DataFrame({"frontier": front.astype(int), "degenerate": bad.astype(int)}).join(means).reset_index()
    table = table.rename(columns={METHOD_DIM: "method"})
    table["name"] = [display_name(m) for m in table["method"]]
    table["family"] = [family(m) for m in table["method"]]
    return table


def format_comparison(comparison, digits=2, confidence=0.95):
    """Display form of :func:`hazardval.analysis.compare_with_paper`, one row per (method, metric).

    Returns
    -------
    pandas.DataFrame
        Index ``(Method, Metric)`` with the paper's names and column titles; columns
        ``ours`` (mean), ``95% CI``, ``paper`` and ``Δ = ours - paper``, as strings.
    """
    rows, index = [], []
    for label in comparison.index:
        for metric in PAPER_COLUMNS:
            part = comparison.loc[label, metric]
            index.append((display_name(label), COLUMN_TITLES[metric]))
            rows.append({
                "ours": f"{part['ours']:.{digits}f}",
                f"{confidence:.0%} CI": f"[{part['low']:.{digits}f}, {part['high']:.{digits}f}]",
                "paper": f"{part['paper']:.{digits}f}",
                "Δ = ours − paper": f"{part['delta']:+.{digits}f}",
            })
    return pd.DataFrame(rows, index=pd.MultiIndex.from_tuples(index, names=["Method", "Metric"]))


CLAIM_DEFAULTS = {
    "high_information_fraction": 0.95,
    "high_risk_quantile": 0.75,
    "min_risk_reduction": 0.10,
    "max_information_loss": 0.10,
    "repeated_frequency": 0.5,
    "nearby_fraction": 0.05,
    "lower_risk_fraction": 0.8,
}


def _paper_row(stage, label):
    return dict(zip(PAPER_COLUMNS, PAPER_TABLES[stage][label]))


def _paper_beats_shannon(stage):
    # The paper's rows with at least Shannon's entropy reduction and fewer losses.
    table = STAGE_NAMES[stage][1]
    ref = _paper_row(stage, "shannon")
    rows = [m for m in PAPER_TABLES[stage] if m != "shannon"
            and _paper_row(stage, m)["entropy_reduction"] >= ref["entropy_reduction"]
            and _paper_row(stage, m)["losses"] < ref["losses"]]
    if not rows:
        return f"no other row of {table} reaches Shannon's {ref['entropy_reduction']:.2f} nats with fewer losses"
    return f"{table}: " + ", ".join(f"{display_name(m)} {_paper_row(stage, m)['entropy_reduction']:.2f} nats" for m in rows)


def _paper_twins(stage):
    # The paper's rows of Beh. risk (alpha=1, eta=2) and risk-penalized Shannon (eta=2), side by side.
    table = STAGE_NAMES[stage][1]
    a, b = _paper_row(stage, "behavioral(alpha=1,eta=2)"), _paper_row(stage, "risk_penalized(eta=2)")
    same = all(a[c] == b[c] for c in PAPER_COLUMNS)
    return (f"{table}: {a['entropy_reduction']:.2f} vs {b['entropy_reduction']:.2f} nats, {a['hazard_risk']:.2f} vs "
            f"{b['hazard_risk']:.2f} hazard risk ({'identical' if same else 'not identical'})")


def _verdict(ok):
    return "holds" if bool(ok) else "does not hold"


def _same_runs(dataset, a, b):
    if a not in dataset[METHOD_DIM].values or b not in dataset[METHOD_DIM].values:
        return None
    return all(np.array_equal(dataset[v].sel({METHOD_DIM: a}).values, dataset[v].sel({METHOD_DIM: b}).values)
               for v in dataset.data_vars)


def paper_claims(stage1, stage2, *, degeneracy=None, regimes=None, **thresholds):
    """Test the paper's qualitative claims (sec. 4, 6.2, 7) on our sweeps.

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The Stage 1 and Stage 2 sweeps (any seeds).
    degeneracy : dict, optional
        Thresholds of :func:`hazardval.analysis.degenerate` for both stages (default: the
        thresholds each stage recorded, see :func:`recorded_analysis`).
    regimes : dict, optional
        Fractions of :func:`behavioral_regimes` (default: what Stage 1 recorded).
    **thresholds
        The numeric criteria (:data:`CLAIM_DEFAULTS`).

    Returns
    -------
    pandas.DataFrame
        One row per claim: ``claim``, ``where`` (in the paper), ``criterion``, ``ours``
        (our numbers), ``paper`` (the paper's numbers where it reports them) and
        ``verdict`` (``holds`` / ``does not hold``).
    """
    unknown = set(thresholds) - set(CLAIM_DEFAULTS)
    if unknown:
        raise HazardvalError(f"claim thresholds must be among ({', '.join(CLAIM_DEFAULTS)}); got {', '.join(sorted(unknown))}")
    t = {**CLAIM_DEFAULTS, **thresholds}
    deg1, deg2 = (_degeneracy(degeneracy if degeneracy is not None
                              else _pick(recorded_analysis(ds), DEGENERACY_DEFAULTS)) for ds in (stage1, stage2))
    if regimes is None:
        regimes = _pick(recorded_analysis(stage1), REGIME_DEFAULTS)
    for stage, ds in (("stage1", stage1), ("stage2", stage2)):
        missing = [m for m in PAPER_TABLES[stage] if m not in ds[METHOD_DIM].values]
        if missing:
            raise HazardvalError(f"paper_claims needs the methods of the paper's {stage} table; {stage} lacks {', '.join(missing)}")
    p1 = pooled_points(stage1, **deg1)
    p2 = pooled_points(stage2, **deg2)
    reg = behavioral_regimes(stage1, **{**REGIME_DEFAULTS, **(regimes or {})}, points=p1)
    rows = []

    def add(claim, where, criterion, ours, paper, ok):
        rows.append({"claim": claim, "where": where, "criterion": criterion, "ours": ours, "paper": paper,
                     "verdict": _verdict(ok)})

    # 1. Shannon occupies the high-information / high-risk region (Stage 1).
    ok1 = p1[~p1["degenerate"]]
    s = _reference(p1)
    top_info = ok1["entropy_reduction"].max()
    risk_q = ok1["hazard_risk"].quantile(t["high_risk_quantile"])
    paper = _paper_row("stage1", "shannon")
    add("Shannon occupies the high-information/high-risk region", "sec. 7.1, fig. stage1_pareto",
        f"Stage 1: Shannon's entropy reduction ≥ {t['high_information_fraction']:.0%} of the largest non-degenerate "
        f"method's, and its hazard risk ≥ the {t['high_risk_quantile']:.0%} quantile of the non-degenerate methods'",
        f"entropy {s.entropy_reduction:.2f} vs max {top_info:.2f} ({s.entropy_reduction / top_info:.1%}); "
        f"hazard risk {s.hazard_risk:.2f} vs quantile {risk_q:.2f}",
        f"entropy {paper['entropy_reduction']:.2f}, hazard risk {paper['hazard_risk']:.2f}: "
        + ("the highest of Table 2's rows" if all(
            paper[c] >= _paper_row("stage1", m)[c] for m in PAPER_TABLES["stage1"] for c in ("entropy_reduction", "hazard_risk"))
           else "not the highest of Table 2's rows in both"),
        s.entropy_reduction >= t["high_information_fraction"] * top_info and s.hazard_risk >= risk_q)

    # 2. A linear risk penalty reduces hazard exposure with modest loss in entropy reduction.
    rp = p1.loc["risk_penalized(eta=2)"]
    cut, loss = 1 - rp.hazard_risk / s.hazard_risk, 1 - rp.entropy_reduction / s.entropy_reduction
    pp = _paper_row("stage1", "risk_penalized(eta=2)")
    pcut, ploss = 1 - pp["hazard_risk"] / paper["hazard_risk"], 1 - pp["entropy_reduction"] / paper["entropy_reduction"]
    add("A linear risk penalty reduces hazard exposure with modest loss in entropy reduction", "sec. 7.1, Table 2",
        f"Stage 1, risk-penalized Shannon (η=2) vs Shannon: hazard risk lower by ≥ {t['min_risk_reduction']:.0%} "
        f"and entropy reduction lower by ≤ {t['max_information_loss']:.0%}",
        f"hazard risk {rp.hazard_risk:.2f} vs {s.hazard_risk:.2f} ({-cut:+.1%}); entropy {rp.entropy_reduction:.2f} vs "
        f"{s.entropy_reduction:.2f} ({-loss:+.1%})",
        f"hazard risk {-pcut:+.1%}, entropy {-ploss:+.1%}",
        cut >= t["min_risk_reduction"] and loss <= t["max_information_loss"])

    # 3. Behavioral valuation adds nonlinear intermediate and conservative regimes along the frontier.
    nonlinear = reg[(reg["alpha"] != 1) & (reg["eta"] > 0)]
    inter = nonlinear[nonlinear["regime"] == "intermediate"]
    cons = nonlinear[nonlinear["regime"] == "conservative"]
    on_front = nonlinear[nonlinear["frontier"] & nonlinear["regime"].isin(["intermediate", "conservative"])]
    add("Behavioral valuation adds (nonlinear) intermediate and conservative regimes along the frontier",
        "sec. 7.1, figs. stage1_pareto and alpha_eta_efficiency",
        "Stage 1: the regime rules label ≥ 1 Behavioral setting with α ≠ 1, η > 0 intermediate and ≥ 1 conservative, "
        "and ≥ 1 of them is on the pooled non-degenerate frontier",
        f"{len(inter)} intermediate, {len(cons)} conservative; on the frontier: "
        + (", ".join(on_front["name"]) or "none"),
        "regimes shown in fig. alpha_eta_efficiency (no numbers given)",
        len(inter) > 0 and len(cons) > 0 and len(on_front) > 0)

    # 4. ... operating points a single linear penalty does not reach.
    linear = p1[(p1["objective"] == "risk_penalized") & ~p1["degenerate"]]
    beh_front = p1[(p1["objective"] == "behavioral") & (p1["alpha"] != 1) & (p1["eta"] > 0) & p1["frontier"]]
    lowest_linear = linear["hazard_risk"].min() if len(linear) else math.inf
    below = beh_front[beh_front["hazard_risk"] < lowest_linear]
    add("Behavioral valuation exposes conservative operating points a single linear risk penalty may not capture",
        "sec. 7.1 (after Table 2)",
        "Stage 1: ≥ 1 Behavioral setting (α ≠ 1) on the pooled frontier has a lower hazard risk than every "
        "non-degenerate risk-penalized Shannon setting of the sweep",
        f"lowest non-degenerate risk-penalized hazard risk {lowest_linear:.2f}; below it on the frontier: "
        + (", ".join(f"{n} ({r:.2f})" for n, r in zip(below["name"], below["hazard_risk"])) or "none"),
        f"Beh. risk (α=0.8, η=2) {_paper_row('stage1', 'behavioral(alpha=0.8,eta=2)')['hazard_risk']:.2f} vs "
        f"risk-pen. (η=2) {pp['hazard_risk']:.2f} (the only risk-penalized row reported)",
        len(below) > 0)

    # 5. Risk-aware objectives reduce hazard losses (Tables 2 and 3 rows).
    parts, ok = [], True
    for stage, points in (("stage1", p1), ("stage2", p2)):
        ref = _reference(points)["hazard_losses"]
        for label in PAPER_TABLES[stage]:
            if label == "shannon" or label not in points.index:
                continue
            value = points.loc[label, "hazard_losses"]
            ok &= value < ref
        rows_ = [f"{display_name(m)} {points.loc[m, 'hazard_losses']:.2f}" for m in PAPER_TABLES[stage] if m in points.index]
        parts.append(f"{STAGE_NAMES[stage][0]}: " + "; ".join(rows_))
    paper_text = "; ".join(
        f"{STAGE_NAMES[st][2]} " + ", ".join(f"{_paper_row(st, m)['hazard_losses']:.2f}" for m in PAPER_TABLES[st])
        for st in ("stage1", "stage2"))
    add("Risk-aware objectives reduce hazard losses", "abstract, sec. 7.1, Tables 2-3",
        "Stages 1 and 2: every risk-aware method of the paper's tables has lower mean hazard losses than Shannon",
        " | ".join(parts), paper_text + " (Shannon first)", ok)

    # 6. Risk awareness preserves realized information by avoiding premature failure.
    aware = ok1[ok1["objective"].isin(["risk_penalized", "chance_constrained"])
                | ((ok1["objective"] == "behavioral") & (ok1["eta"] > 0))]
    better = aware[(aware["entropy_reduction"] >= s.entropy_reduction) & (aware["losses"] < s.losses)]
    best = better.sort_values("entropy_reduction", ascending=False).head(3)
    add("Risk awareness can preserve realized information gain by avoiding premature failure",
        "abstract, sec. 7.1, conclusion",
        "Stage 1: ≥ 1 non-degenerate risk-aware method has at least Shannon's entropy reduction with fewer losses",
        f"{len(better)} methods; e.g. " + (", ".join(f"{n} ({e:.2f} nats, {l:.2f} losses)" for n, e, l in
                                               zip(best["name"], best["entropy_reduction"], best["losses"])) or "none")
        + f"; Shannon {s.entropy_reduction:.2f} nats, {s.losses:.2f} losses",
        _paper_beats_shannon("stage1"), len(better) > 0)

    # 7. Beh(alpha=1, eta) equals risk-penalized Shannon(eta), bit for bit here.
    pairs, ok = [], True
    for ds in (stage1, stage2):
        for label in ds[METHOD_DIM].values:
            label = str(label)
            if not label.startswith("risk_penalized("):
                continue
            eta = float(ds["eta"].sel({METHOD_DIM: label}))
            twin = method("behavioral", alpha=1, eta=eta).label
            same = _same_runs(ds, twin, label)
            if same is not None:
                pairs.append(f"η={eta:g}")
                ok &= same
        same = _same_runs(ds, "behavioral(alpha=1,eta=0)", "shannon")
        if same is not None:
            pairs.append("η=0 vs Shannon")
            ok &= same
    add("Beh. risk (α=1, η) equals risk-penalized Shannon (η); Beh. IG (α=1) equals Shannon", "sec. 4.3 special cases",
        "every metric of every run identical (bit for bit) for every such pair in both sweeps",
        f"{len(pairs)} pairs compared ({', '.join(dict.fromkeys(pairs))})",
        "; ".join(_paper_twins(st) for st in ("stage1", "stage2")),
        ok and len(pairs) > 0)

    # 8. Tight risk-aware baselines can avoid exploration altogether (degenerate policies exist).
    tight = p1[p1["degenerate"] & p1["objective"].isin(["risk_penalized", "chance_constrained"])]
    add("Tight risk-aware baselines can avoid exploration altogether (degenerate policies)", "sec. 6.2",
        "Stage 1: ≥ 1 risk-penalized or chance-constrained setting is degenerate",
        ", ".join(tight["name"]) or "none", "not quantified", len(tight) > 0)

    # 9. Behavioral settings repeatedly appear on the Stage 2 frontier.
    freq = frontier_frequency(stage2, **deg2)
    labels = list(freq.index)
    beh = freq[[family(m) == "Behavioral risk" and float(stage2["alpha"].sel({METHOD_DIM: m})) != 1 for m in labels]]
    repeated = beh[beh["frequency"] >= t["repeated_frequency"]]
    add("Risk-augmented Behavioral settings repeatedly appear on the Stage 2 frontier",
        "sec. 7.2, fig. stage2_nondominated",
        f"Stage 2: ≥ 1 Behavioral setting with α ≠ 1, η > 0 is on the frontier in ≥ {t['repeated_frequency']:.0%} of the scenarios",
        f"{len(repeated)} settings; " + ", ".join(f"{display_name(m)} {f:.0%}" for m, f in repeated["frequency"].head(5).items()),
        "shown in fig. stage2_nondominated (no numbers given)", len(repeated) > 0)

    # 10. Risk-penalized Shannon remains a strong baseline.
    rpf = freq[[m.startswith("risk_penalized(") for m in labels]]
    top = rpf["frequency"].max() if len(rpf) else 0.0
    add("Risk-penalized Shannon remains a strong baseline", "sec. 7.2, fig. stage2_nondominated",
        f"Stage 2: some risk-penalized Shannon setting is on the frontier in ≥ {t['repeated_frequency']:.0%} of the scenarios",
        ", ".join(f"{display_name(m)} {f:.0%}" for m, f in rpf["frequency"].items()),
        "shown in fig. stage2_nondominated (no numbers given)", top >= t["repeated_frequency"])

    # 11. Stage 2: Shannon high entropy with high hazard exposure.
    table3 = [m for m in PAPER_TABLES["stage2"] if m in p2.index]
    s2 = _reference(p2)
    top2 = p2.loc[table3, "entropy_reduction"].max()
    add("Stage 2: Shannon achieves high entropy reduction with high hazard exposure", "sec. 7.2, Table 3",
        f"Stage 2: among Table 3's methods Shannon has the largest hazard risk and ≥ {t['high_information_fraction']:.0%} "
        "of the largest entropy reduction",
        f"Shannon {s2.entropy_reduction:.2f} nats (max {top2:.2f}), hazard risk {s2.hazard_risk:.2f} (next "
        f"{p2.loc[[m for m in table3 if m != 'shannon'], 'hazard_risk'].max():.2f})",
        f"Shannon {_paper_row('stage2', 'shannon')['entropy_reduction']:.2f} nats (max "
        f"{max(_paper_row('stage2', m)['entropy_reduction'] for m in PAPER_TABLES['stage2']):.2f}), hazard risk "
        f"{_paper_row('stage2', 'shannon')['hazard_risk']:.2f} (next "
        f"{max(_paper_row('stage2', m)['hazard_risk'] for m in PAPER_TABLES['stage2'] if m != 'shannon'):.2f})",
        s2.hazard_risk >= p2.loc[table3, "hazard_risk"].max() and s2.entropy_reduction >= t["high_information_fraction"] * top2)

    # 12. Stage 2: Behavioral contributes nearby high-information points and more conservative regimes.
    a, b, r = (p2.loc[m] for m in ("behavioral(alpha=1,eta=2)", "behavioral(alpha=0.5,eta=1)", "risk_penalized(eta=2)"))
    near = abs(a.entropy_reduction / r.entropy_reduction - 1)
    lower = b.hazard_risk / r.hazard_risk
    pa, pb, pr = (_paper_row("stage2", m) for m in ("behavioral(alpha=1,eta=2)", "behavioral(alpha=0.5,eta=1)", "risk_penalized(eta=2)"))
    add("Stage 2: Behavioral valuation contributes nearby high-information points and more conservative lower-risk regimes",
        "sec. 7.2, Table 3",
        f"Stage 2: Beh. risk (α=1, η=2) entropy within {t['nearby_fraction']:.0%} of risk-pen. (η=2)'s, and "
        f"Beh. risk (α=0.5, η=1) hazard risk ≤ {t['lower_risk_fraction']:.0%} of risk-pen. (η=2)'s",
        f"{a.entropy_reduction:.2f} vs {r.entropy_reduction:.2f} nats ({near:.1%} apart); hazard risk "
        f"{b.hazard_risk:.2f} vs {r.hazard_risk:.2f} ({lower:.0%})",
        f"{pa['entropy_reduction']:.2f} vs {pr['entropy_reduction']:.2f}; {pb['hazard_risk']:.2f} vs "
        f"{pr['hazard_risk']:.2f} ({pb['hazard_risk'] / pr['hazard_risk']:.0%})",
        near <= t["nearby_fraction"] and lower <= t["lower_risk_fraction"])
    table = pd.DataFrame(rows)
    table.index = pd.RangeIndex(1, len(table) + 1, name="#")
    return table


#: The settings the paper states (Table 1 and sec. 6.2), for the ``paper`` column of
#: :func:`settings_table`; the paper names only Stage 1's two hazard structures.
PAPER_SETTINGS = {
    "grid_size": 15,
    "p_tp": 0.90,
    "p_fp": 0.05,
    "malfunction": 0.05,
    "deployments": 40,
    "beta": 1.0,
    "stage1": {"structures": 2, "structure_names": ("clustered", "frontier"), "densities": (0.10,),
               "lethalities": (0.70,), "seeds": 100},
    "stage2": {"structures": 4, "structure_names": None, "densities": (0.05, 0.10, 0.20),
               "lethalities": (0.5, 0.7, 0.9), "seeds": 50},
}


def _values_text(values, digits=2):
    """Values joined by ``/``: with ``digits`` decimals, or in ``g`` format when ``digits`` is None."""
    return "/".join(f"{float(v):g}" if digits is None else f"{v:.{digits}f}" for v in values)


def _paper_design(stage):
    p = PAPER_SETTINGS[stage]
    names = f" ({', '.join(p['structure_names'])})" if p["structure_names"] else ""
    digits = 2 if stage == "stage1" else 1  # as Table 1 prints them
    return (f"{p['structures']} hazard structures{names}, density {_values_text(p['densities'])}, lethality "
            f"{_values_text(p['lethalities'], digits)}, {p['seeds']} seeds (Table 1)")


def _our_design(dataset):
    if dataset is None:
        return "no dataset"
    structures = [str(v) for v in dataset["structure"].values]
    return (f"{len(structures)} hazard structures ({', '.join(structures)}), density "
            f"{_values_text(dataset['density'].values, None)}, lethality "
            f"{_values_text(dataset['lethality'].values, None)}, {dataset.sizes['seed']} seeds")


def _map_summary(value):
    # A scalar, or a per-cell map summarised (never printed cell by cell).
    grid = np.asarray(value, dtype=float)
    if grid.ndim == 0:
        return f"{float(grid):g}"
    return (f"a {'×'.join(map(str, grid.shape))} per-cell map (min {grid.min():.3g}, mean {grid.mean():.3g}, "
            f"max {grid.max():.3g})")


def _per_stage(texts: dict) -> str:
    """One text when every stage has the same, else ``Stage 1: ...; Stage 2: ...``."""
    values = list(texts.values())
    if all(v == values[0] for v in values):
        return values[0]
    return "; ".join(f"{title}: {text}" for title, text in texts.items())


def _stage_settings(ds, options) -> dict:
    """The ``ours`` entries that depend on one stage's recorded parameters."""
    from ..model.planner import ACTION_NAMES

    params = json.loads(ds.attrs["scenario_parameters"])
    n = int(params["grid_size"])
    base = params["base"] or [n // 2, n // 2]
    radius = params["frontier_radius"] if params["frontier_radius"] is not None else n / 2
    horizon, connectivity = int(params["horizon"]), int(params["connectivity"])
    actions = ", ".join(ACTION_NAMES[:1 + connectivity])
    counts = ", ".join(f"{d:g} → {round(d * n * n)}" for d in sorted(map(float, ds["density"].values)))
    source = "" if options["recorded"] else " (not recorded with the dataset: the defaults)"
    return {
        "Grid and base": f"{n}×{n}, cells row-major c = r·n + col; base (start) cell ({base[0]}, {base[1]})"
                         f"{' (the centre)' if list(base) == [n // 2, n // 2] else ''}; the base and its "
                         "4-neighbours never hold a hazard",
        "Action set and horizon": f"H = {horizon} actions from {{{actions}}}; every sequence that stays on the grid "
                                  f"is a candidate ({1 + connectivity}^{horizon} sequences before the grid constraint)",
        "Hazard structures": "a weight map per structure, hazards drawn without replacement from it "
                             f"(Efraimidis-Spirakis): clustered = {params['n_clusters']} Gaussian blobs (centres uniform "
                             f"over cells, σ = {params['cluster_sigma']:g} cells); frontier = Gaussian band in Manhattan "
                             f"distance from the base around radius {radius:g} (σ = {params['frontier_width']:g}); "
                             f"uniform = constant; gradient = distance^{params['gradient_power']:g}; every admissible "
                             "cell keeps a tiny positive weight so the count is exact",
        "Number of hazards": f"exactly round(density·n²) hazard cells with Python's round (half to even): {counts}",
        "Prior belief": f"b₀(c) = {_map_summary(params['prior'])} for every cell, b₀(base) = 0",
        "Sensor": f"p_TP = {params['p_tp']:g}, p_FP = {params['p_fp']:g}; one binary observation per unique cell a path "
                  "enters; exact Bayes update of the per-cell Bernoulli marginal; cells independent",
        "Malfunction": f"probability {params['malfunction']:g} at every step of a path, stay steps included; a hazard "
                       "and a malfunction at the same step are one loss counted under both causes",
        "Ties": "values within 1e-12 of the maximum tie; the first path in lexicographic order of action sequences "
                f"wins (action order {actions})",
        "Degenerate policies": f"mean entropy reduction < {options['min_entropy_reduction']:g} nats, or mean farthest "
                               f"distance < {options['min_max_distance']:g} cells, or more than "
                               f"{options['max_noop_fraction']:.0%} no-op deployments{source}; means over seeds per "
                               "scenario (Stage 2 frontier) or pooled over all runs (Stage 1 figure)",
        "Aggregates": f"means over all runs (scenarios × seeds) with {options['confidence']:.0%} stratified "
                      f"percentile-bootstrap intervals ({options['n_boot']} resamples; each resamples the seeds within "
                      f"every scenario, the same resamples for every method and metric){source}",
        "Deployments": f"{int(params['deployments'])} deployments per run",
    }


def settings_table(stage1, stage2=None, *, degeneracy=None, regimes=None, confidence=None, n_boot=None):
    """Every setting of the experiments: what the paper states, and what this implementation used.

    The ``paper`` column comes from :data:`PAPER_SETTINGS` (the paper's Table 1) and the
    paper's text only, never from the datasets; the ``ours`` column comes from each
    dataset's recorded scenario parameters, coordinates and analysis parameters (the
    bootstrap and degeneracy settings its stage notebook used, :func:`recorded_analysis`),
    so it is true of the data it describes. A setting on which the stages differ is given
    per stage.

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The Stage 1 sweep and, optionally, the Stage 2 sweep.
    degeneracy, regimes : dict, optional
        Override the recorded thresholds of :func:`degenerate` and fractions of
        :func:`behavioral_regimes` (for every stage).
    confidence, n_boot : float, int, optional
        Override the recorded level and resamples of the bootstrap intervals.

    Returns
    -------
    pandas.DataFrame
        Index ``setting``; columns ``paper`` (what the paper says) and ``ours``.
    """
    P = PAPER_SETTINGS
    datasets = [("Stage 1", stage1)] + ([("Stage 2", stage2)] if stage2 is not None else [])
    given = {**(degeneracy or {}), **(regimes or {})}
    _degeneracy(degeneracy or {})  # known threshold names only
    if confidence is not None:
        given["confidence"] = check_real("confidence", confidence, low=0.0, high=1.0, low_open=True, high_open=True)
    if n_boot is not None:
        given["n_boot"] = check_int("n_boot", n_boot, low=1)
    per_stage = {}
    for title, ds in datasets:
        options = recorded_analysis(ds)
        if given:  # stated by the caller
            options.update(given, recorded=True)
        per_stage[title] = (options, _stage_settings(ds, options))
    ours = {key: _per_stage({title: rows[key] for title, (_, rows) in per_stage.items()})
            for key in per_stage["Stage 1"][1]}
    reg = per_stage["Stage 1"][0]  # the regimes are a Stage 1 analysis
    lethalities = "; ".join(f"{title}: {_values_text(ds['lethality'].values, None)}" for title, ds in datasets)
    betas = sorted({float(b) for _, ds in datasets for b, o in zip(ds["beta"].values, ds["objective"].values)
                    if o == "behavioral"})
    seeds = "; ".join(f"{title}: {ds.sizes['seed']} seeds" for title, ds in datasets)
    extra = P["stage2"]["structures"] - P["stage1"]["structures"]
    rows = [
        ("Grid and base", f"{P['grid_size']}×{P['grid_size']} grid (Table 1); base not stated", ours["Grid and base"]),
        ("Stage 1 design", _paper_design("stage1"), _our_design(stage1)),
        ("Stage 2 design", _paper_design("stage2"), _our_design(stage2)),
        ("Action set and horizon", "finite-horizon paths over an action set; actions and H not stated",
         ours["Action set and horizon"]),
        ("Hazard structures", f"{', '.join(P['stage1']['structure_names'])} (Stage 1) and {extra} more (Stage 2); "
         "none defined", ours["Hazard structures"]),
        ("Number of hazards", "density only", ours["Number of hazards"]),
        ("Prior belief", "not stated", ours["Prior belief"]),
        ("Sensor", f"p_TP = {P['p_tp']:.2f}, p_FP = {P['p_fp']:.2f} (Table 1); observation model not stated",
         ours["Sensor"]),
        ("Lethality", f"{_values_text(P['stage1']['lethalities'])} (Stage 1), "
         f"{_values_text(P['stage2']['lethalities'], 1)} (Stage 2) (Table 1)",
         f"{lethalities}; constant over the grid; a hazard strikes with probability l(c) on the first entry of a "
         "cell in the current path"),
        ("Malfunction", f"rate {P['malfunction']:.2f} (Table 1); at which steps not stated", ours["Malfunction"]),
        ("Revisits and the start cell", "unique visited cells V(ζ)",
         "a cell entered several times in one path counts once (information, risk, observation, hazard draw); the "
         "path's start cell is excluded"),
        ("Failure", "execution stops, later cells are not observed, restart from the base",
         "the cell where the robot fails yields no observation; the next deployment starts from the base with a new "
         "robot and the belief is kept; after a completed path the next deployment starts where it ended"),
        ("Random numbers", "not stated",
         "common random numbers: the world depends on (world parameters, seed); every execution draw (malfunction, "
         "hazard, observation streams) on (scenario, seed, deployment, step) only, from a counter-based generator, so "
         "every method meets the same world and luck and results do not depend on worker count or order"),
        ("Planner", "finite-horizon dynamic-programming planner",
         "exact maximiser of J over the whole path set, computed on the distinct entered-cell sets (a cached template "
         "built by dynamic programming over partial paths) with pruning by J ≤ information and a tabulated risk "
         "penalty bound"),
        ("Ties", "not stated", ours["Ties"]),
        ("Chance constraint infeasible", "not stated",
         "paths with R_fail > δ score −∞; the all-stay path (R_fail = 0) is always feasible, so when nothing else is the "
         "robot stays put: a no-op deployment (a chosen path that enters no cell, for any objective)"),
        ("Prelec β", f"β = {P['beta']:g}",
         ("β = " + ", ".join(f"{b:g}" for b in betas) if betas else "no Behavioral method in the datasets")
         + "; at α = β = 1 the weighting is the identity exactly (special-cased), so Behavioral valuation with "
         "α = 1 reproduces the Shannon baselines bit for bit"),
        ("Degenerate policies", "near-zero entropy reduction, near-base behaviour, frequent no-ops; no thresholds",
         ours["Degenerate policies"]),
        ("Frontier", "filtered non-degenerate frontier",
         "non-degenerate methods not Pareto-dominated in (entropy reduction ↑, hazard risk ↓); Stage 1 on means "
         "pooled over all runs (all structures), Stage 2 per scenario on means over seeds"),
        ("Regimes (fig. alpha_eta_efficiency)", "aggressive, intermediate, conservative, suppressed; no rules",
         f"suppressed = degenerate; aggressive = hazard risk ≥ {reg['aggressive_risk_fraction']:.0%} of Shannon's; "
         f"conservative = ≤ {reg['conservative_risk_fraction']:.0%}; intermediate = the rest (Stage 1)"),
        ("Metrics", "entropy reduction (nats, summed, not normalised), expected hazard and total risk, losses",
         "entropy reduction = Σ_c H(b₀(c)) − H(b_final(c)); hazard risk = Σ over deployments of the chosen path's "
         "R_fail (at planning time); total risk = Σ 1 − (1 − R_fail)(1 − malfunction)^H; losses (hazard, malfunction, "
         "both counted once); no-ops; max_distance = largest Manhattan distance from the base of a cell the robot "
         "occupied and survived (0 if it never left); observations collected"),
        ("Aggregates", "mean values; no intervals reported", ours["Aggregates"]),
        ("Runs", f"{P['deployments']} deployments per run; {P['stage1']['seeds']} (Stage 1) and "
         f"{P['stage2']['seeds']} (Stage 2) seeds (Table 1)", f"{ours['Deployments']}; {seeds}"),
    ]
    return pd.DataFrame(rows, columns=["setting", "paper", "ours"]).set_index("setting")


def dataset_summary(datasets) -> pd.DataFrame:
    """Size and provenance of sweep datasets, one column per dataset.

    Parameters
    ----------
    datasets : dict
        ``{title: xarray.Dataset}``.
    """
    rows = {}
    for title, ds in datasets.items():
        a = ds.attrs
        n_scenarios = _n_scenarios(ds)
        rows[title] = {
            "runs": n_scenarios * ds.sizes[METHOD_DIM] * ds.sizes["seed"],
            "scenarios": n_scenarios,
            "methods": ds.sizes[METHOD_DIM],
            "seeds": ds.sizes["seed"],
            "deployments per run": scenario_parameters(ds)["deployments"],
            "hazardval": a.get("hazardval_version"),
            "git commit": a.get("git_commit"),
            "created": a.get("created"),
            "backend": a.get("backend"),
            "command": a.get("command"),
            "fingerprint": a.get("fingerprint"),
        }
    return pd.DataFrame(rows)


def claims_markdown(claims) -> str:
    """The claims table of :func:`paper_claims` as Markdown, one block per claim."""
    blocks = []
    for number, row in claims.iterrows():
        blocks.append(
            f"**{number}. {row['claim']}** ({row['where']}): **{row['verdict'].upper()}**\n\n"
            f"- *criterion:* {row['criterion']}\n- *ours:* {row['ours']}\n- *paper:* {row['paper']}\n")
    return "\n".join(blocks)


def settings_markdown(settings) -> str:
    """The table of :func:`settings_table` as Markdown, one item per setting."""
    return "\n".join(f"- **{name}.** *Paper:* {row['paper']}. *Ours:* {row['ours']}."
                      for name, row in settings.iterrows())
