"""Every candidate path of one decision as a table: the planner's path set, for the theory figures.

The planner (:mod:`hazardval.model.planner`) works on arrays; this module turns its
template into a pandas table with the information and risk of each distinct path.
"""

from __future__ import annotations

import numpy as np

from ..model.information import cell_gains, check_prelec
from ..model.planner import check_decision, path_template


def information_column(alpha, beta=1.0) -> str:
    """Column name of the Behavioral information of ``(alpha, beta)``: ``I_B_alpha0p8``.

    No dots, so it is also a valid Vega-Lite field name.
    """
    alpha, beta = check_prelec(alpha, beta)
    name = f"I_B_alpha{alpha:g}" + ("" if beta == 1.0 else f"_beta{beta:g}")
    return name.replace(".", "p").replace("-", "m")


def _entered_sets(template, start, n):
    """``{node: tuple of flat cells}`` of every realised set that stays on the grid."""
    sets = {0: ()}
    for i in range(1, template.n_sets):
        parent = sets.get(int(template.parent[i]))
        r, c = start // n + template.offset[i, 0], start % n + template.offset[i, 1]
        if parent is None or not (0 <= r < n and 0 <= c < n):
            continue
        sets[i] = parent + (int(r * n + c),)
    return {node: cells for node, cells in sets.items() if template.realised(node)}


def candidate_paths(belief, lethality, start, *, horizon=5, connectivity=4, p_tp=0.9, p_fp=0.05,
                    alpha=None, beta=1.0, behavioral=()):
    """Every distinct candidate path from ``start`` with its information and risk.

    One row per distinct set of entered cells (the planner's path set: paths entering
    the same cells have the same information and risk), represented by its first
    action sequence in lexicographic order.

    Parameters
    ----------
    belief, lethality, start, horizon, connectivity, p_tp, p_fp
        As in :func:`hazardval.plan`.
    alpha, beta : float, optional
        Also compute Behavioral information ``I_B`` with Prelec ``w_{alpha,beta}``.
    behavioral : iterable of (alpha, beta), optional
        Also compute ``I_B`` for each pair, in columns named :func:`information_column`.

    Returns
    -------
    pandas.DataFrame
        Columns ``actions`` (comma-joined names), ``sequence_rank`` (lexicographic rank of
        the action sequence, :func:`hazardval.model.planner.sequence_rank`: the planner's tie
        rule prefers the smallest), ``cells`` (tuple of flat indices), ``n_cells``, ``end``,
        ``shannon_information``, ``behavioral_information`` (when ``alpha`` is given), one
        column per ``behavioral`` pair, ``failure_risk`` (eq. failure_risk) and
        ``exposure_risk`` (eq. exposure_risk).
    """
    import pandas as pd

    belief, lethality, start, p_tp, p_fp = check_decision(belief, lethality, start, p_tp, p_fp)
    lethality = lethality.ravel()
    n = belief.shape[0]
    template = path_template(horizon, connectivity)
    flat = np.ascontiguousarray(belief).ravel()
    gain_tables = {"shannon_information": (False, 1.0, 1.0)}
    if alpha is not None:
        alpha, beta = check_prelec(alpha, beta)
        gain_tables["behavioral_information"] = (True, alpha, beta)
    for pair_alpha, pair_beta in behavioral:
        gain_tables[information_column(pair_alpha, pair_beta)] = (True, *check_prelec(pair_alpha, pair_beta))
    gains = {}
    for name, kind in gain_tables.items():
        gains[name] = np.empty(n * n)
        cell_gains(flat, p_tp, p_fp, *kind, gains[name])
    hazard = flat * lethality
    rows = []
    for node, cells in _entered_sets(template, start, n).items():
        idx = np.array(cells, dtype=np.int64)
        row = {
            "actions": ",".join(template.names[a] for a in template.actions(node)),
            "sequence_rank": int(template.rank[node]),
            "cells": cells,
            "n_cells": len(cells),
            "end": template.end_cell(node, start, n),
        }
        for name in gain_tables:
            row[name] = float(gains[name][idx].sum())
        row["failure_risk"] = float(1.0 - np.prod(1.0 - hazard[idx]))
        row["exposure_risk"] = float(hazard[idx].sum())
        rows.append(row)
    return pd.DataFrame(rows)
