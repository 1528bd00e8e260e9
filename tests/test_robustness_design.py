"""The designed set of readings of the robustness check, and its claims x settings matrix."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import hazardval as hv
from hazardval.study import robustness
from hazardval.experiments import run_sweep, stage
from hazardval.study.calibration import COUNTERFACTUALS, Engine, TABLE2, defaults_setting
from hazardval.model.scenario import READINGS


def test_single_switches_are_every_other_value_of_every_reading_once():
    live, inert = robustness.single_switches()
    defaults = defaults_setting()
    expected = {f"{name}={value}" for name, (default, allowed) in READINGS.items() if name not in COUNTERFACTUALS
                for value in allowed if value != default} | {"prior=density"}
    assert set(live) | set(inert) == expected and not set(live) & set(inert)
    assert set(inert) == {"infeasible=skip"}  # inert while stays are allowed and the start is not in V
    for label, changes in live.items():
        assert len(changes) == 1 and str(changes[next(iter(changes))]) != str(defaults[next(iter(changes))])
        hv.Scenario(**changes)


def _effects(errors: dict):
    labels = list(errors)
    means = np.zeros((len(labels), len(TABLE2), 6))
    return xr.Dataset({"mean_relative_error": (("variant",), [errors[k] for k in labels]),
                       "means": (("variant", "row", "column"), means)}, coords={"variant": labels})


def test_pairs_are_of_the_readings_that_move_table_2_most():
    singles = {"restart=base": {"restart": "base"}, "prior=density": {"prior": "density"},
               "protected=base": {"protected": "base"}, "protected=none": {"protected": "none"},
               "hazard_count=bernoulli": {"hazard_count": "bernoulli"}, "allow_stay=False": {"allow_stay": False}}
    effects = _effects({"as is": 0.17, "restart=base": 0.30, "prior=density": 0.10, "protected=base": 0.18,
                        "protected=none": 0.25, "hazard_count=bernoulli": 0.16, "allow_stay=False": 0.171})
    pairs = robustness.strongest_pairs(effects, singles, pairs_of=3)
    # Moves: restart 0.13, protected 0.08 (at none), prior 0.07; then bernoulli 0.01, stays 0.001.
    assert list(pairs.values()) == [{"restart": "base", "protected": "none"}, {"restart": "base", "prior": "density"},
                                    {"protected": "none", "prior": "density"}]
    table = robustness.design(effects, singles, {"cluster_sigma": 1.2}, pairs_of=3)
    assert list(table["kind"].unique()) == list(robustness.KINDS)
    assert table.loc[robustness.DEFAULTS, "changes"] == {}
    counterfactual = table[table["kind"] == "counterfactual"]
    assert [dict(c) for c in counterfactual["changes"]] == [{k: v} for k, v in COUNTERFACTUALS.items()]


def test_summary_counts_readings_only_and_undecided_apart():
    settings = pd.DataFrame({"kind": ["defaults", "single", "counterfactual"]}, index=["d", "s", "c"])
    matrix = pd.DataFrame({"d": [True, None], "s": [False, True], "c": [False, False]}, index=["a", "b"]).astype(object)
    summary = robustness.robustness_summary(matrix, settings)
    assert summary.loc["a"].tolist() == [2, 1, 1, 0, 0.5]
    assert summary.loc["b"].tolist() == [2, 1, 0, 1, 0.5]


@pytest.mark.slow
def test_the_matrix_is_the_claims_of_each_settings_own_sweeps():
    from hazardval.analysis import claim_data, evaluate_claims
    from hazardval.study.fit import fit_summary

    settings = pd.DataFrame({"kind": ["defaults", "single"], "changes": [{}, {"restart": "base"}]},
                            index=[robustness.DEFAULTS, "restart=base"])
    with Engine(workers=2) as engine:
        matrix, table3 = robustness.design_verdicts(settings, seeds_stage1=2, seeds_stage2=2, first_seed=300,
                                                  engine=engine)
    for label, row in settings.iterrows():
        s1 = run_sweep(stage("stage1", seeds=(300, 301), scenario=row["changes"]), workers=1, progress=False)
        s2 = run_sweep(stage("stage2", seeds=(300, 301), scenario=row["changes"]), workers=1, progress=False)
        expected = {r.key: r.holds for r in evaluate_claims(claim_data(s1, s2))}
        assert matrix[label].to_dict() == expected
        assert table3[label] == pytest.approx(fit_summary(s2, "stage2", n_boot=1)["mean_relative_error"])
    assert table3.between(0, 10).all()
