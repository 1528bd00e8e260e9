"""Objectives run beside a finished sweep, with common random numbers, and merged into it.

Every run depends only on its scenario, objective and seed (:mod:`hazardval.experiments.sweep`),
so running only the new objectives on the sweep's own scenarios and seeds and concatenating
them along the objectives gives the dataset a joint sweep would (``tests/test_own_objective.py``
checks it bit for bit). The explorer's denser (α, η) grid and the chapter "Bring your own
objective" use it.
"""

from __future__ import annotations

from ..errors import InputError
from ..model.objectives import parse_objective


def run_beside(dataset, labels, *, workers=None, scheduler=None, progress=False, what="the new objectives"):
    """``dataset`` with the objectives of ``labels`` it lacks, run on its scenarios and seeds.

    Parameters
    ----------
    dataset : xarray.Dataset
        A sweep (its ``stage`` attribute and recorded settings say how it was run).
    labels : sequence of str
        Objective labels; those the sweep holds (under their canonical label) are not run again.
    workers, scheduler, progress
        As in :func:`hazardval.experiments.run_sweep`.
    what : str
        What the runs are, for the message of a sweep whose settings cannot be repeated.

    Returns
    -------
    xarray.Dataset
        The sweep's runs, then the new ones, along the objectives (``dataset`` itself when
        nothing is new).
    """
    import xarray as xr

    from .schema import OBJECTIVE_DIM, scenario_parameters
    from .stages import stage
    from .sweep import run_sweep

    have = set(map(str, dataset[OBJECTIVE_DIM].values))
    missing = list(dict.fromkeys(label for label in (parse_objective(m).label for m in labels) if label not in have))
    if not missing:
        return dataset
    # The new runs meet exactly the sweep's scenarios: its recorded settings and its facets,
    # not the stage's defaults (a rerun with another horizon or density stays one scenario set).
    recorded = scenario_parameters(dataset)
    facets = {"structure", "density", "lethality"}
    definition = stage(str(dataset.attrs.get("stage", "stage1")), objectives=missing,
                       seeds=tuple(int(s) for s in dataset["seed"].values),
                       structures=[str(s) for s in dataset["structure"].values],
                       densities=[float(d) for d in dataset["density"].values],
                       lethalities=[float(v) for v in dataset["lethality"].values],
                       scenario={key: value for key, value in recorded.items() if key not in facets})
    extra = run_sweep(definition, workers=workers, scheduler=scheduler, progress=progress)
    if scenario_parameters(extra) != recorded:
        raise InputError(f"{what} would not share the sweep's scenario settings; rerun its stage with them instead")
    return xr.concat([dataset, extra], dim=OBJECTIVE_DIM, data_vars="minimal", coords="minimal",
                     compat="override", join="override", combine_attrs="override")
