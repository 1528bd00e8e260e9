"""Building the Jupyter Book (v1) to HTML, in a staging folder swapped in only on success.

:func:`run_build` runs ``jupyter-book build`` into a given output folder;
:func:`build_book` builds into a fresh staging folder beside the book and, only when the
build succeeded, swaps the result in for ``<book>/_build`` (:func:`swap_in`). A failed
build leaves the previous HTML untouched.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ..errors import BuildError


class BookBuildError(BuildError, RuntimeError):
    """Raised when ``jupyter-book build`` fails (including warnings with ``-W``)."""


def build_book(
    repo_root: str | os.PathLike = ".",
    *,
    book_dir: str | os.PathLike = "book",
    config: str | os.PathLike = "_config.yml",
    output_dir: str | os.PathLike | None = None,
    warnings_as_errors: bool = True,
    keep_going: bool = True,
    all_pages: bool = True,
    timeout: float | None = 1800,
    quiet: bool = True,
) -> Path:
    """Build the Jupyter Book to HTML in a staging folder, then swap it in; return the HTML directory.

    The build runs into a fresh hidden folder beside ``<output_dir>/_build``; only when
    it succeeds does the result replace ``<output_dir>/_build`` (:func:`swap_in`), so a
    failed build leaves the previous book as it was. Notebooks are not executed
    (``execute_notebooks: off`` in ``_config.yml``).

    Parameters
    ----------
    repo_root : path-like, default "."
        Repository root; ``book_dir`` and ``config`` are relative to it.
    book_dir : path-like, default "book"
        Folder with ``_toc.yml`` and the pages.
    config : path-like, default "_config.yml"
        The Jupyter Book configuration file.
    output_dir : path-like, optional
        Where ``_build/`` goes; default ``book_dir`` (``book/_build/html``).
    warnings_as_errors, keep_going, all_pages, timeout, quiet
        See :func:`run_build`.

    Returns
    -------
    pathlib.Path
        The built HTML directory (``<output_dir>/_build/html``).

    Raises
    ------
    BookBuildError
        If the build fails or produces no ``index.html``; the message contains
        the warnings and the tail of the build log.
    """
    root = Path(repo_root).resolve()
    target = (Path(output_dir).resolve() if output_dir is not None else (root / book_dir).resolve()) / "_build"
    target.parent.mkdir(parents=True, exist_ok=True)
    # Outside the book's source folder (Sphinx scans it), on the same filesystem as the target.
    beside = root if root in target.parents and target.parent != root else target.parent
    with staging_folder(beside, ".build-staging-") as staging:
        run_build(root, source_dir=root / book_dir, config=root / config, output_base=staging,
                  warnings_as_errors=warnings_as_errors, keep_going=keep_going, all_pages=all_pages,
                  timeout=timeout, quiet=quiet)
        swap_in(staging / "_build", target)
    return target / "html"


@contextlib.contextmanager
def staging_folder(beside, prefix):
    """A fresh hidden folder in ``beside`` (same filesystem, so renames out of it are
    atomic), removed on exit with whatever is left in it."""
    folder = Path(tempfile.mkdtemp(prefix=prefix, dir=beside))
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def swap_in(new: Path, target: Path) -> None:
    """Replace the folder ``target`` by ``new``: two renames, the old copy removed after."""
    new, target = Path(new), Path(target)
    old = None
    if target.exists():
        old = target.with_name(f".{target.name}.old-{os.getpid()}")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(target, old)
    os.replace(new, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def run_build(
    repo_root: str | os.PathLike,
    *,
    source_dir: str | os.PathLike,
    config: str | os.PathLike,
    output_base: str | os.PathLike,
    warnings_as_errors: bool = True,
    keep_going: bool = True,
    all_pages: bool = True,
    timeout: float | None = 1800,
    quiet: bool = True,
) -> Path:
    """Run ``jupyter-book build SOURCE --config CONFIG --path-output OUTPUT_BASE``.

    In a subprocess, with the repository root on ``PYTHONPATH``; the HTML goes to
    ``<output_base>/_build/html`` and nothing else is written.

    Parameters
    ----------
    repo_root : path-like
        Repository root (the working directory, and importable).
    source_dir : path-like
        Folder with ``_toc.yml`` and the pages.
    config : path-like
        The Jupyter Book configuration file.
    output_base : path-like
        Where ``_build/`` goes.
    warnings_as_errors : bool, default True
        Pass ``-W`` so that any Sphinx warning fails the build.
    keep_going : bool, default True
        With ``-W``, report all warnings before failing.
    all_pages : bool, default True
        Rebuild every page (``--all``), not only changed ones.
    timeout : float, optional
        Seconds before the build is killed.
    quiet : bool, default True
        Pass ``-q`` (warnings are still printed and captured).

    Returns
    -------
    pathlib.Path
        ``<output_base>/_build/html``.

    Raises
    ------
    BookBuildError
    """
    root = Path(repo_root).resolve()
    book = Path(source_dir).resolve()
    cfg = Path(config).resolve()
    if not (book / "_toc.yml").is_file():
        raise BookBuildError(f"no _toc.yml in {book}")
    if not cfg.is_file():
        raise BookBuildError(f"config file not found: {cfg}")
    out_base = Path(output_base).resolve()

    cmd = [
        sys.executable,
        "-c",
        "import sys; from jupyter_book.cli.main import main; sys.exit(main())",
        "build",
        str(book),
        "--config",
        str(cfg),
        "--toc",
        str(book / "_toc.yml"),
        "--path-output",
        str(out_base),
        "--builder",
        "html",
    ]
    if warnings_as_errors:
        cmd.append("-W")
        if keep_going:
            cmd.append("--keep-going")
    if all_pages:
        cmd.append("--all")
    if quiet:
        cmd.append("-q")

    env = dict(os.environ)
    # The repo root (for the book's own imports) and the folder holding this
    # hazardval package (for the hazardval.book Sphinx extension).
    paths = [str(root), str(Path(__file__).resolve().parents[2])]
    if env.get("PYTHONPATH"):
        paths.append(env["PYTHONPATH"])
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    env.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            cmd, cwd=root, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired as err:
        raise BookBuildError(f"jupyter-book build timed out after {timeout} s") from err
    elapsed = time.perf_counter() - t0
    html_dir = out_base / "_build" / "html"
    log = (proc.stdout or "") + (proc.stderr or "")
    warnings = [ln for ln in log.splitlines() if re.search(r"WARNING|ERROR", ln)]
    if proc.returncode != 0 or warnings_as_errors and warnings:
        tail = "\n".join(log.splitlines()[-40:])
        raise BookBuildError(
            f"jupyter-book build failed (exit {proc.returncode}, {elapsed:.1f} s)\n"
            f"command: {' '.join(cmd)}\n"
            f"warnings/errors:\n  " + "\n  ".join(warnings or ["(none)"]) + "\n"
            f"log tail:\n{tail}"
        )
    if not (html_dir / "index.html").is_file():
        raise BookBuildError(f"build finished but {html_dir}/index.html is missing")
    return html_dir
