"""The calibration search: its objective against an independent sweep, determinism, resume, profiles."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

import hazardval as hv
from hazardval.experiments.checkpoint import CheckpointStore
from hazardval.study import calibration
from hazardval.experiments import profiles, run_sweep, stage
from hazardval.study.calibration import TABLE2, TABLE2_COLUMNS, calibrate, defaults_setting

SMALL = dict(budget=6, seeds=3, batch=3, validate=2)


@pytest.fixture(scope="module")
def small_run():
    return calibrate(**SMALL, workers=1, progress=False)


def test_first_setting_is_the_spec_and_its_error_is_the_paper_comparison(small_run):
    ds = small_run
    first = ds.isel(trial=0)
    for name, value in defaults_setting().items():
        assert str(first[name].values) == str(value) or float(first[name]) == pytest.approx(value), name
    # Independent: the same runs through the ordinary sweep, means by plain numpy, errors by hand.
    sweep = stage("stage1", seeds=3, objectives=list(TABLE2))
    plain = run_sweep(sweep, workers=1, progress=False)
    for r, label in enumerate(TABLE2):
        for c, metric in enumerate(TABLE2_COLUMNS):
            ours = plain[metric].sel(objective=label).values.mean()
            paper = TABLE2[label][c]
            assert float(first.means[r, c]) == pytest.approx(ours, abs=1e-12)
            assert float(first.relative_error[r, c]) == pytest.approx(abs(ours - paper) / paper, abs=1e-12)
    assert float(first.mean_relative_error) == pytest.approx(float(first.relative_error.mean()))


def test_table2_is_the_papers(small_run):
    # The paper's Table 2 (Stage 1), restated from the SPEC's list of reported numbers.
    assert TABLE2["shannon"] == (41.72, 30.96, 33.00, 21.21, 14.62, 7.36)
    assert TABLE2["chance_constrained(delta=0.35)"] == (8.18, 5.20, 13.07, 9.96, 1.27, 8.76)
    np.testing.assert_array_equal(small_run.paper.values, np.array(list(TABLE2.values())))


def test_every_setting_is_a_valid_scenario_and_all_differ(small_run):
    ds = small_run
    assert ds.sizes["trial"] == SMALL["budget"]
    seen = set()
    for t in range(ds.sizes["trial"]):
        setting = {name: ds[name].values[t].item() for name in calibration.search_space()}
        seen.add(json.dumps(setting, sort_keys=True, default=str))
    assert len(seen) == SMALL["budget"]
    best = json.loads(ds.attrs["best_setting"])
    hv.Scenario(**best)  # a usable scenario
    # The search's best two are validated on fresh seeds 3..5, and the best there is the result.
    ranked = [int(t) for t in ds.trial[np.argsort(ds.mean_relative_error.values, kind="stable")][:2]]
    assert sorted(int(t) for t in ds.trial[np.isfinite(ds.validation_error.values)]) == sorted(ranked)
    assert ds.attrs["best_trial"] == min(ranked, key=lambda t: float(ds.validation_error.sel(trial=t)))
    assert ds.attrs["search_best_trial"] == ranked[0]
    fresh = run_sweep(stage("stage1", seeds=(3, 4, 5), objectives=list(TABLE2),
                            scenario=calibration.setting_of(ds, ranked[0])), workers=1, progress=False)
    np.testing.assert_allclose(ds.validation_means.sel(trial=ranked[0]).values,
                               [[fresh[m].sel(objective=r).values.mean() for m in TABLE2_COLUMNS] for r in TABLE2],
                               rtol=0, atol=1e-12)


@pytest.mark.slow
def test_same_dataset_on_two_workers_and_after_a_resume(small_run, tmp_path):
    two = calibrate(**SMALL, workers=2, progress=False)
    xr.testing.assert_identical(two.drop_attrs(), small_run.drop_attrs())
    # Interrupt during the second batch, then resume with the same command.
    out = tmp_path / "c.nc"
    real = calibration.table2_sums
    calls = []

    interrupt = [True]

    def interrupted(settings, *args, **kwargs):
        calls.append(sorted(settings))
        if interrupt[0] and len(calls) == 2:
            raise KeyboardInterrupt
        return real(settings, *args, **kwargs)

    calibration.table2_sums = interrupted
    try:
        with pytest.raises(KeyboardInterrupt):
            calibrate(**SMALL, workers=1, progress=False, out=out)
        assert not out.exists() and out.with_name(out.name + ".partial").is_dir()
        calls.clear()
        interrupt[0] = False
        resumed = calibrate(**SMALL, workers=1, progress=False, out=out)
    finally:
        calibration.table2_sums = real
    assert calls[0] == [3, 4, 5]  # the stored first batch was not evaluated again (then: the validation)
    assert not out.with_name(out.name + ".partial").exists()
    np.testing.assert_array_equal(resumed.means.values, small_run.means.values)
    np.testing.assert_array_equal(xr.load_dataset(out).means.values, small_run.means.values)


def test_foreign_checkpoint_is_refused(tmp_path):
    out = tmp_path / "c.nc"
    folder = out.with_name(out.name + ".partial")
    CheckpointStore(folder, "another calibration").save("trial_00000", np.zeros((5, 6)))
    with pytest.raises(hv.HazardvalError, match="different parameters"):
        calibrate(**SMALL, workers=1, progress=False, out=out)


@pytest.mark.parametrize("bad, name", [({"budget": 0}, "budget"), ({"seeds": -1}, "seeds"), ({"batch": 2.5}, "batch"),
                                       ({"validate": 7}, "validate")])
def test_bad_calibration_arguments_fail_in_one_line(bad, name):
    with pytest.raises(hv.HazardvalError, match=f"^{name} must be"):
        calibrate(**{**SMALL, **bad}, progress=False)


def test_profiles_are_scenarios_and_recorded_in_the_stage():
    assert profiles.profile_setting("defaults") == {}
    calibrated = profiles.profile_setting("calibrated")
    hv.Scenario(**calibrated)  # every key is a Scenario keyword with an allowed value
    assert set(calibrated) <= set(calibration.search_space())
    s1 = stage("stage1", profile="calibrated")
    assert s1.profile == "calibrated" and s1.scenario == {**calibrated, "deployments": 40}
    provenance = profiles.profile_provenance("calibrated")
    assert {"command", "calibration_fingerprint", "table2_mean_relative_error", "table3_mean_relative_error"} <= set(provenance)
    errors = profiles.held_out_errors()
    assert profiles.book_profile() == min(errors, key=errors.get)
    with pytest.raises(hv.HazardvalError, match="^profile must be one of"):
        stage("stage1", profile="tuned")


def test_every_searched_setting_has_the_papers_sentence():
    from hazardval.study.readings import READING_NOTES, readings_table

    assert set(READING_NOTES) == set(calibration.search_space()) | set(calibration.COUNTERFACTUALS)
    table = readings_table({"defaults": {}, "calibrated": profiles.profile_setting("calibrated")})
    assert list(table.index) == list(READING_NOTES)
    assert table.loc["start_in_path", "defaults"] == "False"
    assert table.loc["frontier_radius", "defaults"] == "7.5"
    assert table.loc["protected", "the paper's words"] == "the paper is silent"
    assert table.loc["chance_risk", "searched"].startswith("no: counterfactual")
    assert table.loc["infeasible", "searched"].startswith("where it can matter")
    # The paper's column quotes the paper: every quotation is in its text (up to its LaTeX).
    from pathlib import Path
    import re
    paper = Path("/work/shared/paper/paper.tex")
    if paper.exists():
        text = paper.read_text()
        for words in table["the paper's words"]:
            for quote in re.findall(r"“([^”]*)”", words):
                plain = [w for w in re.findall(r"[a-z]{4,}", quote)]
                assert all(w in text for w in plain), quote


def test_setting_of_round_trips_the_searched_values(small_run):
    for t in small_run.trial.values:
        setting = calibration.setting_of(small_run, int(t))
        hv.Scenario(**setting)
        assert isinstance(setting["start_in_path"], bool) and isinstance(setting["n_clusters"], int)
        assert setting["prior"] in (0.5, "density")
    assert calibration.setting_of(small_run, 0) == defaults_setting()
