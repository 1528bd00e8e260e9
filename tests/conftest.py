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


@pytest.fixture(scope="session", autouse=True)
def dask_scratch(tmp_path_factory):
    """Dask's scratch folders in this run's temporary folder, not in ``/tmp/dask-scratch-space``: a
    scheduler or worker a test kills cannot remove its own, and the run must leave nothing behind.
    Processes a test starts (``dask scheduler``, ``dask worker``) read it from the environment."""
    import dask

    folder = tmp_path_factory.mktemp("dask-scratch")
    before = os.environ.get("DASK_TEMPORARY_DIRECTORY")
    os.environ["DASK_TEMPORARY_DIRECTORY"] = str(folder)
    with dask.config.set({"temporary-directory": str(folder)}):
        yield folder
    if before is None:
        os.environ.pop("DASK_TEMPORARY_DIRECTORY", None)
    else:
        os.environ["DASK_TEMPORARY_DIRECTORY"] = before


@pytest.fixture(scope="session")
def jit_disabled():
    return JIT_DISABLED


REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def book_pages(root) -> list:
    """The HTML pages of the book's table of contents, in order (``intro.html``, ``model.html``, ...)."""
    import re
    from pathlib import Path

    toc = (Path(root) / "book" / "_toc.yml").read_text()
    return [f"{f}.html" for f in re.findall(r"^\s*(?:root|-\s*file):\s*(\S+)", toc, flags=re.M)]


@pytest.fixture(scope="session")
def quick_book(tmp_path_factory):
    """``hazardval reproduce --quick`` into a copy of the repo, built once for every test process.

    The copy holds the repo's notebooks, book pages, table of contents, configuration,
    ``CITATION.cff`` and the book's CSS. Under pytest-xdist the first worker builds it
    (a file lock in the shared temporary folder) and the others reuse it.

    ``HAZARDVAL_TEST_BOOK=ROOT`` reads the book already built under ``ROOT`` instead (e.g. a
    clone after the full ``hazardval reproduce``), so that the reader tests check that build.

    Returns
    -------
    tuple
        ``(root, html)``: the copy and its ``book/_build/html``.
    """
    import shutil
    from pathlib import Path

    from filelock import FileLock

    from hazardval.cli import main

    if os.environ.get("HAZARDVAL_TEST_BOOK"):
        root = Path(os.environ["HAZARDVAL_TEST_BOOK"])
        return root, root / "book" / "_build" / "html"
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base  # this run's, shared by its workers
    root, done = shared / "quick_book", shared / "quick_book.done"
    with FileLock(str(shared / "quick_book.lock")):
        if not done.exists():
            if root.exists():
                shutil.rmtree(root)
            repo = Path(REPO)
            root.mkdir()
            shutil.copytree(repo / "notebooks", root / "notebooks")
            shutil.copy2(repo / "_config.yml", root / "_config.yml")
            shutil.copy2(repo / "CITATION.cff", root / "CITATION.cff")
            (root / "book").mkdir()
            for page in (repo / "book").iterdir():
                if page.suffix in (".md", ".yml"):
                    shutil.copy2(page, root / "book" / page.name)
            shutil.copytree(repo / "book" / "_static", root / "book" / "_static")
            with pytest.raises(SystemExit) as finished:
                main(["reproduce", "--quick", "--workers", "2", "--no-progress", "--root", str(root)])
            assert finished.value.code == 0
            done.write_text("built\n")
    return root, root / "book" / "_build" / "html"
