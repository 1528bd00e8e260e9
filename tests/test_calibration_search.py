"""The calibration search: the Sobol design, the successive-halving rule against a plain oracle, and its
independence of the CPU (numpy's SIMD level) and of the workers."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from scipy.stats import qmc

import hazardval as hv
from hazardval.study import calibration
from hazardval.experiments import run_sweep, stage
from hazardval.study.calibration import TABLE2, TABLE2_COLUMNS, calibrate, search_space, defaults_setting
from hazardval.experiments.environment import environment, environment_differences, numpy_simd

HALVED = dict(budget=7, seeds=30, batch=3, validate=2)  # rungs of 10 and 30 seeds: 7 settings, then 3


@pytest.fixture(scope="module")
def halved():
    return calibrate(**HALVED, workers=1, progress=False)


def test_the_rungs_and_their_sizes_by_hand():
    # 100 seeds: thirds rounded up while at least 10 seeds; 512 settings: thirds rounded up, at least `validate`.
    assert calibration.rung_seeds(100) == (12, 34, 100)
    assert calibration.rung_sizes(512, 100, 16) == (512, 171, 57)
    assert calibration.rung_sizes(512, 100, 100) == (512, 171, 100)
    assert calibration.rung_seeds(30) == (10, 30) and calibration.rung_seeds(29) == (10, 29) and calibration.rung_seeds(27) == (27,)
    assert calibration.rung_seeds(3) == (3,) and calibration.rung_sizes(6, 3, 2) == (6,)
    # The cost counts every new seed of every rung and the validation: 512*12 + 171*22 + 57*66 + 16*100.
    assert calibration._setting_seeds(512, 100, 16) == 6144 + 3762 + 3762 + 1600


def test_the_design_is_our_defaults_then_the_seeded_sobol_points():
    settings = calibration.design_points(9, seed=4)
    assert settings[0] == defaults_setting()
    space = search_space()
    points = qmc.Sobol(len(space), scramble=True, rng=np.random.default_rng(4)).random(8)
    for setting, point in zip(settings[1:], points):
        inert = calibration.inert_readings(setting)
        for (name, choices), u in zip(space.items(), point):
            if name in inert:
                assert setting[name] == defaults_setting()[name], name
            elif choices[0] == "float":
                assert setting[name] == choices[1] + u * (choices[2] - choices[1])
            elif choices[0] == "int":
                assert setting[name] == choices[1] + int(u * (choices[2] - choices[1] + 1))
            else:
                assert setting[name] == choices[int(u * len(choices))]
        hv.Scenario(**setting)
    assert calibration.design_points(9, seed=4) == settings
    assert calibration.design_points(9, seed=5)[1:] != settings[1:]


def _plain_means(setting, seeds):
    """Table 2 means of ``setting`` through the ordinary sweep, by plain numpy (the oracle)."""
    sweep = run_sweep(stage("stage1", seeds=tuple(seeds), objectives=list(TABLE2), scenario=setting), workers=1,
                      progress=False)
    return np.array([[sweep[metric].sel(objective=row).values.mean() for metric in TABLE2_COLUMNS] for row in TABLE2])


def _plain_error(means):
    paper = np.array(list(TABLE2.values()))
    return float(np.mean(np.abs(means - paper) / paper))


@pytest.mark.slow  # ~5 s with the JIT, minutes as plain Python: out of the pure-Python rerun
def test_successive_halving_keeps_the_best_third_by_the_plain_oracle(halved):
    settings = calibration.design_points(HALVED["budget"], seed=0)
    first = [_plain_error(_plain_means(s, range(10))) for s in settings]
    kept = sorted(range(len(settings)), key=lambda n: (first[n], n))[:3]  # ceil(7 / 3)
    assert sorted(np.flatnonzero(halved.seeds_evaluated.values == 30)) == sorted(kept)
    np.testing.assert_allclose(halved.rung_error.values[:, 0], first, rtol=0, atol=1e-12)
    for n in range(len(settings)):
        seeds = range(30) if n in kept else range(10)
        np.testing.assert_allclose(halved.means.values[n], _plain_means(settings[n], seeds), rtol=0, atol=1e-12)
    # The final rung's best two are validated on seeds 30-59; the best there is the result.
    final = {n: _plain_error(_plain_means(settings[n], range(30))) for n in kept}
    validated = sorted(kept, key=lambda n: (final[n], n))[:2]
    assert sorted(np.flatnonzero(np.isfinite(halved.validation_error.values))) == sorted(validated)
    fresh = {n: _plain_error(_plain_means(settings[n], range(30, 60))) for n in validated}
    assert halved.attrs["best_trial"] == min(validated, key=fresh.get)
    assert halved.attrs["search_best_trial"] == validated[0]
    # Runs simulated: 7 settings x 10 seeds, 3 x 20 more, 2 x 30 fresh; 2 structures, 4 objectives run.
    assert halved.attrs["runs"] == (7 * 10 + 3 * 20 + 2 * 30) * 2 * len(calibration.RUN_OBJECTIVES)


def test_every_result_records_its_environment():
    tiny = calibrate(budget=2, seeds=1, batch=2, validate=1, workers=1, progress=False)
    recorded = json.loads(tiny.attrs["environment"])
    assert recorded == environment()
    assert recorded["numpy"] == np.__version__ and recorded["python"] == ".".join(map(str, sys.version_info[:3]))
    assert recorded["numpy_simd_found"] == (" ".join(numpy_simd()["found"]) or "none")
    assert environment_differences(recorded) == {}
    assert environment_differences({**recorded, "numba": "0.1"}) == {"numba": ("0.1", recorded["numba"])}
    sweep = run_sweep(stage("stage1", seeds=1, objectives=["shannon"]), workers=1, progress=False)
    assert json.loads(sweep.attrs["environment"]) == recorded


_SEARCH = """
import sys
from hazardval.study.calibration import calibrate
calibrate(budget=24, seeds=30, batch=8, validate=3, workers=int(sys.argv[2]), progress=False, out=sys.argv[1])
"""


@pytest.mark.slow
def test_the_search_is_the_same_bit_for_bit_without_avx2_and_on_two_workers(tmp_path):
    if "X86_V3" not in numpy_simd()["found"]:
        pytest.skip(f"this CPU dispatches no X86_V3 numpy code to switch off (found: {numpy_simd()['found']})")
    runs = {}
    for name, disabled, workers in (("default", None, 1), ("no_v3", "X86_V3", 2)):
        env = {k: v for k, v in os.environ.items() if k != "NPY_DISABLE_CPU_FEATURES"}
        if disabled:
            env["NPY_DISABLE_CPU_FEATURES"] = disabled
        out = tmp_path / f"{name}.nc"
        subprocess.run([sys.executable, "-c", _SEARCH, str(out), str(workers)], env=env, check=True, timeout=600)
        runs[name] = xr.load_dataset(out)
    default, no_v3 = runs["default"], runs["no_v3"]
    # The switch took effect: the second search ran without numpy's AVX2 code.
    assert json.loads(no_v3.attrs["environment"])["numpy_simd_found"] == "none"
    assert "X86_V3" in json.loads(default.attrs["environment"])["numpy_simd_found"]
    xr.testing.assert_identical(default.drop_attrs(deep=False), no_v3.drop_attrs(deep=False))
    for name in default.data_vars:  # identical is bit for bit: no tolerance
        np.testing.assert_array_equal(default[name].values, no_v3[name].values)
    for key in ("best_trial", "search_best_trial", "best_setting", "fingerprint", "runs"):
        assert default.attrs[key] == no_v3.attrs[key], key


def test_an_executed_page_records_its_environment():
    from hazardval.book.provenance import Provenance

    shown = Provenance("06_calibration", {}, {})
    env = environment()
    text = shown.markdown()
    assert f"numpy {np.__version__} (SIMD baseline {env['numpy_simd_baseline']}, found {env['numpy_simd_found']})" in text
    assert f"on {env['cpu']}" in text
    from hazardval.book.provenance import METADATA_KEY

    assert shown._repr_mimebundle_()[1][METADATA_KEY]["environment"] == env
