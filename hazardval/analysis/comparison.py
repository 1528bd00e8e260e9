"""Our means beside the paper's Tables 2 and 3.

Apart from :mod:`~hazardval.paper` (the paper's numbers, which
:mod:`~hazardval.analysis.statistics` also reads for its column order and names) so
that the two modules do not import each other.
"""

from __future__ import annotations

import pandas as pd

from ..errors import InputError
from ..experiments.schema import OBJECTIVE_DIM
from ..paper import PAPER_COLUMNS, PAPER_TABLES
from .statistics import aggregate


def compare_with_paper(dataset, stage=None, **aggregate_options):
    """Our means beside the paper's Table 2 (stage1) or Table 3 (stage2), with deltas.

    ``stage`` defaults to the dataset's ``attrs['stage']``; ``aggregate_options`` go to
    :func:`~hazardval.analysis.aggregate`.

    Returns
    -------
    pandas.DataFrame
        Indexed by objective label (the paper's objectives the dataset holds, in the paper's
        order) with columns ``(metric, 'ours' | 'paper' | 'delta' | 'low' | 'high')``;
        ``delta = ours - paper``.
    """
    stage = stage or dataset.attrs.get("stage")
    if stage not in PAPER_TABLES:
        raise InputError(f"stage must be one of {', '.join(PAPER_TABLES)}; got {stage!r}")
    paper = PAPER_TABLES[stage]
    available = set(dataset[OBJECTIVE_DIM].values)
    labels = [m for m in paper if m in available]
    if not labels:
        raise InputError(f"dataset must contain at least one of the paper's objectives: {', '.join(paper)}")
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
    table.index.name = "objective"
    return table


def departures_from_paper(dataset, stage=None, *, include_seeds=False) -> list:
    """The settings the paper states for a stage (its Table 1) that a sweep dataset does not share.

    A comparison with the paper's Table 2 or 3 is like for like only when this is empty
    (``include_seeds=False``): fewer seeds change the intervals, not what the numbers mean.

    Parameters
    ----------
    dataset : xarray.Dataset
        A Stage 1 or Stage 2 sweep.
    stage : str, optional
        ``stage1`` or ``stage2`` (default: the dataset's ``attrs['stage']``).
    include_seeds : bool
        Also list a seed count other than the paper's.

    Returns
    -------
    list of dict
        ``{"setting": words, "key": name, "paper": text, "ours": text}`` per departure, in
        Table 1's order.
    """
    import json

    from ..paper import PAPER_SETTINGS

    stage = stage or dataset.attrs.get("stage")
    if stage not in PAPER_TABLES:
        raise InputError(f"stage must be one of {', '.join(PAPER_TABLES)}; got {stage!r}")
    design = PAPER_SETTINGS[stage]
    params = json.loads(dataset.attrs.get("scenario_parameters", "{}"))
    found = []

    def values(items):
        return ", ".join(f"{float(v):g}" for v in items)  # as the paper writes them: 0.1, 0.05

    def add(key, words_one, words_many, paper, ours):
        if paper != ours:
            found.append({"setting": words_many if "," in ours else words_one, "key": key, "paper": paper,
                          "ours": ours})

    grid = params.get("grid_size")
    if grid is not None:
        add("grid_size", "grid", "grid", f"{PAPER_SETTINGS['grid_size']}×{PAPER_SETTINGS['grid_size']}",
            f"{int(grid)}×{int(grid)}")
    structures = [str(s) for s in dataset["structure"].values]
    names = design["structure_names"]
    if names is not None:
        add("structures", "hazard structure", "hazard structures", ", ".join(names), ", ".join(structures))
    else:
        add("structures", "hazard structures", "hazard structures", f"{design['structures']}", f"{len(structures)}")
    add("densities", "density", "densities", values(design["densities"]), values(dataset["density"].values))
    add("lethalities", "lethality", "lethalities", values(design["lethalities"]),
        values(dataset["lethality"].values))
    for key, words in (("p_tp", "sensor true-positive rate"), ("p_fp", "sensor false-positive rate"),
                       ("malfunction", "malfunction probability")):
        if key in params:
            add(key, words, words, f"{PAPER_SETTINGS[key]:g}", f"{float(params[key]):g}")
    deployments = params.get("deployments")
    if deployments is not None:
        add("deployments", "deployments per run", "deployments per run", f"{PAPER_SETTINGS['deployments']}",
            f"{int(deployments)}")
    if include_seeds:
        add("seeds", "seeds", "seeds", f"{design['seeds']}", f"{dataset.sizes['seed']}")
    return found
