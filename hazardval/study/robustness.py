"""Robustness of the paper's claims over a designed set of readings of what it leaves unstated.

The design, stated before any number:

1. our defaults;
2. each reading switched alone to each of its other values (a switch that is inert under
   our defaults, :func:`hazardval.study.calibration.inert_readings`, is listed, not run:
   its runs are our defaults' runs);
3. the calibrated profile;
4. the pairs among the readings that move Table 2 most: the ``pairs_of`` readings whose
   single switch changes Table 2's mean error most, two at a time, each at the value that
   moved it most;
5. apart, as counterfactuals and not readings: each setting of
   :data:`~hazardval.study.calibration.COUNTERFACTUALS` (they contradict Eq. (14)).

Every setting meets the same worlds and luck (the random keys leave the readings out). For
each: its Table 2 errors (Stage 1, the Table 2 objectives) and Table 3 errors (Stage 2) on seeds
no search saw, and every claim's verdict (:func:`hazardval.analysis.claims.evaluate_claims`)
on Stage 1 and Stage 2 sweeps of all the objectives.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd

from .calibration import (
    COUNTERFACTUALS,
    TABLE2,
    TABLE2_COLUMNS,
    UNSEEN_FIRST_SEED,
    evaluate_settings,
    inert_readings,
    run_sweeps,
    search_space,
    defaults_setting,
    table2_cells,
)
from ..experiments.stages import stage
from ..model.scenario import READINGS
from ..model.validation import check_int
from ..analysis.claims import BOOTSTRAP_DEFAULTS

#: The label of our defaults in the design.
DEFAULTS = "our defaults"
#: The kinds of design settings, in the order the design lists them.
KINDS = ("defaults", "single", "calibrated", "pair", "counterfactual")


def _label(changes: dict) -> str:
    return DEFAULTS if not changes else " + ".join(f"{name}={value}" for name, value in changes.items())


def single_switches() -> tuple:
    """Each searched reading (and the prior) switched alone from our defaults to each other value.

    Returns
    -------
    (dict, dict)
        ``{label: changes}`` of the switches that can change a run, and ``{label: why}`` of
        those that are inert under our defaults' other readings.
    """
    defaults = defaults_setting()
    live, inert = {}, {}
    for name, choices in search_space().items():
        if name not in READINGS and name != "prior":
            continue  # a shape: our own knob, not a reading (the calibrated profile moves them)
        for value in choices:
            if str(value) == str(defaults[name]):
                continue
            changes = {name: value}
            why = inert_readings({**defaults, **changes}).get(name)
            (inert if why else live)[_label(changes)] = why or changes
    return live, inert


def table2_effects(settings: dict, *, seeds=100, first_seed=UNSEEN_FIRST_SEED, engine) -> "xr.Dataset":
    """Table 2 means and errors of each setting of ``settings`` (``{label: changes from our defaults}``).

    Returns
    -------
    xarray.Dataset
        ``means``, ``relative_error`` (``variant x row x column``) and ``mean_relative_error``;
        the variant of our defaults is named ``"as is"`` (the charts' baseline).
    """
    import xarray as xr

    seeds = check_int("seeds", seeds, low=1)
    labels = ["as is" if label == DEFAULTS else label for label in settings]
    found = evaluate_settings(dict(zip(labels, settings.values())), seeds, first_seed=first_seed, engine=engine)
    means = np.stack([found[label] for label in labels])
    errors = table2_cells(means)
    return xr.Dataset(
        {"means": (("variant", "row", "column"), means, {"long_name": "mean of the Table 2 cell", "units": "1"}),
         "relative_error": (("variant", "row", "column"), errors, {"long_name": "|ours - paper| / paper", "units": "1"}),
         "mean_relative_error": (("variant",), errors.mean(axis=(1, 2)),
                                 {"long_name": "mean |relative error| over Table 2", "units": "1"})},
        coords={"variant": labels, "row": list(TABLE2), "column": list(TABLE2_COLUMNS)},
        attrs={"seeds": seeds, "first_seed": first_seed})


def strongest_pairs(effects, singles: dict, pairs_of=4) -> dict:
    """The pairs among the ``pairs_of`` readings whose single switch moves Table 2's mean error most.

    Each reading enters at the value whose switch moved the error most; a pair in which one
    reading is inert under the other is left out. Returns ``{label: changes}``.
    """
    pairs_of = check_int("pairs_of", pairs_of, low=1)
    base = float(effects["mean_relative_error"].sel(variant="as is"))
    moved = {}
    for label, changes in singles.items():
        (name, value), = changes.items()
        shift = abs(float(effects["mean_relative_error"].sel(variant=label)) - base)
        if name not in moved or shift > moved[name][1]:
            moved[name] = (value, shift)
    strongest = sorted(moved, key=lambda name: (-moved[name][1], name))[:pairs_of]
    out = {}
    for a, b in itertools.combinations(strongest, 2):
        changes = {a: moved[a][0], b: moved[b][0]}
        if not set(changes) & set(inert_readings({**defaults_setting(), **changes})):
            out[_label(changes)] = changes
    return out


def design(effects, singles: dict, calibrated: dict, *, pairs_of=4) -> pd.DataFrame:
    """The designed settings: one row each, ``label``, ``kind`` (:data:`KINDS`) and ``changes``
    (the Scenario keywords that differ from our defaults)."""
    rows = [(DEFAULTS, "defaults", {})]
    rows += [(label, "single", changes) for label, changes in singles.items()]
    rows.append(("calibrated profile", "calibrated", dict(calibrated)))
    rows += [(label, "pair", changes) for label, changes in strongest_pairs(effects, singles, pairs_of).items()]
    rows += [(_label({name: value}), "counterfactual", {name: value}) for name, value in COUNTERFACTUALS.items()]
    return pd.DataFrame(rows, columns=["label", "kind", "changes"]).set_index("label")


def design_verdicts(settings: pd.DataFrame, *, seeds_stage1=50, seeds_stage2=20, first_seed=UNSEEN_FIRST_SEED,
                   n_boot=BOOTSTRAP_DEFAULTS["n_boot"], confidence=BOOTSTRAP_DEFAULTS["confidence"], engine,
                   progress=False, keep=()) -> tuple:
    """Every claim's verdict, and the Table 3 error, under each designed setting.

    Parameters
    ----------
    settings : pandas.DataFrame
        :func:`design`'s table.
    seeds_stage1, seeds_stage2 : int
        Seeds of the Stage 1 (all 68 objectives) and Stage 2 (all 20 objectives, 36 scenarios)
        sweeps run under each setting, from ``first_seed`` on.
    n_boot, confidence
        The bootstrap of the claims' intervals (:func:`hazardval.analysis.claims.claim_data`).
    engine : hazardval.study.calibration.Engine
        Where the runs go (every setting's sweeps share it).
    keep : tuple of str
        Settings whose ``(stage1, stage2)`` sweeps are returned too (e.g. our defaults', for
        the null models of :mod:`hazardval.analysis.nulls`).

    Returns
    -------
    (pandas.DataFrame, pandas.Series) or (pandas.DataFrame, pandas.Series, dict)
        The claims x settings matrix (``True``/``False``/``None`` for undecided or premise
        absent; rows in the claims' order, columns in the design's order), each setting's
        Table 3 mean relative error, and with ``keep`` the kept sweeps ``{label: (stage1, stage2)}``.
    """
    from ..analysis.claims import claim_data, evaluate_claims
    from .fit import fit_summary

    seeds_stage1 = check_int("seeds_stage1", seeds_stage1, low=2)
    seeds_stage2 = check_int("seeds_stage2", seeds_stage2, low=2)
    sweeps = {}
    for label, row in settings.iterrows():
        for name, count in (("stage1", seeds_stage1), ("stage2", seeds_stage2)):
            sweeps[label, name] = stage(name, scenario=dict(row["changes"]),
                                        seeds=tuple(range(first_seed, first_seed + count)))
    datasets = run_sweeps(sweeps, engine=engine, progress=progress, desc="robustness")
    verdicts, table3 = {}, {}
    for label in settings.index:
        records = evaluate_claims(claim_data(datasets[label, "stage1"], datasets[label, "stage2"], n_boot=n_boot,
                                             confidence=confidence))
        verdicts[label] = {record.key: record.holds for record in records}
        table3[label] = fit_summary(datasets[label, "stage2"], "stage2", n_boot=1)["mean_relative_error"]
    matrix = pd.DataFrame(verdicts).astype(object)
    matrix = matrix.where(matrix.notna(), None)
    matrix.attrs.update({"seeds_stage1": seeds_stage1, "seeds_stage2": seeds_stage2, "first_seed": first_seed,
                         "n_boot": n_boot, "confidence": confidence})
    found = matrix, pd.Series(table3, name="table3_error")
    if keep:
        found += ({label: (datasets[label, "stage1"], datasets[label, "stage2"]) for label in keep},)
    return found


def robustness_summary(matrix: pd.DataFrame, settings: pd.DataFrame) -> pd.DataFrame:
    """Per claim, over the readings of the design (the counterfactuals apart): how many settings
    it holds, fails and is undecided under, and the fraction of the readings under which it holds."""
    readings = [label for label in matrix.columns if settings.loc[label, "kind"] != "counterfactual"]
    part = matrix[readings]
    summary = pd.DataFrame({
        "settings": len(readings),
        "holds": (part == True).sum(axis=1),  # noqa: E712 - None is neither
        "fails": (part == False).sum(axis=1),  # noqa: E712
    })
    summary["undecided"] = summary["settings"] - summary["holds"] - summary["fails"]
    summary["fraction holding"] = summary["holds"] / summary["settings"]
    return summary
