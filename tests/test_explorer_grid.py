"""The explorer's denser (alpha, eta) grid runs the new settings in the sweep's own scenarios."""

import numpy as np

from hazardval.book.explorer import with_denser_grid
from hazardval.experiments import run_sweep, stage

# A rerun's settings, not the stage's defaults: another density, horizon and deployment count.
SCENARIO = {"horizon": 4, "deployments": 5}


def _sweep(objectives):
    return run_sweep(stage("stage1", seeds=2, objectives=objectives, densities=[0.2], scenario=SCENARIO),
                     workers=1, progress=False)


def test_denser_grid_runs_the_new_settings_in_the_sweep_scenarios():
    dataset = _sweep(["shannon", "behavioral(alpha=0.8,eta=2)"])
    merged = with_denser_grid(dataset, alphas=[0.8, 0.7], etas=[2.0], workers=1)
    labels = list(map(str, merged["objective"].values))
    # the existing (0.8, 2) is found under its canonical label, not run again
    assert labels == ["shannon", "behavioral(alpha=0.8,eta=2)", "behavioral(alpha=0.7,eta=2)"]
    direct = _sweep(["behavioral(alpha=0.7,eta=2)"])
    for metric in ("entropy_reduction", "hazard_risk", "losses"):
        np.testing.assert_array_equal(merged[metric].sel(objective="behavioral(alpha=0.7,eta=2)").values,
                                      direct[metric].sel(objective="behavioral(alpha=0.7,eta=2)").values)


def test_no_new_setting_returns_the_sweep_itself():
    dataset = _sweep(["behavioral(alpha=0.8,eta=2)"])
    assert with_denser_grid(dataset, alphas=[0.8], etas=[2.0]) is dataset
