"""How well a sweep reproduces the paper's Table 2 or Table 3: per-cell errors with bootstrap CIs.

A *cell* is one (objective, metric) of the paper's table. Its relative error is
``|ours - paper| / paper``; the paper's number is *outside* when it lies outside our
bootstrap interval of the mean. The table's error is the mean relative error over its
cells, with a bootstrap interval from the same stratified resampling of seeds as
:func:`hazardval.analysis.aggregate` (seeds drawn with replacement within each scenario).

Row by row, for the report's first table: how many of the paper's cells lie within our 95%
intervals, the mean |relative error| of each row, of the table with and without the
chance-constrained row, and what the calibrated profile changes (:func:`fit_rows`,
:func:`fit_sentence`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import InputError
from ..experiments.schema import OBJECTIVE_DIM, SCENARIO_DIMS
from ..model.validation import check_int, check_real
from ..paper import COLUMN_TITLES, PAPER_COLUMNS, PAPER_TABLES, STAGE_NAMES, display_name


def _paper(stage):
    if stage not in PAPER_TABLES:
        raise InputError(f"stage must be one of {', '.join(PAPER_TABLES)}; got {stage!r}")
    return PAPER_TABLES[stage], PAPER_COLUMNS


def _runs(dataset, labels, metrics) -> np.ndarray:
    """``(objectives, metrics, scenarios, seeds)`` values of every run."""
    values = []
    for label in labels:
        one = dataset.sel({OBJECTIVE_DIM: label})
        values.append([one[m].transpose(*SCENARIO_DIMS, "seed").values.reshape(-1, dataset.sizes["seed"])
                       for m in metrics])
    return np.array(values)


def paper_cells(dataset, stage=None, *, confidence=0.95, n_boot=2000, seed=0) -> pd.DataFrame:
    """One row per cell of the paper's table that the dataset holds.

    Returns
    -------
    pandas.DataFrame
        Columns ``objective``, ``metric``, ``paper``, ``ours``, ``low``, ``high`` (the bootstrap
        interval of our mean), ``relative_error`` and ``outside`` (the paper's number lies
        outside ``[low, high]``).
    """
    stage = stage or dataset.attrs.get("stage")
    paper, metrics = _paper(stage)
    confidence = check_real("confidence", confidence, low=0.0, high=1.0, low_open=True, high_open=True)
    n_boot = check_int("n_boot", n_boot, low=1)
    labels = [m for m in paper if m in set(dataset[OBJECTIVE_DIM].values)]
    if not labels:
        raise InputError(f"dataset must contain at least one of the paper's objectives: {', '.join(paper)}")
    runs = _runs(dataset, labels, metrics)
    means = runs.mean(axis=(2, 3))
    boot = _bootstrap_means(runs, n_boot, seed)
    tail = (1 - confidence) / 2
    low, high = np.quantile(boot, [tail, 1 - tail], axis=0)
    rows = []
    for i, label in enumerate(labels):
        for j, metric in enumerate(metrics):
            reported = paper[label][j]
            rows.append({"objective": label, "metric": metric, "paper": reported, "ours": means[i, j],
                         "low": low[i, j], "high": high[i, j],
                         "relative_error": abs(means[i, j] - reported) / abs(reported),
                         "outside": not (low[i, j] <= reported <= high[i, j])})
    table = pd.DataFrame(rows)
    table.attrs.update({"stage": stage, "confidence": confidence, "n_boot": n_boot, "seed": seed,
                        "profile": dataset.attrs.get("profile", "defaults")})
    return table


def _bootstrap_means(runs, n_boot, seed) -> np.ndarray:
    """``(n_boot, objectives, metrics)`` means of stratified resamples of seeds within each scenario."""
    rng = np.random.default_rng(seed)
    n_scenarios, n_seeds = runs.shape[2], runs.shape[3]
    out = np.empty((n_boot, runs.shape[0], runs.shape[1]))
    scenario_index = np.arange(n_scenarios)[:, None]
    for b in range(n_boot):
        draw = rng.integers(0, n_seeds, size=(n_scenarios, n_seeds))
        out[b] = runs[:, :, scenario_index, draw].mean(axis=(2, 3))
    return out


def fit_summary(dataset, stage=None, *, confidence=0.95, n_boot=2000, seed=0) -> dict:
    """The table's mean and largest relative error, the mean's bootstrap interval, and the worst cell."""
    stage = stage or dataset.attrs.get("stage")
    paper, metrics = _paper(stage)
    cells = paper_cells(dataset, stage, confidence=confidence, n_boot=n_boot, seed=seed)
    labels = list(dict.fromkeys(cells["objective"]))
    reported = np.array([paper[label] for label in labels])
    boot = _bootstrap_means(_runs(dataset, labels, metrics), n_boot, seed)
    boot_error = (np.abs(boot - reported) / np.abs(reported)).mean(axis=(1, 2))
    tail = (1 - confidence) / 2
    worst = cells.loc[cells["relative_error"].idxmax()]
    return {
        "stage": stage,
        "profile": dataset.attrs.get("profile", "defaults"),
        "cells": len(cells),
        "mean_relative_error": float(cells["relative_error"].mean()),
        "mean_low": float(np.quantile(boot_error, tail)),
        "mean_high": float(np.quantile(boot_error, 1 - tail)),
        "max_relative_error": float(worst["relative_error"]),
        "worst_cell": f"{worst['objective']} / {worst['metric']}",
        "outside": int(cells["outside"].sum()),
    }


def wide_cells(tables: dict) -> pd.DataFrame:
    """Cells of several profiles side by side: ``{profile: paper_cells table}`` -> one row per cell.

    Columns: ``paper``, then per profile ``ours``, ``low``, ``high``, ``relative_error`` and
    ``outside`` (a MultiIndex ``(profile, value)``).
    """
    parts = {}
    paper = None
    for name, cells in tables.items():
        indexed = cells.set_index(["objective", "metric"])
        paper = indexed["paper"] if paper is None else paper
        parts[name] = indexed[["ours", "low", "high", "relative_error", "outside"]]
    joined = pd.concat(parts, axis=1)
    joined.insert(0, ("paper", "paper"), paper)
    return joined


def format_wide_cells(wide: pd.DataFrame, digits=2) -> pd.DataFrame:
    """:func:`wide_cells` as text in the paper's layout: one row per (objective, metric),
    ``paper`` then per profile ``mean [low, high]`` with ``⚑`` where the paper's number lies
    outside the interval, and the relative error."""
    out = pd.DataFrame(index=pd.MultiIndex.from_tuples(
        [(display_name(m), COLUMN_TITLES[c]) for m, c in wide.index], names=["objective", "metric"]))
    out["paper"] = [f"{v:.{digits}f}" for v in wide[("paper", "paper")]]
    for profile in wide.columns.get_level_values(0).unique():
        if profile == "paper":
            continue
        part = wide[profile]
        out[profile] = [f"{o:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]" + (" ⚑" if flag else "")
                        for o, lo, hi, flag in zip(part["ours"], part["low"], part["high"], part["outside"])]
        out[f"{profile} error"] = [f"{e:.0%}" for e in part["relative_error"]]
    return out


# --------------------------------------------------------------------------- row by row: the report's first table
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
        The bootstrap of the intervals (:func:`paper_cells`).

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
