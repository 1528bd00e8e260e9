"""The paper's qualitative claims (sec. 4, 6.2, 7), each a function tested on our sweeps.

Every claim is one function of :class:`ClaimData` (the two sweeps and the tables the
claims read, computed once by :func:`claim_data`) returning a :class:`Claim` record: the
claim, where the paper makes it and its words, the numeric criterion it is tested with,
our numbers (as text and as :attr:`Claim.evidence`), the paper's numbers and whether it
holds. :data:`CLAIMS` registers them in the paper's order, so that every claim can be
evaluated on many pairs of sweeps (e.g. over settings, for the robustness of the claims)::

    data = claim_data(stage1, stage2)
    records = evaluate_claims(data)            # every claim
    CLAIMS["linear_penalty_modest_loss"](data) # one

:func:`paper_claims` is the table of all of them.
"""

from __future__ import annotations

import functools
import math
import types
from dataclasses import dataclass, field
from typing import Callable, Mapping, NamedTuple

import numpy as np
import pandas as pd

from ..errors import InputError
from ..experiments.schema import OBJECTIVE_DIM
from ..model.objectives import make_objective
from ..model.validation import check_real
from .frontier import (
    behavioral_regimes,
    degeneracy_thresholds,
    family,
    frontier_frequency,
    pooled_points,
    recorded_degeneracy,
    recorded_regimes,
    regime_fractions,
    shannon_reference,
)
from .paper import PAPER_COLUMNS, PAPER_TABLES, STAGE_NAMES, display_name, paper_row

#: The numeric criteria of the claims (each claim's ``criterion`` says how it is used).
CLAIM_DEFAULTS = {
    "high_information_fraction": 0.95,
    "high_risk_quantile": 0.75,
    "min_risk_reduction": 0.10,
    "max_information_loss": 0.10,
    "repeated_frequency": 0.5,
    "nearby_fraction": 0.05,
    "lower_risk_fraction": 0.8,
}

# Criteria that are fractions of a whole (a quantile, a share of scenarios or of a maximum).
_AT_MOST_ONE = ("high_information_fraction", "high_risk_quantile", "repeated_frequency")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, tested on our sweeps.

    Attributes
    ----------
    key : str
        Its name in :data:`CLAIMS`.
    statement : str
        The claim, in the paper's words as near as one line allows.
    where : str
        Where the paper makes it (section, figure, table).
    quote : str
        The paper's sentence making it.
    criterion : str
        The numeric test, with the thresholds used.
    ours : str
        Our numbers.
    paper : str
        The paper's numbers, where it reports any.
    holds : bool
        Whether the criterion is met on our sweeps.
    evidence : Mapping[str, float]
        Our numbers the verdict rests on, by name (read-only).
    """

    key: str
    statement: str
    where: str
    quote: str
    criterion: str
    ours: str
    paper: str
    holds: bool
    evidence: Mapping[str, float] = field(default_factory=dict, hash=False)

    def __post_init__(self):
        object.__setattr__(self, "holds", bool(self.holds))
        object.__setattr__(self, "evidence",
                           types.MappingProxyType({str(k): float(v) for k, v in dict(self.evidence).items()}))

    @property
    def verdict(self) -> str:
        """``"holds"`` or ``"does not hold"``."""
        return "holds" if self.holds else "does not hold"


class _Finding(NamedTuple):
    """What a claim function computes; the registration adds the claim's fixed text."""

    criterion: str
    ours: str
    paper: str
    holds: bool
    evidence: dict


@dataclass(frozen=True, eq=False)
class ClaimData:
    """What the claims read: the two sweeps and the tables computed from them once.

    Build it with :func:`claim_data`, which checks the inputs.

    Attributes
    ----------
    stage1, stage2 : xarray.Dataset
    points1, points2 : pandas.DataFrame
        :func:`~hazardval.analysis.pooled_points` of each sweep.
    regimes1 : pandas.DataFrame
        :func:`~hazardval.analysis.behavioral_regimes` of Stage 1 (from ``points1``).
    frequency2 : pandas.DataFrame
        :func:`~hazardval.analysis.frontier_frequency` of Stage 2.
    thresholds : Mapping[str, float]
        :data:`CLAIM_DEFAULTS` with the caller's criteria.
    """

    stage1: object
    stage2: object
    points1: pd.DataFrame
    points2: pd.DataFrame
    regimes1: pd.DataFrame
    frequency2: pd.DataFrame
    thresholds: Mapping[str, float]


def claim_thresholds(**thresholds) -> dict:
    """The checked numeric criteria: :data:`CLAIM_DEFAULTS` with ``thresholds`` applied."""
    unknown = set(thresholds) - set(CLAIM_DEFAULTS)
    if unknown:
        raise InputError(f"claim thresholds must be among ({', '.join(CLAIM_DEFAULTS)}); got "
                             f"{', '.join(sorted(unknown))}")
    merged = {**CLAIM_DEFAULTS, **thresholds}
    return {name: check_real(name, value, low=0.0, high=1.0 if name in _AT_MOST_ONE else None)
            for name, value in merged.items()}


def claim_data(stage1, stage2, *, degeneracy=None, regimes=None, **thresholds) -> ClaimData:
    """Check the inputs of the claims and compute the tables they read.

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The Stage 1 and Stage 2 sweeps (any seeds); each must hold the methods of the
        paper's table of its stage.
    degeneracy : dict, optional
        Thresholds of :func:`hazardval.analysis.degenerate` for both stages (default: the
        thresholds each stage recorded, :func:`~hazardval.analysis.frontier.recorded_analysis`).
    regimes : dict, optional
        Fractions of :func:`hazardval.analysis.behavioral_regimes` (default: what Stage 1 recorded).
    **thresholds
        The numeric criteria (:data:`CLAIM_DEFAULTS`).
    """
    criteria = claim_thresholds(**thresholds)
    degeneracy1, degeneracy2 = (degeneracy_thresholds(degeneracy if degeneracy is not None else recorded_degeneracy(ds))
                                for ds in (stage1, stage2))
    regimes = regime_fractions(regimes if regimes is not None else recorded_regimes(stage1))
    for stage, ds in (("stage1", stage1), ("stage2", stage2)):
        missing = [m for m in PAPER_TABLES[stage] if m not in ds[OBJECTIVE_DIM].values]
        if missing:
            raise InputError(f"paper_claims needs the methods of the paper's {stage} table; {stage} lacks "
                                 f"{', '.join(missing)}")
    points1 = pooled_points(stage1, **degeneracy1)
    return ClaimData(stage1=stage1, stage2=stage2, points1=points1, points2=pooled_points(stage2, **degeneracy2),
                     regimes1=behavioral_regimes(stage1, **regimes, points=points1),
                     frequency2=frontier_frequency(stage2, **degeneracy2),
                     thresholds=types.MappingProxyType(criteria))


#: Every claim, in the paper's order: key -> function of :class:`ClaimData` returning a :class:`Claim`.
CLAIMS: dict[str, Callable[[ClaimData], Claim]] = {}


def _claim(key, statement, where, quote):
    """Register a claim function under ``key`` with the claim's fixed text."""
    def register(test):
        @functools.wraps(test)
        def evaluate(data: ClaimData) -> Claim:
            return Claim(key, statement, where, quote, *test(data))

        if key in CLAIMS:
            raise InputError(f"claim key must be new; {key!r} is registered")
        CLAIMS[key] = evaluate
        return evaluate
    return register


def _non_degenerate(points):
    return points[~points["degenerate"]]


# --------------------------------------------------------------------------- Stage 1 (sec. 7.1)
@_claim("shannon_high_information_high_risk", "Shannon occupies the high-information/high-risk region",
        "sec. 7.1, fig. stage1_pareto",
        "Shannon occupies the high-information/high-risk region, while a linear risk penalty reduces hazard "
        "exposure with modest loss in entropy reduction.")
def shannon_high_information_high_risk(data: ClaimData) -> _Finding:
    """Claim 1: Shannon has near the most information and a high-quantile hazard risk (Stage 1)."""
    t, points = data.thresholds, _non_degenerate(data.points1)
    s = shannon_reference(data.points1)
    top_info = points["entropy_reduction"].max()
    risk_q = points["hazard_risk"].quantile(t["high_risk_quantile"])
    paper = paper_row("stage1", "shannon")
    highest = all(paper[c] >= paper_row("stage1", m)[c]
                  for m in PAPER_TABLES["stage1"] for c in ("entropy_reduction", "hazard_risk"))
    return _Finding(
        f"Stage 1: Shannon's entropy reduction ≥ {t['high_information_fraction']:.0%} of the largest non-degenerate "
        f"method's, and its hazard risk ≥ the {t['high_risk_quantile']:.0%} quantile of the non-degenerate methods'",
        f"entropy {s.entropy_reduction:.2f} vs max {top_info:.2f} ({s.entropy_reduction / top_info:.1%}); "
        f"hazard risk {s.hazard_risk:.2f} vs quantile {risk_q:.2f}",
        f"entropy {paper['entropy_reduction']:.2f}, hazard risk {paper['hazard_risk']:.2f}: "
        + ("the highest of Table 2's rows" if highest else "not the highest of Table 2's rows in both"),
        s.entropy_reduction >= t["high_information_fraction"] * top_info and s.hazard_risk >= risk_q,
        {"shannon_entropy_reduction": s.entropy_reduction, "max_entropy_reduction": top_info,
         "shannon_hazard_risk": s.hazard_risk, "hazard_risk_quantile": risk_q})


@_claim("linear_penalty_modest_loss",
        "A linear risk penalty reduces hazard exposure with modest loss in entropy reduction", "sec. 7.1, Table 2",
        "Shannon occupies the high-information/high-risk region, while a linear risk penalty reduces hazard "
        "exposure with modest loss in entropy reduction.")
def linear_penalty_modest_loss(data: ClaimData) -> _Finding:
    """Claim 2: risk-penalized Shannon (eta=2) cuts Shannon's hazard risk, losing little entropy (Stage 1)."""
    t = data.thresholds
    s, rp = shannon_reference(data.points1), data.points1.loc["risk_penalized(eta=2)"]
    cut, loss = 1 - rp.hazard_risk / s.hazard_risk, 1 - rp.entropy_reduction / s.entropy_reduction
    paper, pp = paper_row("stage1", "shannon"), paper_row("stage1", "risk_penalized(eta=2)")
    pcut, ploss = 1 - pp["hazard_risk"] / paper["hazard_risk"], 1 - pp["entropy_reduction"] / paper["entropy_reduction"]
    return _Finding(
        f"Stage 1, risk-penalized Shannon (η=2) vs Shannon: hazard risk lower by ≥ {t['min_risk_reduction']:.0%} "
        f"and entropy reduction lower by ≤ {t['max_information_loss']:.0%}",
        f"hazard risk {rp.hazard_risk:.2f} vs {s.hazard_risk:.2f} ({-cut:+.1%}); entropy {rp.entropy_reduction:.2f} vs "
        f"{s.entropy_reduction:.2f} ({-loss:+.1%})",
        f"hazard risk {-pcut:+.1%}, entropy {-ploss:+.1%}",
        cut >= t["min_risk_reduction"] and loss <= t["max_information_loss"],
        {"hazard_risk_reduction": cut, "entropy_reduction_loss": loss})


@_claim("behavioral_nonlinear_regimes",
        "Behavioral valuation adds (nonlinear) intermediate and conservative regimes along the frontier",
        "sec. 7.1, figs. stage1_pareto and alpha_eta_efficiency",
        "Risk-augmented Behavioral valuation adds nonlinear intermediate and conservative regimes along this frontier.")
def behavioral_nonlinear_regimes(data: ClaimData) -> _Finding:
    """Claim 3: the regime rules find intermediate and conservative nonlinear settings, some on the frontier."""
    reg = data.regimes1
    nonlinear = reg[(reg["alpha"] != 1) & (reg["eta"] > 0)]
    inter = nonlinear[nonlinear["regime"] == "intermediate"]
    cons = nonlinear[nonlinear["regime"] == "conservative"]
    on_front = nonlinear[nonlinear["frontier"] & nonlinear["regime"].isin(["intermediate", "conservative"])]
    return _Finding(
        "Stage 1: the regime rules label ≥ 1 Behavioral setting with α ≠ 1, η > 0 intermediate and ≥ 1 conservative, "
        "and ≥ 1 of them is on the pooled non-degenerate frontier",
        f"{len(inter)} intermediate, {len(cons)} conservative; on the frontier: " + (", ".join(on_front["name"]) or "none"),
        "regimes shown in fig. alpha_eta_efficiency (no numbers given)",
        len(inter) > 0 and len(cons) > 0 and len(on_front) > 0,
        {"intermediate": len(inter), "conservative": len(cons), "on_frontier": len(on_front)})


@_claim("behavioral_beyond_linear_penalty",
        "Behavioral valuation exposes conservative operating points a single linear risk penalty may not capture",
        "sec. 7.1 (after Table 2)",
        "Behavioral valuation is therefore not intended to dominate this baseline universally, but to expose "
        "nonlinear intermediate and conservative regimes that a single linear risk penalty may not capture.")
def behavioral_beyond_linear_penalty(data: ClaimData) -> _Finding:
    """Claim 4: a nonlinear Behavioral frontier point has less hazard risk than every linear penalty (Stage 1)."""
    p1 = data.points1
    linear = p1[(p1["objective"] == "risk_penalized") & ~p1["degenerate"]]
    beh_front = p1[(p1["objective"] == "behavioral") & (p1["alpha"] != 1) & (p1["eta"] > 0) & p1["frontier"]]
    # No non-degenerate linear penalty at all: every frontier point is below it.
    lowest_linear = linear["hazard_risk"].min() if len(linear) else math.inf
    below = beh_front[beh_front["hazard_risk"] < lowest_linear]
    return _Finding(
        "Stage 1: ≥ 1 Behavioral setting (α ≠ 1) on the pooled frontier has a lower hazard risk than every "
        "non-degenerate risk-penalized Shannon setting of the sweep",
        f"lowest non-degenerate risk-penalized hazard risk {lowest_linear:.2f}; below it on the frontier: "
        + (", ".join(f"{n} ({r:.2f})" for n, r in zip(below["name"], below["hazard_risk"])) or "none"),
        f"Beh. risk (α=0.8, η=2) {paper_row('stage1', 'behavioral(alpha=0.8,eta=2)')['hazard_risk']:.2f} vs "
        f"risk-pen. (η=2) {paper_row('stage1', 'risk_penalized(eta=2)')['hazard_risk']:.2f} (the only risk-penalized "
        "row reported)",
        len(below) > 0,
        {"lowest_linear_hazard_risk": lowest_linear, "below": len(below)})


@_claim("risk_aware_fewer_hazard_losses", "Risk-aware objectives reduce hazard losses",
        "abstract, sec. 7.1, Tables 2-3",
        "Shannon information planning remains a strong raw-information baseline, while risk-aware objectives can "
        "reduce hazard exposure and robot losses by avoiding failures that truncate future sensing.")
def risk_aware_fewer_hazard_losses(data: ClaimData) -> _Finding:
    """Claim 5: every risk-aware row of Tables 2 and 3 has fewer hazard losses than Shannon, in our sweeps."""
    parts, ok, evidence = [], True, {}
    for stage, points in (("stage1", data.points1), ("stage2", data.points2)):
        ref = shannon_reference(points)["hazard_losses"]
        for label in PAPER_TABLES[stage]:
            evidence[f"{stage} {label}"] = points.loc[label, "hazard_losses"]
            if label != "shannon":
                ok &= points.loc[label, "hazard_losses"] < ref
        parts.append(f"{STAGE_NAMES[stage][0]}: "
                     + "; ".join(f"{display_name(m)} {points.loc[m, 'hazard_losses']:.2f}" for m in PAPER_TABLES[stage]))
    paper_text = "; ".join(
        f"{STAGE_NAMES[st][2]} " + ", ".join(f"{paper_row(st, m)['hazard_losses']:.2f}" for m in PAPER_TABLES[st])
        for st in ("stage1", "stage2"))
    return _Finding(
        "Stages 1 and 2: every risk-aware method of the paper's tables has lower mean hazard losses than Shannon",
        " | ".join(parts), paper_text + " (Shannon first)", ok, evidence)


def _paper_beats_shannon(stage):
    """The paper's rows with at least Shannon's entropy reduction and fewer losses, as text."""
    table = STAGE_NAMES[stage][1]
    ref = paper_row(stage, "shannon")
    rows = [m for m in PAPER_TABLES[stage] if m != "shannon"
            and paper_row(stage, m)["entropy_reduction"] >= ref["entropy_reduction"]
            and paper_row(stage, m)["losses"] < ref["losses"]]
    if not rows:
        return f"no other row of {table} reaches Shannon's {ref['entropy_reduction']:.2f} nats with fewer losses"
    return f"{table}: " + ", ".join(f"{display_name(m)} {paper_row(stage, m)['entropy_reduction']:.2f} nats" for m in rows)


@_claim("risk_awareness_preserves_information",
        "Risk awareness can preserve realized information gain by avoiding premature failure",
        "abstract, sec. 7.1, conclusion",
        "Large-scale experiments showed that valuation reshapes the information-risk frontier, that risk awareness can "
        "preserve realized information gain by avoiding premature failure, and that Behavioral valuation provides "
        "Pareto-competitive aggressive, intermediate, and conservative operating regimes alongside strong "
        "Shannon-based baselines.")
def risk_awareness_preserves_information(data: ClaimData) -> _Finding:
    """Claim 6: a risk-aware method matches Shannon's entropy reduction with fewer losses (Stage 1)."""
    points, s = _non_degenerate(data.points1), shannon_reference(data.points1)
    aware = points[points["objective"].isin(["risk_penalized", "chance_constrained"])
                   | ((points["objective"] == "behavioral") & (points["eta"] > 0))]
    better = aware[(aware["entropy_reduction"] >= s.entropy_reduction) & (aware["losses"] < s.losses)]
    best = better.sort_values("entropy_reduction", ascending=False).head(3)
    return _Finding(
        "Stage 1: ≥ 1 non-degenerate risk-aware method has at least Shannon's entropy reduction with fewer losses",
        f"{len(better)} methods; e.g. " + (", ".join(f"{n} ({e:.2f} nats, {l:.2f} losses)" for n, e, l in
                                               zip(best["name"], best["entropy_reduction"], best["losses"])) or "none")
        + f"; Shannon {s.entropy_reduction:.2f} nats, {s.losses:.2f} losses",
        _paper_beats_shannon("stage1"), len(better) > 0,
        {"methods": len(better), "shannon_entropy_reduction": s.entropy_reduction, "shannon_losses": s.losses})


# --------------------------------------------------------------------------- special cases (sec. 4.3)
def _same_runs(dataset, a, b):
    """Whether methods ``a`` and ``b`` have identical runs in every metric; None when one is missing."""
    if a not in dataset[OBJECTIVE_DIM].values or b not in dataset[OBJECTIVE_DIM].values:
        return None
    return all(np.array_equal(dataset[v].sel({OBJECTIVE_DIM: a}).values, dataset[v].sel({OBJECTIVE_DIM: b}).values)
               for v in dataset.data_vars)


def _special_case_pairs(dataset):
    """``(name, Behavioral label, its baseline label)`` of every special-case pair in ``dataset``."""
    pairs = []
    for label in map(str, dataset[OBJECTIVE_DIM].values):
        if label.startswith("risk_penalized("):
            eta = float(dataset["eta"].sel({OBJECTIVE_DIM: label}))
            pairs.append((f"η={eta:g}", make_objective("behavioral", alpha=1, eta=eta).label, label))
    pairs.append(("η=0 vs Shannon", "behavioral(alpha=1,eta=0)", "shannon"))
    return pairs


def _paper_twins(stage):
    """The paper's rows of Beh. risk (alpha=1, eta=2) and risk-penalized Shannon (eta=2), side by side."""
    table = STAGE_NAMES[stage][1]
    a, b = paper_row(stage, "behavioral(alpha=1,eta=2)"), paper_row(stage, "risk_penalized(eta=2)")
    same = all(a[c] == b[c] for c in PAPER_COLUMNS)
    return (f"{table}: {a['entropy_reduction']:.2f} vs {b['entropy_reduction']:.2f} nats, {a['hazard_risk']:.2f} vs "
            f"{b['hazard_risk']:.2f} hazard risk ({'identical' if same else 'not identical'})")


@_claim("special_cases_identical",
        "Beh. risk (α=1, η) equals risk-penalized Shannon (η); Beh. IG (α=1) equals Shannon", "sec. 4.3 special cases",
        "If α=1, then w_α(p)=p, so the risk term becomes a linear penalty on physical path risk. If η=0 and α=1, "
        "the normalized Behavioral Information Gain reduces to Shannon information gain in the binary-cell setting "
        "used by the planner.")
def special_cases_identical(data: ClaimData) -> _Finding:
    """Claim 7: every special-case pair present in either sweep has identical runs, bit for bit."""
    compared, identical = [], 0
    for ds in (data.stage1, data.stage2):
        for name, behavioral, baseline in _special_case_pairs(ds):
            same = _same_runs(ds, behavioral, baseline)
            if same is not None:
                compared.append(name)
                identical += bool(same)
    return _Finding(
        "every metric of every run identical (bit for bit) for every such pair in both sweeps",
        f"{len(compared)} pairs compared ({', '.join(dict.fromkeys(compared))})",
        "; ".join(_paper_twins(st) for st in ("stage1", "stage2")),
        len(compared) > 0 and identical == len(compared),
        {"pairs_compared": len(compared), "pairs_identical": identical})


# --------------------------------------------------------------------------- degeneracy (sec. 6.2)
@_claim("tight_baselines_degenerate",
        "Tight risk-aware baselines can avoid exploration altogether (degenerate policies)", "sec. 6.2",
        "Because tight risk-aware baselines can avoid exploration altogether, policies with near-zero entropy "
        "reduction, near-base behavior, or frequent infeasible/no-op paths are marked degenerate; the main analysis "
        "focuses on the filtered nondegenerate frontier.")
def tight_baselines_degenerate(data: ClaimData) -> _Finding:
    """Claim 8: some risk-penalized or chance-constrained setting of Stage 1 is degenerate."""
    p1 = data.points1
    tight = p1[p1["degenerate"] & p1["objective"].isin(["risk_penalized", "chance_constrained"])]
    return _Finding("Stage 1: ≥ 1 risk-penalized or chance-constrained setting is degenerate",
                    ", ".join(tight["name"]) or "none", "not quantified", len(tight) > 0, {"degenerate": len(tight)})


# --------------------------------------------------------------------------- Stage 2 (sec. 7.2)
_STAGE2_CAPTION = ("Risk-augmented Behavioral settings repeatedly appear on the filtered nondegenerate frontier, while "
                   "risk-penalized Shannon remains a strong baseline.")
_STAGE2_TRENDS = ("Table 3 reports aggregate trends consistent with this analysis: Shannon achieves high entropy reduction "
                  "with high hazard exposure, risk-penalized Shannon remains a strong high-information risk-aware "
                  "baseline, and risk-augmented Behavioral valuation contributes both nearby high-information points "
                  "and more conservative lower-risk regimes.")


@_claim("behavioral_repeatedly_on_frontier",
        "Risk-augmented Behavioral settings repeatedly appear on the Stage 2 frontier",
        "sec. 7.2, fig. stage2_nondominated", _STAGE2_CAPTION)
def behavioral_repeatedly_on_frontier(data: ClaimData) -> _Finding:
    """Claim 9: a Behavioral risk setting with alpha != 1 is on the Stage 2 frontier in many scenarios."""
    t, freq = data.thresholds, data.frequency2
    beh = freq[[family(m) == "Behavioral risk" and float(data.stage2["alpha"].sel({OBJECTIVE_DIM: m})) != 1
                for m in freq.index]]
    repeated = beh[beh["frequency"] >= t["repeated_frequency"]]
    return _Finding(
        f"Stage 2: ≥ 1 Behavioral setting with α ≠ 1, η > 0 is on the frontier in ≥ {t['repeated_frequency']:.0%} of "
        "the scenarios",
        f"{len(repeated)} settings; " + ", ".join(f"{display_name(m)} {f:.0%}" for m, f in repeated["frequency"].head(5).items()),
        "shown in fig. stage2_nondominated (no numbers given)", len(repeated) > 0,
        {"settings": len(repeated), "max_frequency": beh["frequency"].max() if len(beh) else 0.0})


@_claim("risk_penalized_strong_baseline", "Risk-penalized Shannon remains a strong baseline",
        "sec. 7.2, fig. stage2_nondominated", _STAGE2_CAPTION)
def risk_penalized_strong_baseline(data: ClaimData) -> _Finding:
    """Claim 10: some risk-penalized Shannon setting is on the Stage 2 frontier in many scenarios."""
    t, freq = data.thresholds, data.frequency2
    rpf = freq[[m.startswith("risk_penalized(") for m in freq.index]]
    # No risk-penalized setting in the sweep: it is on no frontier.
    top = rpf["frequency"].max() if len(rpf) else 0.0
    return _Finding(
        f"Stage 2: some risk-penalized Shannon setting is on the frontier in ≥ {t['repeated_frequency']:.0%} of the "
        "scenarios",
        ", ".join(f"{display_name(m)} {f:.0%}" for m, f in rpf["frequency"].items()),
        "shown in fig. stage2_nondominated (no numbers given)", top >= t["repeated_frequency"],
        {"max_frequency": top})


@_claim("stage2_shannon_high_information_high_risk",
        "Stage 2: Shannon achieves high entropy reduction with high hazard exposure", "sec. 7.2, Table 3",
        _STAGE2_TRENDS)
def stage2_shannon_high_information_high_risk(data: ClaimData) -> _Finding:
    """Claim 11: among Table 3's methods, Shannon has the most hazard risk and near the most information."""
    t, p2 = data.thresholds, data.points2
    table3 = list(PAPER_TABLES["stage2"])
    s2 = shannon_reference(p2)
    top2 = p2.loc[table3, "entropy_reduction"].max()
    next_risk = p2.loc[[m for m in table3 if m != "shannon"], "hazard_risk"].max()
    paper = paper_row("stage2", "shannon")
    return _Finding(
        f"Stage 2: among Table 3's methods Shannon has the largest hazard risk and ≥ {t['high_information_fraction']:.0%} "
        "of the largest entropy reduction",
        f"Shannon {s2.entropy_reduction:.2f} nats (max {top2:.2f}), hazard risk {s2.hazard_risk:.2f} (next "
        f"{next_risk:.2f})",
        f"Shannon {paper['entropy_reduction']:.2f} nats (max "
        f"{max(paper_row('stage2', m)['entropy_reduction'] for m in table3):.2f}), hazard risk "
        f"{paper['hazard_risk']:.2f} (next "
        f"{max(paper_row('stage2', m)['hazard_risk'] for m in table3 if m != 'shannon'):.2f})",
        s2.hazard_risk >= p2.loc[table3, "hazard_risk"].max()
        and s2.entropy_reduction >= t["high_information_fraction"] * top2,
        {"shannon_entropy_reduction": s2.entropy_reduction, "max_entropy_reduction": top2,
         "shannon_hazard_risk": s2.hazard_risk, "next_hazard_risk": next_risk})


@_claim("stage2_behavioral_nearby_and_conservative",
        "Stage 2: Behavioral valuation contributes nearby high-information points and more conservative lower-risk "
        "regimes", "sec. 7.2, Table 3", _STAGE2_TRENDS)
def stage2_behavioral_nearby_and_conservative(data: ClaimData) -> _Finding:
    """Claim 12: Beh. risk (1, 2) is near risk-penalized (2)'s entropy; Beh. risk (0.5, 1) has much less risk."""
    t = data.thresholds
    labels = ("behavioral(alpha=1,eta=2)", "behavioral(alpha=0.5,eta=1)", "risk_penalized(eta=2)")
    a, b, r = (data.points2.loc[m] for m in labels)
    near = abs(a.entropy_reduction / r.entropy_reduction - 1)
    lower = b.hazard_risk / r.hazard_risk
    pa, pb, pr = (paper_row("stage2", m) for m in labels)
    return _Finding(
        f"Stage 2: Beh. risk (α=1, η=2) entropy within {t['nearby_fraction']:.0%} of risk-pen. (η=2)'s, and "
        f"Beh. risk (α=0.5, η=1) hazard risk ≤ {t['lower_risk_fraction']:.0%} of risk-pen. (η=2)'s",
        f"{a.entropy_reduction:.2f} vs {r.entropy_reduction:.2f} nats ({near:.1%} apart); hazard risk "
        f"{b.hazard_risk:.2f} vs {r.hazard_risk:.2f} ({lower:.0%})",
        f"{pa['entropy_reduction']:.2f} vs {pr['entropy_reduction']:.2f}; {pb['hazard_risk']:.2f} vs "
        f"{pr['hazard_risk']:.2f} ({pb['hazard_risk'] / pr['hazard_risk']:.0%})",
        near <= t["nearby_fraction"] and lower <= t["lower_risk_fraction"],
        {"entropy_gap": near, "hazard_risk_ratio": lower})


# --------------------------------------------------------------------------- all of them
def evaluate_claims(data: ClaimData, keys=None) -> list:
    """The :class:`Claim` records of the registered claims ``keys`` (default all, in the paper's order)."""
    keys = list(CLAIMS) if keys is None else list(keys)
    unknown = [k for k in keys if k not in CLAIMS]
    if unknown:
        raise InputError(f"claim keys must be among ({', '.join(CLAIMS)}); got {', '.join(unknown)}")
    return [CLAIMS[k](data) for k in keys]


#: The columns of :func:`claims_frame`, from the :class:`Claim` attributes (``claim`` is the statement).
CLAIM_COLUMNS = ("key", "claim", "where", "criterion", "ours", "paper", "verdict", "holds", "quote")


def claims_frame(records) -> pd.DataFrame:
    """Claim records as a table: one row per claim, numbered from 1 (index ``#``), :data:`CLAIM_COLUMNS`."""
    table = pd.DataFrame([{"key": c.key, "claim": c.statement, "where": c.where, "criterion": c.criterion,
                           "ours": c.ours, "paper": c.paper, "verdict": c.verdict, "holds": c.holds, "quote": c.quote}
                          for c in records], columns=list(CLAIM_COLUMNS))
    table.index = pd.RangeIndex(1, len(table) + 1, name="#")
    return table


def paper_claims(stage1, stage2, *, degeneracy=None, regimes=None, **thresholds):
    """Test the paper's qualitative claims (sec. 4, 6.2, 7) on our sweeps.

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The Stage 1 and Stage 2 sweeps (any seeds).
    degeneracy : dict, optional
        Thresholds of :func:`hazardval.analysis.degenerate` (default: each stage's recorded ones).
    regimes : dict, optional
        Fractions of :func:`behavioral_regimes` (default: Stage 1's recorded ones).
    **thresholds
        The numeric criteria (:data:`CLAIM_DEFAULTS`).

    Returns
    -------
    pandas.DataFrame
        One row per claim of :data:`CLAIMS` (:func:`claims_frame`): ``key``, ``claim``,
        ``where`` (in the paper), ``criterion``, ``ours`` (our numbers), ``paper`` (the
        paper's numbers where it reports them), ``verdict`` (``holds`` / ``does not
        hold``), ``holds`` (bool) and ``quote`` (the paper's words).
    """
    data = claim_data(stage1, stage2, degeneracy=degeneracy, regimes=regimes, **thresholds)
    return claims_frame(evaluate_claims(data))


def claims_markdown(claims) -> str:
    """The claims table of :func:`paper_claims` as Markdown, one block per claim."""
    blocks = []
    for number, row in claims.iterrows():
        blocks.append(
            f"**{number}. {row['claim']}** ({row['where']}): **{row['verdict'].upper()}**\n\n"
            f"- *the paper:* “{row['quote']}”\n"
            f"- *criterion:* {row['criterion']}\n- *ours:* {row['ours']}\n- *paper:* {row['paper']}\n")
    return "\n".join(blocks)
