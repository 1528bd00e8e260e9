"""Robustness of the paper's claims across plausible readings of what it leaves unstated.

Each claim of :mod:`hazardval.analysis.claims` is evaluated on Stage 1 and Stage 2 sweeps
run under every setting whose Table 2 error is near the best one
(:func:`hazardval.experiments.calibration.near_best`); a claim is robust when it holds
under most of them.
"""

from __future__ import annotations

import pandas as pd

from ..experiments.calibration import near_best, setting_of
from ..experiments.stages import stage
from ..experiments.sweep import run_sweep
from ..model.validation import check_int
from .claims import CLAIMS, claim_data, evaluate_claims


def claims_robustness(calibration, *, factor=1.5, max_settings=24, seeds_stage1=20, seeds_stage2=10,
                      workers=None, scheduler=None, progress=False) -> pd.DataFrame:
    """Whether each claim holds under each near-best setting of a calibration.

    Parameters
    ----------
    calibration : xarray.Dataset
        A :func:`hazardval.experiments.calibrate` dataset.
    factor, max_settings
        Which settings: those within ``factor`` times the best Table 2 error, at most
        ``max_settings`` spread over them (:func:`~hazardval.experiments.calibration.near_best`).
    seeds_stage1, seeds_stage2 : int
        Seeds of the sweeps run under each setting (fewer than the paper's 100 and 50, to
        keep the check to minutes; the claims compare means far apart relative to their
        spread at these sizes).
    workers, scheduler, progress
        As in :func:`hazardval.experiments.run_sweep`.

    Returns
    -------
    pandas.DataFrame
        One row per (trial, claim): ``trial``, ``table2_error``, ``claim``, ``holds``.
    """
    seeds_stage1 = check_int("seeds_stage1", seeds_stage1, low=2)
    seeds_stage2 = check_int("seeds_stage2", seeds_stage2, low=2)
    rows = []
    for trial in near_best(calibration, factor=factor, max_settings=max_settings):
        setting = setting_of(calibration, trial)
        sweeps = [run_sweep(stage(name, seeds=seeds, scenario=setting), workers=workers, scheduler=scheduler,
                            progress=progress)
                  for name, seeds in (("stage1", seeds_stage1), ("stage2", seeds_stage2))]
        error = float(calibration["mean_relative_error"].sel(trial=trial))
        for record in evaluate_claims(claim_data(*sweeps)):
            rows.append({"trial": trial, "table2_error": error, "claim": record.key, "holds": bool(record.holds)})
    table = pd.DataFrame(rows)
    table.attrs.update({"factor": factor, "max_settings": max_settings, "seeds_stage1": seeds_stage1,
                        "seeds_stage2": seeds_stage2})
    return table


def robustness_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per claim, in the paper's order: the settings evaluated and the fraction where it holds."""
    summary = table.groupby("claim", sort=False)["holds"].agg(settings="size", holds="sum")
    summary["fraction"] = summary["holds"] / summary["settings"]
    return summary.reindex([key for key in CLAIMS if key in summary.index])
