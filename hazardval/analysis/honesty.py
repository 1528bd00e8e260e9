"""How near our numbers are to the paper's, row by row: the report's first table.

For each of Tables 2 and 3: how many of the paper's cells lie within our 95% intervals, the
mean |relative error| of each row, of the table with and without the chance-constrained row,
and what the calibrated profile changes, row by row (:func:`fit_rows`, :func:`fit_sentence`).
"""

from __future__ import annotations

import pandas as pd

from .fit import paper_cells
from .paper import STAGE_NAMES, display_name

#: The row the paper's numbers single out (no reading reproduces it, sec. "The chance-constrained row").
CHANCE_ROW = "chance_constrained(delta=0.35)"


def fit_rows(profiles: dict, *, confidence=0.95, n_boot=1000, seed=0) -> pd.DataFrame:
    """Per profile, table and row: the paper's cells within our intervals and the row's mean |relative error|.

    Parameters
    ----------
    profiles : dict
        ``{profile name: (stage1, stage2)}``: sweeps holding the paper's table objectives
        (the first profile is the reference of the ``change`` column).
    confidence, n_boot, seed
        The bootstrap of the intervals (:func:`hazardval.analysis.fit.paper_cells`).

    Returns
    -------
    pandas.DataFrame
        Index ``(table, row)`` (rows in the paper's order, then ``all rows`` and ``without the
        chance row``); per profile, ``within`` ("k of n" cells) and ``error`` (mean |relative
        error|); ``change`` columns give each later profile's error minus the first's.
    """
    parts, first = {}, None
    for name, sweeps in profiles.items():
        rows = []
        for stage, dataset in zip(("stage1", "stage2"), sweeps):
            cells = paper_cells(dataset, stage, confidence=confidence, n_boot=n_boot, seed=seed)
            table = STAGE_NAMES[stage][1]
            for label, part in cells.groupby("objective", sort=False):
                rows.append((table, display_name(label), part))
            rows.append((table, "all rows", cells))
            if CHANCE_ROW in set(cells["objective"]):
                rows.append((table, "without the chance row", cells[cells["objective"] != CHANCE_ROW]))
        parts[name] = pd.DataFrame(
            {"within": [f"{int((~p['outside']).sum())} of {len(p)}" for _, _, p in rows],
             "error": [float(p["relative_error"].mean()) for _, _, p in rows]},
            index=pd.MultiIndex.from_tuples([(t, r) for t, r, _ in rows], names=["table", "row"]))
        first = first or name
    out = pd.concat(parts, axis=1)
    for name in list(parts)[1:]:
        out[(name, "change")] = out[(name, "error")] - out[(first, "error")]
    return out


def fit_sentence(table: pd.DataFrame, profile: str) -> str:
    """The table's count of cells within our intervals and its errors with and without the chance row, in words."""
    parts = []
    for name in table.index.get_level_values("table").unique():
        rows = table.loc[name]
        inside, _, total = rows.loc["all rows", (profile, "within")].split()
        text = f"{name}: {inside} of its {total} cells lie within our 95% intervals, mean |relative error| " \
               f"{rows.loc['all rows', (profile, 'error')]:.1%}"
        if "without the chance row" in rows.index:
            without = rows.loc["without the chance row", (profile, "error")]
            text += f" ({without:.1%} without the chance-constrained row)"
        parts.append(text)
    return "; ".join(parts) + "."
