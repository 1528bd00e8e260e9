"""The paper's claims about mechanisms and regimes, formalized beside the others (registered after them).

The η/α ordering of the regimes (sec. 7.1), the aggressive regime (conclusion), the
failure-truncation mechanism (abstract, sec. 7.1) read from the observations the runs
recorded against those their chosen paths planned, the Fig. 4 case (1/8 against 8/8
observed) as a property of the sweep's paired runs, and "Pareto-competitive" against
chance-constrained Shannon (abstract, sec. 7.2). Each is a function of
:class:`~hazardval.analysis.claims.ClaimData` registered in
:data:`~hazardval.analysis.claims.CLAIMS`, decided on its bootstrap interval and tested
against its null model like the others (:mod:`hazardval.analysis.nulls`).
"""

from __future__ import annotations

import numpy as np

from .claims import (
    S1_ROWS,
    S2_ROWS,
    SHANNON,
    ClaimData,
    Finding,
    cached_own_points,
    chance_constrained,
    nonlinear_behavioral,
    regime_counts,
    register_claim,
    safe_ratio,
    shannon_premise,
)
from .pareto import nondominated_mask
from ..paper import PAPER_TABLES, STAGE_NAMES, paper_row

#: The Behavioral setting of the paper's Fig. 4 (its Table 2 row).
FIG4_BEHAVIORAL = "behavioral(alpha=0.8,eta=2)"


def _risk_aware_behavioral(m):
    """risk-augmented Behavioral settings: alpha = 1 included (the grid the ordering runs over)."""
    return m.family == "behavioral" and m.get("eta") > 0 and m.get("beta") == 1


def _grid(means):
    """``{alpha: [(eta, index), ...] sorted by eta}`` of the risk-augmented Behavioral settings."""
    grid = {}
    for i in means.select(_risk_aware_behavioral):
        kind = means.kinds[i]
        grid.setdefault(kind.get("alpha"), []).append((kind.get("eta"), i))
    return {alpha: sorted(row) for alpha, row in sorted(grid.items())}


def _share_lower(risk, degenerate, pairs):
    """Per row: the share of ``pairs`` ``(a, b)`` with hazard risk of ``b`` strictly below ``a``'s.

    A pair of two degenerate settings (suppressed exploration: the ordering has ended) is
    left out; NaN where no pair is left.
    """
    if not pairs:
        return np.full(risk.shape[0], np.nan)
    a, b = (np.array(side) for side in zip(*pairs))
    counted = ~(degenerate[:, a] & degenerate[:, b])
    lower = (risk[:, b] < risk[:, a]) & counted
    return safe_ratio(lower.sum(axis=1).astype(float), counted.sum(axis=1).astype(float))


@register_claim("eta_alpha_ordering",
        "η sets the risk penalty and α distorts risk: larger η, especially with small α, is more conservative",
        "secs. 4.1, 7.1, fig. alpha_eta_efficiency",
        "The parameter η controls the perceived-risk penalty, while α changes how physical risk is distorted before "
        "penalization. Low risk weight yields aggressive information seeking, moderate settings produce favorable "
        "information-per-risk tradeoffs, and larger risk weights, especially with small α, produce conservative or "
        "suppressed-exploration behavior.",
        "the ordering over the whole (α, η) grid of risk-augmented Behavioral settings: at least the "
        "`ordering_fraction` of the steps to the next larger η (at each α) lower hazard risk, and of the pairs of α "
        "at each η, the smaller α has the lower risk as often",
        ("harmless", "blind"))
def eta_alpha_ordering(data: ClaimData) -> Finding:
    """Claim: hazard risk falls with η at each α, and is lower for smaller α at each η (Stage 1 pooled means)."""
    t, means = data.thresholds, data.means1
    grid = _grid(means)
    risk, bad = means.pooled["hazard_risk"], means.degenerate
    eta_steps = [(row[k][1], row[k + 1][1]) for row in grid.values() for k in range(len(row) - 1)]
    by_eta = {}
    for alpha, row in grid.items():
        for eta, i in row:
            by_eta.setdefault(eta, []).append((alpha, i))
    alpha_pairs = [(hi, lo) for column in by_eta.values() for (a, lo) in column for (b, hi) in column if a < b]
    return Finding(
        f"Stage 1 (pooled means), the {sum(map(len, grid.values()))} risk-augmented Behavioral settings (η > 0): "
        f"≥ {t['ordering_fraction']:.0%} of the {len(eta_steps)} steps to the next larger η at the same α lower the "
        f"hazard risk strictly, and ≥ {t['ordering_fraction']:.0%} of the {len(alpha_pairs)} pairs of α at the same η "
        "have the smaller α strictly less risky (pairs of two degenerate settings left out)",
        (data.test("share of η steps that lower hazard risk",
                   shannon_premise(means, _share_lower(risk, bad, eta_steps)), ">=", t["ordering_fraction"]),
         data.test("share of α pairs whose smaller α is less risky",
                   shannon_premise(means, _share_lower(risk, bad, alpha_pairs)), ">=", t["ordering_fraction"])),
        "shown in fig. alpha_eta_efficiency (no numbers given)")


@register_claim("aggressive_regime",
        "Behavioral valuation provides a Pareto-competitive aggressive regime",
        "conclusion, sec. 7.1, fig. alpha_eta_efficiency",
        "Large-scale experiments showed that valuation reshapes the information-risk frontier, that risk awareness can "
        "preserve realized information gain by avoiding premature failure, and that Behavioral valuation provides "
        "Pareto-competitive aggressive, intermediate, and conservative operating regimes alongside strong "
        "Shannon-based baselines.",
        "≥ 2 settings: a 'regime' is a region of the (α, η) grid, as for claim 4, each with a point of its own on the "
        "frontier",
        ("harmless", "blind"))
def aggressive_regime(data: ClaimData) -> Finding:
    """Claim: several nonlinear Behavioral settings are on the Stage 1 frontier at Shannon-like hazard risk."""
    means, r = data.means1, data.regimes
    indices = means.select(nonlinear_behavioral)
    _, _, front, fraction = regime_counts(data, means, indices)  # the frontier and risk fractions of claim 4
    count = shannon_premise(means, (front & (fraction >= r["aggressive_risk_fraction"])).sum(axis=1))
    return Finding(
        f"Stage 1 (pooled means): ≥ 2 of the {len(indices)} nonlinear Behavioral settings on the non-degenerate "
        f"frontier, each with a point of its own, at hazard risk ≥ {r['aggressive_risk_fraction']:.0%} of Shannon's "
        "(aggressive)",
        (data.test("aggressive nonlinear Behavioral settings on the frontier", count, ">=", 2),),
        "regimes shown in fig. alpha_eta_efficiency (no numbers given)")


def _truncated_share(means):
    """Per row and method: the share of planned observations failures cut off (1 − observed / planned, pooled)."""
    return 1 - safe_ratio(means.pooled["observations"], means.pooled["planned_observations"])


@register_claim("failure_truncation",
        "Risk awareness avoids the failures that truncate future sensing",
        "abstract, sec. 7.1",
        "Failure truncation explains why these intermediate frontier points are useful: high predicted information "
        "may not be realized if the robot fails early, while overly conservative policies suppress exploration.",
        "every risk-aware row of Tables 2 and 3 (as claim 6): the mechanism is stated for risk-aware objectives in "
        "general; read from the observations the runs collected against those their chosen paths planned",
        ("harmless", "malfunction"), stages=("stage1", "stage2"))
def failure_truncation(data: ClaimData) -> Finding:
    """Claim: every risk-aware row loses a clearly smaller share of its planned observations to failure than Shannon."""
    t = data.thresholds
    worst = []
    for means, rows in ((data.means1, S1_ROWS), (data.means2, S2_ROWS)):
        share = _truncated_share(means)
        ratio = np.stack([safe_ratio(share[:, means.index(m)], share[:, means.index(SHANNON)]) for m in rows], axis=1)
        ratio[means.degenerate[:, [means.index(m) for m in rows]]] = np.nan
        worst.append(shannon_premise(means, ratio.max(axis=1)))
    return Finding(
        "Stages 1 and 2 (pooled means): every risk-aware row of the paper's tables non-degenerate, with its share of "
        "planned observations lost to failure (1 − observations / planned observations) ≤ "
        f"{1 - t['min_reduction']:.0%} of Shannon's",
        (data.test("largest truncated share / Shannon's over the rows", np.maximum(*worst), "<=",
                   1 - t["min_reduction"]),),
        "not reported (the tables give losses, not observations)")


def _realized_share(means, index):
    """``(scenarios, seeds)``: each run's observations / planned observations (NaN where nothing was planned)."""
    observed, planned = means.runs["observations"][..., index], means.runs["planned_observations"][..., index]
    return safe_ratio(observed, planned)


@register_claim("fig4_case_typical",
        "The Fig. 4 case is typical: on the same world and luck, Shannon's plans are truncated where Behavioral "
        "valuation's complete",
        "sec. 7, fig. valuation_case_study",
        "Shannon information planning selects a high-information, high-risk path that fails early, collecting 1/8 "
        "planned observations, while the proposed Behavioral valuation selects a lower-risk path that completes "
        "execution and collects 8/8 observations.",
        "half of the runs: the paper calls the rollout representative, 'the mechanism behind the aggregate results'; "
        "the pair is the paper's Behavioral row (α=0.8, η=2) against Shannon, run for run (common random numbers)",
        ("harmless", "malfunction"))
def fig4_case_typical(data: ClaimData) -> Finding:
    """Claim: in most paired runs, Shannon realizes a smaller share of its planned observations than Beh. (0.8, 2)."""
    t, means = data.thresholds, data.means1
    shannon = _realized_share(means, means.index(SHANNON))
    behavioral = _realized_share(means, means.index(FIG4_BEHAVIORAL))
    worse = np.where(np.isfinite(shannon) & np.isfinite(behavioral), shannon < behavioral, False).astype(float)
    share = np.einsum("bsk,sk->b", means.weights, worse) / worse.size
    paper = paper_row("stage1", FIG4_BEHAVIORAL)
    return Finding(
        "Stage 1, run by run (the same world and luck): in ≥ "
        f"{t['repeated_frequency']:.0%} of the runs Shannon realizes a strictly smaller share of its planned "
        "observations than Beh. risk (α=0.8, η=2)",
        (data.test("share of runs in which Shannon's share of planned observations is the smaller",
                   shannon_premise(means, share), ">=", t["repeated_frequency"]),),
        "one rollout, 1/8 against 8/8 (fig. valuation_case_study); Table 2: losses "
        f"{paper_row('stage1', SHANNON)['losses']:.2f} against {paper['losses']:.2f}")


def _joint_frontier(means, indices, baselines):
    """``(rows, scenarios, len(indices))`` and the places per row of the frontier of ``indices`` and ``baselines``."""
    gain, risk = means.scenario["entropy_reduction"], means.scenario["hazard_risk"]
    pool = np.zeros(gain.shape[-1], dtype=bool)
    pool[list(indices) + list(baselines)] = True
    front = nondominated_mask(gain, risk, ~means.degenerate_scenario & pool)
    theirs = front[..., indices] & cached_own_points(means, gain, risk, indices)
    return theirs, front.sum(axis=(1, 2))


@register_claim("pareto_competitive_with_chance",
        "Risk-augmented Behavioral valuation is Pareto-competitive with chance-constrained Shannon",
        "abstract, sec. 7.2",
        "Risk-augmented Behavioral valuation is Pareto-competitive with standard risk-aware baselines and provides "
        "interpretable conservative and intermediate regimes.",
        "≥ 2 nonlinear Behavioral settings on the frontier of them and the chance-constrained settings alone in ≥ "
        "half of the scenarios, and their share of its places at least their share of the non-degenerate settings "
        "in it (what their labels alone would give)",
        ("harmless", "blind"), stages=("stage2",))
def pareto_competitive_with_chance(data: ClaimData) -> Finding:
    """Claim: nonlinear Behavioral settings hold their share of their frontier with chance-constrained Shannon."""
    t, means = data.thresholds, data.means2
    indices = means.select(nonlinear_behavioral)
    chance = means.select(chance_constrained)
    theirs, places = _joint_frontier(means, indices, chance)
    frequent = (theirs.mean(axis=1) >= t["repeated_frequency"]).sum(axis=1)
    alive = ~means.degenerate_scenario
    share = safe_ratio(alive[..., indices].sum(axis=(1, 2)).astype(float),
                   alive[..., indices + chance].sum(axis=(1, 2)).astype(float))
    enrichment = safe_ratio(safe_ratio(theirs.sum(axis=(1, 2)).astype(float), places.astype(float)), share)
    rows = [m for m in PAPER_TABLES["stage2"] if m.startswith("chance")]
    return Finding(
        f"Stage 2 (means over seeds per scenario), the {len(indices)} nonlinear Behavioral and {len(chance)} "
        "chance-constrained settings alone: ≥ 2 Behavioral settings on their non-degenerate frontier with a point of "
        f"their own in ≥ {t['repeated_frequency']:.0%} of the scenarios, and the Behavioral share of its places ≥ "
        "their share of its non-degenerate settings",
        (data.test("nonlinear Behavioral settings frequently on the frontier with chance-constrained Shannon",
                   shannon_premise(means, frequent), ">=", 2),
         data.test("their share of that frontier / their share of its settings", shannon_premise(means, enrichment),
                   ">=", 1)),
        f"{STAGE_NAMES['stage2'][1]} has {'no' if not rows else len(rows)} chance-constrained row; shown in "
        "fig. stage2_nondominated")
