"""The explorer's sliders in a real browser (slow tier).

Every slider of the Stage 1 explorer has a finite range from the data (min, max, step) that
holds its value; dragged with the mouse, it stops on a value that was run (by default a denser
(α, η) grid than the sweep's, run by the page beside it), and the chart marks that objective with
its means, which agree with the page's dataset (the Stage 1 sweep with the denser grid's runs).
"""

from __future__ import annotations

import math

import pytest

import browser  # tests/browser.py

pytestmark = pytest.mark.slow

CHART = "hazardval-chart-explorer_stage1"


def _ran(dataset, key):
    return sorted({round(float(v), 10) for v in dataset[key].values if math.isfinite(float(v))})


def test_the_spec_sliders_are_finite_and_hold_their_value():
    import numpy as np
    import pandas as pd

    from hazardval.book.explorer import slider_grid, snap

    grid = slider_grid(pd.Series([np.nan, 0.3, 0.5, 0.65, 0.8, 1.0, 1.25, 1.5, 2.0, np.nan]))
    assert grid == {"values": [0.3, 0.5, 0.65, 0.8, 1.0, 1.25, 1.5, 2.0], "min": 0.3, "max": 2.0, "step": 0.05}
    assert slider_grid(pd.Series([0, 0.25, 0.5, 1, 2, 4, 8]))["step"] == 0.25
    assert slider_grid(pd.Series([np.nan]))["max"] > slider_grid(pd.Series([np.nan]))["min"]
    assert snap(0.7, grid["values"]) == 0.65 and snap(9, grid["values"]) == 2.0
    # The explorer's default grid (its parameters alphas and etas): every value a position of its slider.
    from hazardval.book.pipeline import ExplorerParameters

    defaults = ExplorerParameters().values()
    for key, step in (("alphas", 0.05), ("etas", 0.25)):
        dense = slider_grid(pd.Series(defaults[key]))
        assert dense["step"] == step and dense["values"] == sorted(defaults[key]), (key, dense)
        positions = [(v - dense["min"]) / dense["step"] for v in dense["values"]]
        assert all(abs(p - round(p)) < 1e-9 for p in positions), (key, positions)


def test_dragging_each_slider_marks_a_run_objective_with_the_datasets_numbers(quick_book):
    browser.require_chromium()
    import numpy as np

    from hazardval.paper import display_name
    from hazardval.book.paper_tables import rounded
    from hazardval.experiments import load_dataset
    from hazardval.model.objectives import make_objective

    root, html = quick_book
    sweep = load_dataset(root / "book" / "data" / "stage1.nc")
    stage1 = load_dataset(root / "book" / "data" / "explorer_stage1.nc")  # the sweep and the denser grid's runs
    # By default the sliders run over a denser (alpha, eta) grid than the sweep's, run on its worlds and seeds:
    # the sweep's runs are in it unchanged.
    for key in ("alpha", "eta"):
        assert set(_ran(sweep, key)) < set(_ran(stage1, key)), key
    for label in map(str, sweep.objective.values):
        assert np.array_equal(stage1["entropy_reduction"].sel(objective=label).values,
                              sweep["entropy_reduction"].sel(objective=label).values), label
    drags = [(None, "alpha_pick", 0.95), (None, "alpha_pick", 0.1), (None, "eta_pick", 0.6),
             ("Chance-constrained Shannon", "delta_pick", 0.8), ("Risk-penalized Shannon", "eta_pick", 0.05)]
    results = browser.drag_sliders(html, "07_explorer.html", CHART, drags)
    for (family, name, _), seen in zip(drags, results):
        for slider in seen["sliders"] + seen["after"]:
            low, high, step, value = (float(slider[k]) for k in ("min", "max", "step", "value"))
            assert all(math.isfinite(v) for v in (low, high, step)) and low < high and step > 0, slider
            assert low <= value <= high, slider
        after = {s["name"]: float(s["value"]) for s in seen["after"]}
        key = {"alpha_pick": "alpha", "eta_pick": "eta", "delta_pick": "delta"}[name]
        ran = _ran(stage1, key)
        assert round(after[name], 10) in ran, (name, after[name], ran)  # snapped to the grid that was run
        if family == "Chance-constrained Shannon":
            label = make_objective("chance_constrained", delta=after["delta_pick"]).label
        elif family == "Risk-penalized Shannon":
            etas = _ran(stage1.sel(objective=[o for o in stage1.objective.values if o.startswith("risk_pen")]), "eta")
            label = make_objective("risk_penalized", eta=min(etas, key=lambda e: abs(e - after["eta_pick"]))).label
        else:
            label = make_objective("behavioral", alpha=after["alpha_pick"], eta=after["eta_pick"]).label
        assert label in stage1.objective.values, label
        text = seen["text"]
        assert display_name(label) in text, (label, text[:300])
        mean = float(stage1["entropy_reduction"].sel(objective=label).mean())
        risk = float(stage1["hazard_risk"].sel(objective=label).mean())
        assert f"{rounded(mean)} [" in text and f"{rounded(risk)} [" in text, (label, mean, risk, text[:400])
        if name != "eta_pick" or family is not None:
            assert seen["text"] != seen["before_text"] or after[name] == float(
                next(s for s in seen["sliders"] if s["name"] == name)["value"])
    assert results[0]["text"] != results[1]["text"]  # a drag changes the chart
