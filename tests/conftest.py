"""Shared test configuration for the core suite.

Markers
-------
``jit_subset``
    A small, fast subset meant to be rerun with the numba JIT switched off, so the
    kernels also run (and are checked) as plain Python::

        NUMBA_DISABLE_JIT=1 python -m pytest -m jit_subset tests

    Tests carrying it use tiny grids and short horizons.

NUMBA_DISABLE_JIT shim
----------------------
With the JIT disabled, ``numba.njit`` returns the plain function, which has no
``py_func`` attribute; ``hazardval.objectives.register`` reads ``score.py_func`` and the
package cannot even be imported (see ``test_validation.py::
test_package_imports_with_jit_disabled``, a strict xfail that documents it). So that the
kernels can still be exercised in pure Python, when the JIT is disabled this conftest
wraps ``numba.njit`` *before* ``hazardval`` is imported so that the returned function
carries ``py_func = itself``. Nothing changes when the JIT is on.
"""

from __future__ import annotations

import os
import warnings

import numba
import pytest
from hypothesis import HealthCheck, settings

JIT_DISABLED = bool(numba.config.DISABLE_JIT)

if JIT_DISABLED:
    _njit = numba.njit

    def _njit_with_py_func(*args, **kwargs):
        if len(args) == 1 and callable(args[0]) and not kwargs:
            function = _njit(args[0])
            function.py_func = function
            return function

        def decorate(function):
            function = _njit(**kwargs)(function) if not args else _njit(*args, **kwargs)(function)
            function.py_func = function
            return function

        return decorate

    numba.njit = _njit_with_py_func
    # Plain-Python uint64 arithmetic of the splitmix64 kernels wraps around by design.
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
