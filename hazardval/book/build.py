"""Building the Jupyter Book (v1) to HTML, and publishing results so that a kill cannot tear them.

:func:`run_build` runs ``jupyter-book build`` into a given output folder (the build dies
with its caller: no orphan survives a SIGKILL); the caller publishes what it built.

:func:`publish` moves results into place under a journal: the moves are written to
:data:`JOURNAL` first and then made; a run killed in between leaves the journal, and the
next ``hazardval reproduce`` or ``hazardval build`` finishes them (:func:`finish_publish`)
before anything else, so pages, datasets and HTML never stay half-swapped. The journal names
paths relative to the checkout, so a copy of a checkout finishes its own publish, never the
original's.
"""

from __future__ import annotations

import functools
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from ..errors import BuildError, OutputError
from ..experiments.backends import die_with_parent
from ..experiments.files import atomic_write


class BookBuildError(BuildError, RuntimeError):
    """Raised when ``jupyter-book build`` fails (including warnings with ``-W``)."""


#: The journal of a publish in progress (in the repository root; see :func:`publish`).
JOURNAL = ".book-publish.json"
#: Where replaced folders wait until the publish is complete.
TRASH = ".book-publish-trash"


def publish(root, moves, removals=()) -> None:
    """Move every ``(source, target)`` of ``moves`` into place, then delete ``removals``.

    Files and folders; a target folder is replaced whole. Sources must be on the filesystem of
    their targets. The plan goes to ``root/JOURNAL`` first (see the module docstring).
    """
    root = Path(root)
    shutil.rmtree(root / TRASH, ignore_errors=True)
    entries = [{"source": _inside(root, source), "target": _inside(root, target), "old": f"{TRASH}/{i}"}
               for i, (source, target) in enumerate(moves)]
    text = json.dumps({"moves": entries, "remove": [_inside(root, p) for p in removals]})
    atomic_write(root / JOURNAL, lambda name: Path(name).write_text(text))
    finish_publish(root)


def _inside(root, path) -> str:
    """``path`` relative to ``root`` (as the journal records it: a copied checkout finishes its own publish)."""
    relative = Path(os.path.abspath(path)).relative_to(os.path.abspath(root))  # ValueError: a caller's bug
    return relative.as_posix()


def _journal_path(root, text) -> Path:
    """A path of the journal of ``root``, relative to it (one outside it is refused: a journal copied from another
    checkout)."""
    path = Path(text)
    if path.is_absolute() or ".." in path.parts:
        raise OutputError(f"the publish journal {Path(root) / JOURNAL} names {text}, outside this checkout",
                          remedy="delete the journal and run the command again")
    return Path(root) / path


def finish_publish(root) -> bool:
    """Finish the publish a killed run left in ``root`` (its journal); True if there was one.

    Each step is checked before it is made, so this can itself be killed and rerun.
    """
    root = Path(root)
    journal = root / JOURNAL
    if not journal.is_file():
        return False
    plan = json.loads(journal.read_text())
    moves = [[_journal_path(root, entry[k]) for k in ("source", "target", "old")] for entry in plan["moves"]]
    removals = [_journal_path(root, path) for path in plan["remove"]]  # every path checked before any move
    for source, target, old in moves:
        if not (source.exists() or source.is_symlink()):
            continue  # moved already
        if target.is_dir() and not target.is_symlink():
            old.parent.mkdir(parents=True, exist_ok=True)
            os.replace(target, old)
        target.parent.mkdir(parents=True, exist_ok=True)
        os.replace(source, target)
    for path in removals:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    shutil.rmtree(root / TRASH, ignore_errors=True)
    journal.unlink()
    return True


#: What a build records beside its HTML: the content keys it was built from.
RECORD = "hazardval-build.json"


def build_record(build_dir) -> dict:
    """``{"html": key, "pdf": key or None}`` of the book built in ``build_dir`` ({} if none)."""
    if not (Path(build_dir) / "html" / "index.html").is_file():
        return {}
    try:
        return json.loads((Path(build_dir) / RECORD).read_text())
    except (OSError, ValueError):
        return {}


def run_build(repo_root, *, source_dir, config, output_base, warnings_as_errors=True, keep_going=True,
              all_pages=True, timeout: float | None = 1800, quiet=True) -> Path:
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
    warnings_as_errors, keep_going, all_pages, quiet : bool, default True
        Pass ``-W`` (any Sphinx warning fails the build), ``--keep-going`` (with ``-W``:
        report all warnings before failing), ``--all`` (rebuild every page), ``-q``
        (warnings are still printed and captured).
    timeout : float, optional
        Seconds before the build is killed.

    Raises
    ------
    BookBuildError
    """
    root, book, cfg, out_base = (Path(path).resolve() for path in (repo_root, source_dir, config, output_base))
    if not (book / "_toc.yml").is_file():
        raise BookBuildError(f"no _toc.yml in {book}")
    if not cfg.is_file():
        raise BookBuildError(f"config file not found: {cfg}")
    cmd = [sys.executable, "-c", "import sys; from jupyter_book.cli.main import main; sys.exit(main())", "build",
           str(book), "--config", str(cfg), "--toc", str(book / "_toc.yml"), "--path-output", str(out_base),
           "--builder", "html"]
    flags = {"-W": warnings_as_errors, "--keep-going": warnings_as_errors and keep_going, "--all": all_pages,
             "-q": quiet}
    cmd += [flag for flag, wanted in flags.items() if wanted]
    env = dict(os.environ)
    # The repo root (for the book's own imports) and the folder holding this
    # hazardval package (for the hazardval.book Sphinx extension).
    paths = [str(root), str(Path(__file__).resolve().parents[2]), env.get("PYTHONPATH")]
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(filter(None, paths)))
    env.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, timeout=timeout,
                              preexec_fn=functools.partial(die_with_parent, os.getpid()))  # no orphan after a SIGKILL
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
            f"log tail:\n{tail}")
    if not (html_dir / "index.html").is_file():
        raise BookBuildError(f"build finished but {html_dir}/index.html is missing")
    return html_dir
