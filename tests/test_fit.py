"""Per-cell errors against the paper's tables, checked by hand on a real small sweep."""

from __future__ import annotations

import numpy as np
import pytest

from hazardval.paper import PAPER_TABLES
from hazardval.study.fit import fit_summary, paper_cells, wide_cells
from hazardval.experiments import run_sweep, stage

METRICS = ("entropy_reduction", "hazard_risk", "total_risk", "losses", "hazard_losses", "malfunction_losses")


@pytest.fixture(scope="module")
def stage1():
    return run_sweep(stage("stage1", seeds=4, objectives=list(PAPER_TABLES["stage1"])), workers=1, progress=False)


def test_cells_are_plain_means_against_the_papers_numbers(stage1):
    cells = paper_cells(stage1, n_boot=200)
    assert len(cells) == 30
    for _, row in cells.iterrows():
        runs = stage1[row["metric"]].sel(objective=row["objective"]).values
        paper = PAPER_TABLES["stage1"][row["objective"]][METRICS.index(row["metric"])]
        assert row["ours"] == pytest.approx(runs.mean(), abs=1e-12)
        assert row["paper"] == paper
        assert row["relative_error"] == pytest.approx(abs(runs.mean() - paper) / paper)
        assert runs.min() <= row["low"] <= row["ours"] + 1e-12 and row["ours"] - 1e-12 <= row["high"] <= runs.max()
        assert row["outside"] == (not row["low"] <= paper <= row["high"])


def test_constant_runs_give_a_zero_width_interval(stage1):
    constant = stage1.copy(deep=True)
    for metric in METRICS:
        constant[metric][:] = 3.0
    cells = paper_cells(constant, n_boot=50)
    assert (cells["low"] == 3.0).all() and (cells["high"] == 3.0).all()
    summary = fit_summary(constant, n_boot=50)
    expected = np.mean([abs(3.0 - p) / p for row in PAPER_TABLES["stage1"].values() for p in row])
    assert summary["mean_relative_error"] == pytest.approx(expected)
    assert summary["mean_low"] == pytest.approx(expected) and summary["mean_high"] == pytest.approx(expected)


def test_summary_and_wide_layout(stage1):
    summary = fit_summary(stage1, n_boot=200)
    cells = paper_cells(stage1, n_boot=200)
    assert summary["mean_relative_error"] == pytest.approx(cells["relative_error"].mean())
    assert summary["max_relative_error"] == pytest.approx(cells["relative_error"].max())
    assert summary["mean_low"] <= summary["mean_high"]
    assert summary["outside"] == int(cells["outside"].sum())
    wide = wide_cells({"defaults": cells, "again": cells})
    assert list(wide.columns.get_level_values(0).unique()) == ["paper", "defaults", "again"]
    assert len(wide) == 30
