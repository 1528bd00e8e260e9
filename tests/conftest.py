"""Shared test configuration for the core suite.

Tiers and markers (registered in ``pyproject.toml``, ``--strict-markers``)
----------------------------------------------------------------------------
``slow``
    Left out of the everyday tier ``python -m pytest -n 2 -m "not slow"``: the Dask,
    SIGKILL, notebook, book-build and browser tests, the tests that start a Python
    process, and any other test over ~3 s. ``python -m pytest -n 2`` (and ``.ci/run``)
    runs both tiers.
``jit_subset``
    A small subset on tiny grids and short horizons for a quick check of the kernels as
    plain Python (seconds)::

        NUMBA_DISABLE_JIT=1 python -m pytest -m jit_subset

    ``.ci/run`` runs the whole everyday tier that way, under coverage.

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
    if JIT_DISABLED:
        warnings.filterwarnings("ignore", message="overflow encountered", category=RuntimeWarning)
        config.addinivalue_line("filterwarnings", "ignore:overflow encountered:RuntimeWarning")


@pytest.fixture(scope="session")
def jit_disabled():
    return JIT_DISABLED
