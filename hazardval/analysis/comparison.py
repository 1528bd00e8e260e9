"""Our means beside the paper's Tables 2 and 3.

Apart from :mod:`~hazardval.analysis.paper` (the paper's numbers, which
:mod:`~hazardval.analysis.statistics` also reads for its column order and names) so
that the two modules do not import each other.
"""

from __future__ import annotations

import pandas as pd

from ..errors import InputError
from ..experiments.schema import OBJECTIVE_DIM
from .paper import PAPER_COLUMNS, PAPER_TABLES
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

