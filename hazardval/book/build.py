"""Building the Jupyter Book (v1) to HTML."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path


class BookBuildError(RuntimeError):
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
    """Build the Jupyter Book to HTML and return the HTML directory.

    Runs ``jupyter-book build <book_dir> --config <config> --path-output
    <output_dir> -W --keep-going --all`` in a subprocess (with the
    repository root on ``PYTHONPATH``).  Notebooks
    are not executed (``execute_notebooks: off`` in ``_config.yml``).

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
        Note that plain ``jupyter-book build book --config _config.yml``
        without ``--path-output`` writes ``_build/`` next to the config file
        (the repo root) instead.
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
        The built HTML directory (``.../_build/html``).

    Raises
    ------
    BookBuildError
        If the build fails or produces no ``index.html``; the message contains
        the warnings and the tail of the build log.
    """
    root = Path(repo_root).resolve()
    book = (root / book_dir).resolve()
    cfg = (root / config).resolve()
    if not (book / "_toc.yml").is_file():
        raise BookBuildError(f"no _toc.yml in {book}")
    if not cfg.is_file():
        raise BookBuildError(f"config file not found: {cfg}")
    out_base = Path(output_dir).resolve() if output_dir is not None else book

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
