"""The paper's claims under negative controls: the sweeps that make the controls' datasets.

Each negative control (:data:`hazardval.analysis.claims.CONTROLS`) is a change of the stages'
settings under which the paper's claims should fail; :func:`control_sweeps` runs Stage 1 and
Stage 2 under our defaults and under each, and :func:`hazardval.analysis.report.claims_matrix`
reads their verdicts.
"""

from __future__ import annotations

from ..analysis.claims import CONTROLS
from ..errors import InputError
from ..experiments.stages import stage
from ..experiments.sweep import run_sweep
from ..model.validation import check_int

#: The name of our defaults' sweeps (the first column of :func:`hazardval.analysis.report.claims_matrix`).
DEFAULTS_COLUMN = "our defaults"


def check_control_seeds(seeds_stage1, seeds_stage2, *, names=("seeds_stage1", "seeds_stage2")) -> tuple:
    """The seeds of the control sweeps, each at least 2 (the claims' bootstrap resamples seeds within a
    scenario); ``names`` are the parameters the one-line error names."""
    return tuple(check_int(name, value, low=2) for name, value in zip(names, (seeds_stage1, seeds_stage2)))


def control_sweeps(seeds_stage1=10, seeds_stage2=5, *, controls=None, defaults=True, workers=None,
                   progress=False) -> dict:
    """Stage 1 and Stage 2 sweeps under our defaults and under each negative control.

    Parameters
    ----------
    seeds_stage1, seeds_stage2 : int
        Seeds of every sweep (small is enough for the controls: their claims are
        undefined or far from their margins).
    controls : list of str, optional
        Keys of :data:`~hazardval.analysis.claims.CONTROLS` (default: all).
    defaults : bool, default True
        Also sweep our defaults (at the same seeds).
    workers, progress
        As in :func:`hazardval.experiments.run_sweep`.

    Returns
    -------
    dict
        ``{setting: (stage1, stage2)}``: :data:`DEFAULTS_COLUMN` first, then each control's key.
    """
    seeds = dict(zip(("stage1", "stage2"), check_control_seeds(seeds_stage1, seeds_stage2)))
    keys = list(CONTROLS) if controls is None else list(controls)
    unknown = [k for k in keys if k not in CONTROLS]
    if unknown:
        raise InputError(f"controls must be among ({', '.join(CONTROLS)}); got {', '.join(unknown)}")
    changes = {**({DEFAULTS_COLUMN: {}} if defaults else {}), **{k: dict(CONTROLS[k].changes) for k in keys}}
    return {name: tuple(run_sweep(stage(st, seeds=seeds[st], **change), workers=workers, progress=progress)
                        for st in ("stage1", "stage2"))
            for name, change in changes.items()}
