"""Shared test configuration for the core suite.

Markers
-------
``jit_subset``
    A small, fast subset meant to be rerun with the numba JIT switched off, so the
    kernels also run (and are checked) as plain Python::

        NUMBA_DISABLE_JIT=1 python -m pytest -m jit_subset tests

    Tests carrying it use tiny grids and short horizons.

With the JIT disabled the uint64 arithmetic of the splitmix64 kernels runs on NumPy
scalars, which warn on the (intended) wrap-around; those warnings are silenced.
"""

from __future__ import annotations

import os
import warnings

import numba
import pytest
from hypothesis import HealthCheck, settings

JIT_DISABLED = bool(numba.config.DISABLE_JIT)

if JIT_DISABLED:
    warnings.filterwarnings("ignore", message="overflow encountered", category=RuntimeWarning)


settings.register_profile(
    "hazardval",
    deadline=None,  # the first example of a test pays for JIT compilation
    database=None,  # write nothing into the work tree
    derandomize=True,  # a deterministic suite
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile(
    "explore",  # HAZARDVAL_HYPOTHESIS=explore: fresh random examples on every run
    parent=settings.get_profile("hazardval"),
    derandomize=False,
)
settings.load_profile(os.environ.get("HAZARDVAL_HYPOTHESIS", "hazardval"))


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        "jit_subset: small fast subset to rerun with NUMBA_DISABLE_JIT=1 (pure-Python kernels)",
    )
    if JIT_DISABLED:
        warnings.filterwarnings("ignore", message="overflow encountered", category=RuntimeWarning)
        config.addinivalue_line("filterwarnings", "ignore:overflow encountered:RuntimeWarning")


@pytest.fixture(scope="session")
def jit_disabled():
    return JIT_DISABLED
