"""Objectives of the reader's own, placed among the paper's (the chapter "Bring your own objective").

Given the Stage 1 and Stage 2 sweeps with the new objectives merged in
(:func:`hazardval.experiments.beside.run_beside`), :func:`placement` gives each new objective
its place on both frontiers: its status on the pooled Stage 1 frontier (Fig. 5(a)) and its
regime by Fig. 5(b)'s rule, and on Stage 2 its pooled status and its frontier frequency
(Fig. 6). :func:`objective_checks` asks of each new objective what the paper's claims ask of
the risk-aware objectives it names (no claim is about an objective the paper does not have):
the same statistics, margins and bootstrap as :mod:`hazardval.analysis.claims`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import InputError
from .claims import (PREMISE_ABSENT, SHANNON, cached_own_points, claim_data, combined, own_pooled_frontier,
                     safe_ratio, shannon_premise)
from .frontier import (behavioral_regimes, frontier_frequency, pooled_points, recorded_degeneracy,
                       recorded_regimes)
from .pareto import nondominated_mask


def _check_labels(dataset, labels, stage):
    have = set(map(str, dataset["objective"].values))
    missing = [label for label in labels if label not in have]
    if missing:
        raise InputError(f"the {stage} dataset lacks {', '.join(missing)}; run them beside it first")


def regimes_of(points, labels, **fractions):
    """Fig. 5(b)'s regime of each of ``labels`` (rows of a :func:`~hazardval.analysis.pooled_points` table).

    The rule of :func:`~hazardval.analysis.behavioral_regimes` (hazard risk as a fraction of
    Shannon's; degenerate: suppressed), applied to objectives of any family.

    Returns
    -------
    pandas.DataFrame
        Index: the labels; columns ``regime`` and ``risk_fraction``.
    """
    rows = points.copy()
    # behavioral_regimes reads the Behavioral rows (beta = 1): these rows are read alike.
    rows.loc[list(labels), "objective_family"] = "behavioral"
    rows.loc[list(labels), "beta"] = 1.0
    return behavioral_regimes(None, points=rows, **fractions).loc[list(labels), ["regime", "risk_fraction"]]


def placement(stage1, stage2, labels, *, degeneracy1=None, degeneracy2=None, regimes=None):
    """Where each of ``labels`` lands among the paper's objectives, on both stages.

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The Stage 1 and Stage 2 sweeps, holding ``labels`` beside the paper's objectives.
    labels : list of str
        The new objectives (canonical labels).
    degeneracy1, degeneracy2 : dict, optional
        Degeneracy thresholds of each stage (default: what each dataset recorded).
    regimes : dict, optional
        Regime fractions (default: what Stage 1 recorded).

    Returns
    -------
    pandas.DataFrame
        Index: the labels; Stage 1 columns ``entropy_reduction``, ``hazard_risk``, ``losses``,
        ``status``, ``regime``, ``risk_fraction``; Stage 2 columns ``stage2_entropy_reduction``,
        ``stage2_hazard_risk``, ``stage2_status``, ``frontier_count``, ``scenarios``,
        ``frontier_frequency`` and ``degenerate_scenarios``.
    """
    for dataset, stage in ((stage1, "Stage 1"), (stage2, "Stage 2")):
        _check_labels(dataset, labels, stage)
    degeneracy1 = recorded_degeneracy(stage1) if degeneracy1 is None else degeneracy1
    degeneracy2 = recorded_degeneracy(stage2) if degeneracy2 is None else degeneracy2
    regimes = recorded_regimes(stage1) if regimes is None else regimes
    points1, points2 = pooled_points(stage1, **degeneracy1), pooled_points(stage2, **degeneracy2)
    table = points1.loc[labels, ["name", "entropy_reduction", "hazard_risk", "losses", "status"]].copy()
    table = table.join(regimes_of(points1, labels, **regimes))
    for column in ("entropy_reduction", "hazard_risk", "status"):
        table[f"stage2_{column}"] = points2.loc[labels, column]
    frequency = frontier_frequency(stage2, **degeneracy2).loc[labels]
    table["frontier_count"] = frequency["count"]
    table["scenarios"] = frequency["scenarios"]
    table["frontier_frequency"] = frequency["frequency"]
    table["degenerate_scenarios"] = frequency["degenerate"]
    return table


#: The per-objective checks: key -> (the paper's claim they adapt, what is asked of the new objective).
CHECKS = {
    "fewer_losses": ("Risk-aware objectives reduce hazard exposure and robot losses",
                     "non-degenerate, with hazard losses and losses each ≤ {loss:.0%} of Shannon's in both stages"),
    "keeps_information": ("Risk awareness can preserve realized information gain by avoiding premature failure",
                          "Stage 1: entropy reduction ≥ {high:.0%} of Shannon's with losses ≤ {loss:.0%} of "
                          "Shannon's"),
    "beyond_linear": ("Behavioral valuation exposes conservative operating points a single linear risk penalty may "
                      "not capture",
                      "Stage 1: on the frontier with a point of its own, at hazard risk ≤ {loss:.0%} of the lowest "
                      "of any non-degenerate risk-penalized Shannon setting"),
    "repeatedly_on_frontier": ("Several risk-augmented Behavioral settings appear on the frontier across many "
                               "Stage 2 scenarios",
                               "Stage 2: on the scenario's frontier with a point of its own in ≥ {repeated:.0%} of "
                               "the scenarios"),
    "strong_baseline": ("Risk-penalized Shannon remains a strong high-information risk-aware baseline",
                        "Stage 2: frequently on the frontier, with entropy reduction ≥ {kept:.0%} and hazard risk ≤ "
                        "{loss:.0%} of Shannon's"),
}


def _frontier_frequency(means, i):
    """``(1 + n_boot,)``: the share of scenarios in which objective ``i`` is on the frontier with its own point."""
    gain, risk = means.scenario["entropy_reduction"], means.scenario["hazard_risk"]
    front = nondominated_mask(gain, risk, ~means.degenerate_scenario)[..., [i]]
    return (front & cached_own_points(means, gain, risk, [i]))[..., 0].mean(axis=1)


def _tests(data, label):
    """``{check key: tests}`` of one new objective (:class:`~hazardval.analysis.claims.Criterion` each)."""
    t = data.thresholds
    loss = 1 - t["min_reduction"]
    out = {}
    m1, m2 = data.means1, data.means2
    i1, i2 = m1.index(label), m2.index(label)

    def ratio(means, i, metric):
        s = means.index(SHANNON)
        values = means.pooled[metric]
        return shannon_premise(means, np.where(means.degenerate[:, i], np.nan,
                                               safe_ratio(values[:, i], values[:, s])))

    worst = {metric: np.maximum(ratio(m1, i1, metric), ratio(m2, i2, metric))
             for metric in ("hazard_losses", "losses")}
    out["fewer_losses"] = (data.test("hazard losses / Shannon's, the larger of the two stages",
                                     worst["hazard_losses"], "<=", loss),
                           data.test("losses / Shannon's, the larger of the two stages", worst["losses"], "<=", loss))
    out["keeps_information"] = (
        data.test("Stage 1 entropy reduction / Shannon's", ratio(m1, i1, "entropy_reduction"), ">=",
                  t["high_fraction"]),
        data.test("Stage 1 losses / Shannon's", ratio(m1, i1, "losses"), "<=", loss))
    front = own_pooled_frontier(m1, [i1])[:, 0]
    linear = m1.select(lambda m: m.family == "risk_penalized")
    risk = m1.pooled["hazard_risk"]
    lowest = np.where(~m1.degenerate[:, linear], risk[:, linear], np.inf).min(axis=1)
    out["beyond_linear"] = (
        data.test("Stage 1: on the frontier with a point of its own (1 yes, 0 no)",
                  shannon_premise(m1, front.astype(float)), ">=", 1),
        data.test("Stage 1 hazard risk / the lowest risk-penalized setting's",
                  shannon_premise(m1, safe_ratio(risk[:, i1], lowest)), "<=", loss))
    frequency = shannon_premise(m2, _frontier_frequency(m2, i2))
    out["repeatedly_on_frontier"] = (data.test("Stage 2 frontier frequency", frequency, ">=",
                                               t["repeated_frequency"]),)
    out["strong_baseline"] = (
        out["repeatedly_on_frontier"][0],
        data.test("Stage 2 entropy reduction / Shannon's", ratio(m2, i2, "entropy_reduction"), ">=",
                  1 - t["max_information_loss"]),
        data.test("Stage 2 hazard risk / Shannon's", ratio(m2, i2, "hazard_risk"), "<=", loss))
    return out


def objective_checks(stage1, stage2, labels, **options):
    """The paper's claims about risk-aware objectives, asked of each new objective.

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The sweeps holding ``labels`` beside the paper's objectives (Shannon at least).
    labels : list of str
        The new objectives.
    **options
        Passed to :func:`hazardval.analysis.claims.claim_data` (``n_boot``, ``confidence``,
        ``seed``, the margins).

    Returns
    -------
    pandas.DataFrame
        One row per objective and check: ``objective``, ``check``, ``claim`` (the paper's claim
        it adapts), ``asked`` (the criterion in words), ``tests`` (each statistic with its
        interval and margin; ``statistics``: each with its interval, one a line), ``verdict`` (holds, does not hold, undecidable, premise absent).
    """
    for dataset, stage in ((stage1, "Stage 1"), (stage2, "Stage 2")):
        _check_labels(dataset, labels, stage)
    data = claim_data(stage1, stage2, **options)
    t = data.thresholds
    words = dict(loss=1 - t["min_reduction"], high=t["high_fraction"], repeated=t["repeated_frequency"],
                 kept=1 - t["max_information_loss"])
    rows = []
    for label in labels:
        for key, tests in _tests(data, label).items():
            claim, asked = CHECKS[key]
            rows.append({"objective": label, "check": key, "claim": claim, "asked": asked.format(**words),
                         "tests": "; ".join(test.text() for test in tests),
                         "statistics": "\n".join(f"{test.name}: {test.estimate:.3g} [{test.low:.3g}, {test.high:.3g}]"
                                                 for test in tests),
                         "verdict": _verdict(data, key, tests)})
    return pd.DataFrame(rows)


#: The stages whose premise (Shannon explores and meets some hazard risk) each check needs.
_STAGES = {"fewer_losses": ("stage1", "stage2"), "keeps_information": ("stage1",), "beyond_linear": ("stage1",),
           "repeatedly_on_frontier": ("stage2",), "strong_baseline": ("stage2",)}


def _verdict(data, key, tests) -> str:
    if not data.premise(_STAGES[key]):
        return PREMISE_ABSENT
    return {True: "holds", False: "does not hold", None: "undecidable"}[combined(tests)]
