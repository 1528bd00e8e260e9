"""Degenerate policies, the filtered non-degenerate Pareto frontier and the Behavioral regimes.

Per scenario on means over seeds (the Stage 2 view: :func:`degenerate`,
:func:`frontier_frequency`, :func:`frontier_membership`) or on
means pooled over all runs (the Stage 1 view: :func:`pooled_points`,
:func:`behavioral_regimes`). Paper sec. 6.2 names the degeneracy criteria, not their
thresholds: those are :data:`DEGENERACY_DEFAULTS`, parameters everywhere.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from ..errors import InputError
from ..experiments.schema import OBJECTIVE_DIM, SCENARIO_DIMS
from ..model.objectives import parse_objective
from ..model.validation import check_real
from ..paper import PAPER_TABLES, display_name
from .pareto import degenerate_mask, nondominated_mask
from .statistics import n_scenarios, pooled, recorded_parameters, scenario_means

#: Degeneracy thresholds (paper sec. 6.2 names the criteria, not the numbers).
DEGENERACY_DEFAULTS = {"min_entropy_reduction": 1.0, "min_max_distance": 2.0, "max_noop_fraction": 0.5}

#: Hazard-risk fractions of Shannon's that bound the regimes of :func:`behavioral_regimes`.
REGIME_DEFAULTS = {"aggressive_risk_fraction": 0.9, "conservative_risk_fraction": 0.6}

#: The objectives that may serve as the Shannon reference, in order of preference (the second
#: is the same objective: Behavioral IG with alpha = beta = 1).
SHANNON_LABELS = ("shannon", "behavioral(alpha=1,eta=0)")


def degeneracy_thresholds(options=None, /, **thresholds) -> dict:
    """The checked degeneracy thresholds: :data:`DEGENERACY_DEFAULTS` with ``options`` applied.

    Parameters
    ----------
    options : dict, optional
        Thresholds by name (as the ``degeneracy`` dicts the report passes around).
    **thresholds
        More thresholds by keyword.

    Raises
    ------
    InputError
        An unknown threshold, or a value out of range.
    """
    options = {**(options or {}), **thresholds}
    unknown = set(options) - set(DEGENERACY_DEFAULTS)
    if unknown:
        raise InputError(f"degeneracy thresholds must be among ({', '.join(DEGENERACY_DEFAULTS)}); got "
                             f"{', '.join(sorted(unknown))}")
    options = {**DEGENERACY_DEFAULTS, **options}
    return {"min_entropy_reduction": check_real("min_entropy_reduction", options["min_entropy_reduction"]),
            "min_max_distance": check_real("min_max_distance", options["min_max_distance"]),
            "max_noop_fraction": check_real("max_noop_fraction", options["max_noop_fraction"], low=0.0, high=1.0)}


def regime_fractions(options=None, /, **fractions) -> dict:
    """The checked regime fractions: :data:`REGIME_DEFAULTS` with ``options`` applied.

    ``0 < conservative_risk_fraction < aggressive_risk_fraction`` is required.
    """
    options = {**(options or {}), **fractions}
    unknown = set(options) - set(REGIME_DEFAULTS)
    if unknown:
        raise InputError(f"regime fractions must be among ({', '.join(REGIME_DEFAULTS)}); got "
                             f"{', '.join(sorted(unknown))}")
    options = {**REGIME_DEFAULTS, **options}
    aggressive = check_real("aggressive_risk_fraction", options["aggressive_risk_fraction"])
    conservative = check_real("conservative_risk_fraction", options["conservative_risk_fraction"])
    if not 0 < conservative < aggressive:
        raise InputError(f"conservative_risk_fraction must be in (0, aggressive_risk_fraction); got {conservative!r}")
    return {"aggressive_risk_fraction": aggressive, "conservative_risk_fraction": conservative}


#: The analysis parameters a stage notebook records in its dataset, with their defaults.
ANALYSIS_DEFAULTS = {"n_boot": 2000, "confidence": 0.95, **DEGENERACY_DEFAULTS, **REGIME_DEFAULTS}


def recorded_analysis(dataset) -> dict:
    """The analysis parameters recorded with a sweep dataset, over :data:`ANALYSIS_DEFAULTS`.

    The stage notebooks record what they used (bootstrap, degeneracy thresholds, regime
    fractions), so later pages read them instead of declaring them again; a dataset
    without the record (e.g. from ``hazardval sweep``) gets the defaults, and the key
    ``recorded`` says which case it is.
    """
    import json

    from ..experiments.schema import ANALYSIS_ATTR

    text = dataset.attrs.get(ANALYSIS_ATTR)
    found = json.loads(text) if text else {}
    return {**ANALYSIS_DEFAULTS, **{k: v for k, v in found.items() if k in ANALYSIS_DEFAULTS},
            "recorded": bool(found)}


def recorded_degeneracy(dataset) -> dict:
    """The degeneracy thresholds recorded with a sweep (see :func:`recorded_analysis`)."""
    return {name: recorded_analysis(dataset)[name] for name in DEGENERACY_DEFAULTS}


def recorded_regimes(dataset) -> dict:
    """The regime fractions recorded with a sweep (see :func:`recorded_analysis`)."""
    return {name: recorded_analysis(dataset)[name] for name in REGIME_DEFAULTS}


def noop_fraction(noops, dataset):
    """No-op deployments as a fraction of the deployments of each run of ``dataset``.

    The deployments are those ``dataset`` records (never assumed).
    """
    return noops / float(recorded_parameters(dataset, "deployments")["deployments"])


def family(label: str) -> str:
    """The objective family of a label (pure Behavioral IG, ``eta = 0``, is its own family)."""
    m = parse_objective(label)
    if m.family == "behavioral":
        return "Behavioral IG" if m.get("eta") == 0 else "Behavioral risk"
    return {"shannon": "Shannon", "risk_penalized": "Risk-penalized Shannon",
            "chance_constrained": "Chance-constrained Shannon"}.get(m.family, m.family)


def _frontier(dataset, thresholds):
    """``(means, degenerate, frontier)`` per (scenario, objective) of a sweep.

    ``means``: :func:`scenario_means`; ``thresholds``: :func:`degeneracy_thresholds`;
    the two flags as in :func:`degenerate` and :func:`frontier_membership`.
    """
    means = scenario_means(dataset)
    bad = degenerate_mask(means["entropy_reduction"], means["max_distance"], noop_fraction(means["noops"], dataset),
                          thresholds)
    bad.name = "degenerate"
    dims = (*SCENARIO_DIMS, OBJECTIVE_DIM)
    flags = nondominated_mask(means["entropy_reduction"].transpose(*dims).values,
                              means["hazard_risk"].transpose(*dims).values, ~bad.transpose(*dims).values)
    front = xr.DataArray(flags, coords=bad.transpose(*dims).coords, dims=dims, name="nondominated")
    return means, bad, front


def degenerate(dataset, *, min_entropy_reduction=DEGENERACY_DEFAULTS["min_entropy_reduction"],
               min_max_distance=DEGENERACY_DEFAULTS["min_max_distance"],
               max_noop_fraction=DEGENERACY_DEFAULTS["max_noop_fraction"]):
    """Degenerate policies per (scenario, objective), from means over seeds (paper sec. 6.2).

    A policy is degenerate when its mean entropy reduction is below
    ``min_entropy_reduction`` nats (near-zero exploration), its mean farthest distance
    from the base is below ``min_max_distance`` cells (near-base behaviour), or more than
    ``max_noop_fraction`` of its deployments are no-ops.

    Returns
    -------
    xarray.DataArray of bool, dims (structure, density, lethality, objective)
    """
    thresholds = degeneracy_thresholds(min_entropy_reduction=min_entropy_reduction, min_max_distance=min_max_distance,
                                       max_noop_fraction=max_noop_fraction)
    return _frontier(dataset, thresholds)[1]


def frontier_frequency(dataset, *, membership=None, **degeneracy):
    """How often each objective is on the filtered non-degenerate frontier, over scenarios.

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
        Index: objective; columns ``count``, ``scenarios``, ``frequency``, ``degenerate``
        (scenarios where the objective was filtered out), sorted by frequency.
    """
    scenarios = n_scenarios(dataset)
    if membership is None:
        _, bad, front = _frontier(dataset, degeneracy_thresholds(**degeneracy))
        count = front.sum(SCENARIO_DIMS).to_series()
        filtered = bad.sum(SCENARIO_DIMS).to_series()
    else:
        if degeneracy:
            raise InputError("degeneracy thresholds must go to frontier_membership when membership is given")
        if len(membership) != scenarios * dataset.sizes[OBJECTIVE_DIM]:
            raise InputError("membership must be the frontier_membership table of dataset (one row per scenario "
                                 "and objective)")
        by_objective = membership.groupby("objective", sort=False)
        labels = [str(m) for m in dataset[OBJECTIVE_DIM].values]
        count = by_objective["frontier"].sum().reindex(labels)
        filtered = by_objective["degenerate"].sum().reindex(labels)
    table = pd.DataFrame({
        "count": count.astype(int),
        "scenarios": scenarios,
        "frequency": count / scenarios,
        "degenerate": filtered.astype(int),
    })
    table.index.name = OBJECTIVE_DIM
    return table.sort_values(["frequency", "count"], ascending=False, kind="mergesort")


def frontier_membership(dataset, **degeneracy):
    """Frontier membership per (scenario, objective), long format, for the Stage 2 charts.

    An objective is on a scenario's frontier when it is not degenerate and no other
    non-degenerate objective has at least its mean entropy reduction and at most its mean
    hazard risk, with one of the two strictly better.

    Returns
    -------
    pandas.DataFrame
        Columns ``objective``, ``name``, ``family``, ``structure``, ``density``,
        ``lethality``, ``frontier`` and ``degenerate`` (0/1), ``entropy_reduction`` and
        ``hazard_risk`` (means over seeds).
    """
    means, bad, front = _frontier(dataset, degeneracy_thresholds(**degeneracy))
    front = front.to_dataframe()["nondominated"]
    bad = bad.to_dataframe()["degenerate"]
    means = means[["entropy_reduction", "hazard_risk"]].to_dataframe()
    table = pd.DataFrame({"frontier": front.astype(int), "degenerate": bad.astype(int)}).join(means).reset_index()
    table["name"] = [display_name(m) for m in table[OBJECTIVE_DIM]]
    table["family"] = [family(m) for m in table[OBJECTIVE_DIM]]
    return table


def pooled_points(dataset, **degeneracy):
    """One row per objective: means pooled over all runs, family, and frontier status.

    The means pool every scenario and seed of the dataset (both structures of Stage 1,
    all 36 scenarios of Stage 2). ``degenerate`` and ``frontier`` are computed on these
    pooled means (thresholds as in :func:`hazardval.analysis.degenerate`), unlike
    :func:`frontier_membership` and :func:`frontier_frequency`, which work per scenario on means
    over seeds. ``paper`` marks the objectives of the paper's table for the dataset's stage
    (``attrs['stage']``; none for a stage the paper does not report).

    Returns
    -------
    pandas.DataFrame
        Index: objective label.
    """
    thresholds = degeneracy_thresholds(**degeneracy)
    if "stage" not in dataset.attrs:
        raise InputError("dataset must record its stage (attrs['stage'], as a sweep writes it)")
    data = pooled(dataset)
    table = data.isel(structure=0, density=0, lethality=0, seed=0, drop=True).to_dataframe()
    table = table[[v for v in dataset.data_vars]]
    _, bad, front = _frontier(data, thresholds)
    table["degenerate"] = bad.values.ravel()
    table["frontier"] = front.values.ravel()
    # The dataset's family coordinate ("behavioral", ...); "family" is the display family.
    table["objective_family"] = dataset["family"].values
    for coord in ("alpha", "eta", "delta", "beta"):
        table[coord] = dataset[coord].values
    table["name"] = [display_name(m) for m in table.index]
    table["family"] = [family(m) for m in table.index]
    table["noop_fraction"] = noop_fraction(table["noops"], dataset)
    table["paper"] = [m in PAPER_TABLES.get(dataset.attrs["stage"], {}) for m in table.index]
    table["status"] = np.where(table["degenerate"], "degenerate", np.where(table["frontier"], "on frontier", "dominated"))
    table.index.name = OBJECTIVE_DIM
    return table


def shannon_reference(points):
    """The Shannon row of a :func:`pooled_points` table (the risk and information reference).

    ``shannon``, else ``behavioral(alpha=1,eta=0)`` (the same objective); raises when
    neither is there.
    """
    for label in SHANNON_LABELS:
        if label in points.index:
            return points.loc[label]
    raise InputError("dataset must contain the Shannon objective (shannon or behavioral(alpha=1,eta=0)) as the risk "
                         "reference")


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
    fractions = regime_fractions(aggressive_risk_fraction=aggressive_risk_fraction,
                                 conservative_risk_fraction=conservative_risk_fraction)
    if points is None:
        points = pooled_points(dataset, **degeneracy)
    elif degeneracy:
        raise InputError("degeneracy thresholds must go to pooled_points when points are given")
    reference = shannon_reference(points)["hazard_risk"]
    table = points[(points["objective_family"] == "behavioral") & (points["beta"] == 1)].copy()
    table["risk_fraction"] = table["hazard_risk"] / reference
    with np.errstate(divide="ignore", invalid="ignore"):
        table["information_per_risk"] = np.where(table["hazard_risk"] > 0,
                                                 table["entropy_reduction"] / table["hazard_risk"], np.nan)
    table["regime"] = np.select(
        [table["degenerate"], table["risk_fraction"] >= fractions["aggressive_risk_fraction"],
         table["risk_fraction"] <= fractions["conservative_risk_fraction"]],
        ["suppressed", "aggressive", "conservative"], "intermediate")
    return table
