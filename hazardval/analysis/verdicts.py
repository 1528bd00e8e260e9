"""Each claim's verdict with its null model and its controls, and the robustness headline.

A claim **holds** only when its criterion holds on its interval *and* it beats its null model
(:mod:`hazardval.analysis.nulls`): Holm-rejected against random relabelings, or, for a claim
about the set of operating points, a decided failure when every objective's runs are
Shannon's. A claim whose criterion holds but does not beat its null *holds, not beyond
chance*. The controls (data-level: :data:`DATA_CONTROLS`; scenario sweeps:
:data:`~hazardval.analysis.claims.CONTROLS`) are reported per claim with their verdicts,
``premise absent`` apart from ``undecidable``; a claim *can fail* when it is a decided failure
on at least one control where its premise holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .claims import CLAIMS, CONTROLS, PREMISE_ABSENT, STATEMENTS, ClaimData, evaluate_claims, implementation_checks
from .nulls import NULL_DEFAULTS, null_results, seed_shuffled

#: The data-level controls: key -> title.
DATA_CONTROLS = {
    "identical": "every objective's runs are Shannon's",
    "seed_shuffle": "seeds shuffled per objective (common random numbers broken)",
}

#: The final verdicts, in the order of the tables.
FINAL_VERDICTS = ("holds", "holds, not beyond chance", "does not hold", "undecidable", "premise absent")


@dataclass(frozen=True)
class Verdict:
    """A claim's verdict with its null model and controls.

    Attributes
    ----------
    number : int
    claim : hazardval.analysis.claims.Claim
    null : hazardval.analysis.nulls.NullResult
    controls : dict
        ``{control title: verdict}`` (data-level and scenario controls).
    final : str
        One of :data:`FINAL_VERDICTS`.
    """

    number: int
    claim: object
    null: object
    controls: dict = field(default_factory=dict, hash=False)

    @property
    def final(self) -> str:
        """The verdict with the null model: :data:`FINAL_VERDICTS`."""
        verdict = self.claim.verdict
        if verdict == "holds" and not self.null.beats_null:
            return "holds, not beyond chance"
        return verdict

    @property
    def can_fail(self) -> bool:
        """Whether it is a decided failure on at least one control (its premise holds there)."""
        return any(v == "does not hold" for v in self.controls.values())


def claim_verdicts(data: ClaimData, *, scenario_controls=None, n_relabelings=NULL_DEFAULTS["n_relabelings"],
                   seed=NULL_DEFAULTS["seed"], alpha=NULL_DEFAULTS["alpha"]) -> list:
    """Every claim of ``data`` with its null model and controls.

    Parameters
    ----------
    data : ClaimData
        Our defaults' sweeps.
    scenario_controls : dict, optional
        ``{control key: ClaimData}`` of sweeps under :data:`~hazardval.analysis.claims.CONTROLS`
        (each with the degeneracy filter it states, :func:`control_claim_data`).
    n_relabelings, seed, alpha
        The relabeling null (:func:`hazardval.analysis.nulls.null_results`); ``seed`` also draws
        the seed shuffle.

    Returns
    -------
    list of Verdict
    """
    nulls = null_results(data, n_relabelings=n_relabelings, seed=seed, alpha=alpha)
    shuffled = evaluate_claims(seed_shuffled(data, np.random.default_rng(seed + 1)))
    controls = {DATA_CONTROLS["identical"]: {k: r.identical_verdict for k, r in nulls.items()},
                DATA_CONTROLS["seed_shuffle"]: {c.key: c.verdict for c in shuffled}}
    for key, control_data in (scenario_controls or {}).items():
        controls[CONTROLS[key].title] = {c.key: c.verdict for c in evaluate_claims(control_data)}
    return [Verdict(number, claim, nulls[claim.key], {title: found[claim.key] for title, found in controls.items()})
            for number, claim in enumerate(evaluate_claims(data), 1)]


def control_claim_data(key, stage1, stage2, **options) -> ClaimData:
    """The claim data of a control's sweeps, with the degeneracy filter it states (off for the blind sensor)."""
    from .claims import claim_data

    degeneracy = CONTROLS[key].degeneracy
    return claim_data(stage1, stage2, **({"degeneracy": dict(degeneracy)} if degeneracy is not None else {}),
                      **options)


def verdicts_frame(verdicts) -> pd.DataFrame:
    """One row per claim: its final verdict, criterion verdict, null model, p-values and each control's verdict."""
    rows = []
    for v in verdicts:
        row = {"claim": v.claim.statement, "verdict": v.final, "criterion": v.claim.verdict, "null": v.null.null,
               "relabelings clearing": f"{v.null.relabelings_clearing} of {v.null.n_relabelings}",
               "p": v.null.p_value, "Holm p": v.null.adjusted_p}
        row.update(v.controls)
        row["can fail"] = v.can_fail
        rows.append(row)
    table = pd.DataFrame(rows, index=pd.RangeIndex(1, len(rows) + 1, name="#"))
    return table


def _number(value):
    return float(value) if value is not None and math.isfinite(value) else None


def verdict_record(v: Verdict) -> dict:
    """One claim as a JSON-ready dict (the ``hazardval claims --json`` entry)."""
    c, n = v.claim, v.null
    return {"number": v.number, "key": c.key, "claim": c.statement, "where": c.where, "verdict": v.final,
            "criterion_verdict": c.verdict, "criterion": c.criterion, "needs": c.fraction, "quote": c.quote,
            "paper": c.paper,
            "tests": [{"name": t.name, "statistic": _number(t.estimate), "interval": [_number(t.low), _number(t.high)],
                       "side": t.side, "margin": t.threshold, "verdict": t.verdict} for t in c.tests],
            "null_model": {"kind": n.null, "relabelings_clearing": n.relabelings_clearing,
                           "n_relabelings": n.n_relabelings, "p_value": n.p_value, "holm_p": _number(n.adjusted_p),
                           "identical_verdict": n.identical_verdict, "beats_null": n.beats_null},
            "controls": [{"control": title, "verdict": verdict} for title, verdict in v.controls.items()],
            "can_fail": v.can_fail}


# --------------------------------------------------------------------------- the command's output
def claims_json(data: ClaimData, verdicts=None) -> str:
    """Every claim and implementation check of ``data`` as JSON (the ``hazardval claims --json`` output).

    Per claim: its verdict (with its null model), each test's statistic, interval and margin,
    the null model with its p-value, and the controls with their verdicts
    (:func:`verdict_record`). ``verdicts`` defaults to
    :func:`claim_verdicts` of ``data`` (data-level controls only).
    """
    import json

    verdicts = claim_verdicts(data) if verdicts is None else verdicts
    checks = [{"key": k.key, "check": k.statement, "passed": k.passed, "compared": list(k.compared)}
              for k in implementation_checks(data)]
    return json.dumps({"confidence": data.confidence, "family_wise_level": NULL_DEFAULTS["alpha"],
                       "multiplicity": "Holm over the claims with the relabeling null",
                       "claims": [verdict_record(v) for v in verdicts], "implementation_checks": checks},
                      ensure_ascii=False, indent=2)


def claims_text(data: ClaimData, verdicts=None) -> str:
    """Every claim's verdict with its criterion, interval, margin, null model and controls, then the checks apart."""
    verdicts = claim_verdicts(data) if verdicts is None else verdicts
    finals = [v.final for v in verdicts]
    lines = [f"{finals.count('holds')} of {len(verdicts)} claims hold beyond chance, "
             f"{finals.count('holds, not beyond chance')} hold but not beyond chance, "
             f"{finals.count('undecidable')} undecidable, {finals.count(PREMISE_ABSENT)} with their premise absent "
             f"({data.confidence:.0%} bootstrap intervals over seeds; Holm over the claims)", ""]
    for v in verdicts:
        c, n = v.claim, v.null
        null = (f"null (relabelings): clears in {n.relabelings_clearing} of {n.n_relabelings}, p = {n.p_value:.3g}, "
                f"Holm p = {n.adjusted_p:.3g}" if n.null == "relabel"
                else f"null (every objective Shannon's): {n.identical_verdict}")
        lines += [f"{v.number}. {c.statement} ({c.where}): {v.final.upper()}",
                  f"   criterion: {c.criterion}", f"   needs: {c.fraction}",
                  *(f"   - {t.text()}" for t in c.tests), f"   {null}",
                  "   controls: " + "; ".join(f"{title}: {verdict}" for title, verdict in v.controls.items()), ""]
    lines.append("Implementation checks (identities of the code, not claims):")
    for k in implementation_checks(data):
        lines.append(f"- {k.statement}: {'passed' if k.passed else 'FAILED'} ({len(k.compared)} compared)")
    return "\n".join(lines)


# --------------------------------------------------------------------------- the headline
def robustness_headline(matrix: pd.DataFrame, readings, can_fail) -> dict:
    """The robustness headline: how many claims hold under every reading, and which of them can fail.

    Parameters
    ----------
    matrix : pandas.DataFrame
        Claims (index: keys) x settings, ``True``/``False``/``None``
        (:func:`hazardval.study.robustness.design_verdicts`).
    readings : list of str
        The columns that are readings (the counterfactuals apart).
    can_fail : dict
        ``{claim key: bool}``: whether the claim fails on a control and beats its null at our
        defaults (:attr:`Verdict.can_fail` and ``beats_null``).

    Returns
    -------
    dict
        ``holding`` (keys holding under every reading), ``can_fail`` (those of them that can
        fail), ``claims`` (M), ``readings`` (their count) and ``sentence``.
    """
    readings = list(readings)
    holding = [k for k in matrix.index if all(matrix.loc[k, r] is True for r in readings)]
    failing = [k for k in holding if can_fail.get(k, False)]
    numbers = {k: i for i, k in enumerate(CLAIMS, 1)}
    named = "; ".join(f"claim {numbers.get(k, '?')} ({STATEMENTS.get(k, k).partition(':')[0]})" for k in failing)
    verb = "holds" if len(holding) == 1 else "hold"
    which = ("none of them can fail" if not failing else "it can fail" if len(holding) == 1 == len(failing)
             else "this one can fail" if len(failing) == 1 else f"these {len(failing)} can fail")
    sentence = (f"{len(holding)} of {len(matrix.index)} claims {verb} under every one of the {len(readings)} readings "
                f"we tried; {which} (a decided failure on a control, and beyond chance against their null model at "
                f"our defaults)" + (f": {named}." if failing else "."))
    return {"holding": holding, "can_fail": failing, "claims": len(matrix.index), "readings": len(readings),
            "sentence": sentence}


# --------------------------------------------------------------------------- power
def seeds_to_decide(test, seeds) -> float:
    """The seeds at which ``test``'s interval would clear its margin, if its estimate stayed and its width shrank as
    1/sqrt(seeds): ``seeds · (half-width / |estimate − margin|)²`` (inf at the margin, NaN when undefined).

    Parameters
    ----------
    test : hazardval.analysis.claims.Criterion
        Decided or not, at ``seeds`` seeds per scenario.
    seeds : int
    """
    if not all(math.isfinite(v) for v in (test.estimate, test.low, test.high)):
        return math.nan
    distance = abs(test.estimate - test.threshold)
    half = (test.high - test.low) / 2
    if distance == 0:
        return math.inf
    return seeds * (half / distance) ** 2


def power_table(records, seeds_stage1, seeds_stage2) -> pd.DataFrame:
    """Per claim test: its estimate, margin, interval and the seeds that would decide it (:func:`seeds_to_decide`).

    ``records`` are :class:`~hazardval.analysis.claims.Claim` of sweeps at ``seeds_stage1`` and
    ``seeds_stage2`` seeds; a test reads the stage its claim names first (Stage 2 claims start
    with "Stage 2", or name it in their premise).
    """
    rows = []
    for number, claim in enumerate(records, 1):
        stage2 = claim.criterion.startswith("Stage 2")
        seeds = seeds_stage2 if stage2 else seeds_stage1
        for t in claim.tests:
            rows.append({"#": number, "test": t.name, "stage": "Stage 2" if stage2 else "Stage 1",
                         "estimate": t.estimate, "margin": f"{t.side} {t.threshold:g}",
                         "interval": f"[{t.low:.3g}, {t.high:.3g}]", "seeds": seeds,
                         "seeds to decide": seeds_to_decide(t, seeds)})
    return pd.DataFrame(rows).set_index("#")


# --------------------------------------------------------------------------- the shipped matrix
#: Columns of the matrix file besides the settings: whether each claim can fail, and the seeds.
CAN_FAIL_COLUMN, SEEDS_COLUMN = "can fail", "seeds (Stage 1/Stage 2)"
#: The prefix of a counterfactual's column in the matrix file (not a reading: not counted).
COUNTERFACTUAL_PREFIX = "counterfactual: "


def matrix_file_frame(matrix: pd.DataFrame, kinds: dict, can_fail: dict) -> pd.DataFrame:
    """The claims x settings matrix as the calibration page writes it (``claims_robustness.csv``).

    ``kinds`` maps each setting to its kind (:data:`hazardval.study.robustness.KINDS`); a
    counterfactual's column is prefixed :data:`COUNTERFACTUAL_PREFIX`; ``can_fail`` (per claim key)
    and the seeds (``matrix.attrs``) are two more columns.
    """
    out = matrix.rename(columns={label: COUNTERFACTUAL_PREFIX + label for label in matrix.columns
                                 if kinds.get(label) == "counterfactual"}).copy()
    out[CAN_FAIL_COLUMN] = [bool(can_fail.get(key, False)) for key in out.index]
    out[SEEDS_COLUMN] = f"{matrix.attrs.get('seeds_stage1')}/{matrix.attrs.get('seeds_stage2')}"
    out.index.name = "claim"
    return out


def headline_from_csv(path) -> str:
    """The robustness headline of a matrix file (:func:`matrix_file_frame`), with the seeds it was measured at."""
    table = pd.read_csv(path, index_col=0, dtype=str, keep_default_na=False)
    seeds = table[SEEDS_COLUMN].iloc[0] if len(table) else "?"
    readings = [c for c in table.columns if c not in (CAN_FAIL_COLUMN, SEEDS_COLUMN)
                and not c.startswith(COUNTERFACTUAL_PREFIX)]
    values = {"True": True, "False": False}
    matrix = table[readings].apply(lambda column: column.map(lambda v: values.get(v))).astype(object)
    can_fail = {key: table.loc[key, CAN_FAIL_COLUMN] == "True" for key in table.index}
    found = robustness_headline(matrix, readings, can_fail)
    stage1, _, stage2 = seeds.partition("/")
    return (found["sentence"] + f" (Stage 1 at {stage1} seeds per structure, Stage 2 at {stage2} per scenario, on "
            "seeds no search saw.)")
