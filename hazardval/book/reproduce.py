"""Reproduce the paper: run the notebooks of :mod:`hazardval.book.pipeline` whose pages are out of date, then
build the book (``hazardval reproduce``: :func:`reproduce_book`; ``hazardval build``: :func:`build_existing`).

* The ``-p`` values are parsed and checked by the declared types before any work (:func:`make_plan`); the
  readers of a dataset the run rewrites are added, and a book left incomplete or stale is refused.
* A page whose content key (:func:`hazardval.book.provenance.page_key`) is unchanged, that is no failed run and
  whose datasets are still the ones it used is not executed again (a markdown edit is copied into it); the HTML
  and the PDF are rebuilt only when :func:`hazardval.book.provenance.book_digest` changes.
* The notebooks run under papermill in a staging copy of ``book/`` (:class:`Staging`), and the book is built
  from the copy; the new pages, datasets and HTML are moved into ``book/`` under a journal that the next run
  finishes if this one is killed (:func:`hazardval.book.build.publish`).
* A failing notebook does not sink the others: it is kept as ``book/NN.failed.ipynb`` beside the last good
  page, with its sweeps' checkpoints; what it began to write is not published, and its readers are not run.
  The good pages are published, the book is not built, and the run ends with one line naming the notebook,
  cell and error, and the remedy (``--only NN`` after the fix, or ``--skip NN``).
* ``--skip NN`` leaves a page out of the run and of the book, with the readers of what it writes when that is
  not in ``book/`` (:func:`left_out`; the book is built from :func:`hazardval.book.leave_out.book_without`).
* ``--no-pdf`` (or a failed typesetting) keeps the PDF of the last build, with its own key (:func:`_carry_pdf`).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import shlex
import shutil
import tempfile
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import BuildError, InputError
from ..experiments.progress import NOTEBOOK_ENV
from .parameters import Text
from .pipeline import BOOK_CONFIG, ENGINE_PARAMETERS, PIPELINE
from .build import publish  # build.run_build and build.finish_publish are looked up when called (tests replace them)
from .provenance import (book_digest, dataset_identity, failed_cell, file_inputs, page_failure, page_key, record_key,
                         recorded_key, refresh_prose, stale_pages)


#: The book's notebooks in the order they run, their ``--quick`` values and the datasets they write and read
#: (declared in :mod:`hazardval.book.pipeline`).
PAGES = {notebook.name: notebook.parameters for notebook in PIPELINE}
NOTEBOOKS = tuple(PAGES)
QUICK_PARAMETERS = {notebook.name: notebook.quick for notebook in PIPELINE if notebook.quick}
WRITES = {notebook.name: notebook.writes for notebook in PIPELINE if notebook.writes}
READS = {notebook.name: notebook.reads for notebook in PIPELINE if notebook.reads}

#: The staging copy of ``book/`` (in the repository root), and the lock of a run.
STAGING = ".book-staging"


class NotebookFailed(BuildError):
    """A notebook raised during execution (one line naming the notebook, its cell and the error).

    Attributes
    ----------
    notebook : str
        The notebook's name.
    cell : int or None
        Index of the failing cell in the source notebook.
    ename, evalue : str
        The failing cell's exception name and value.
    output : pathlib.Path
        The executed notebook, kept for inspection (``book/NN.failed.ipynb``).
    """

    def __init__(self, notebook, ename, evalue, output, cell=None, line="", note="", remedy=None):
        self.notebook, self.ename, self.evalue, self.output = notebook, ename, evalue, Path(output)
        self.cell, self.line, self.note = cell, line, note
        first = (str(evalue).strip().splitlines() or [""])[0]
        where = f" in cell {cell} ({line!r})" if cell is not None else ""
        super().__init__(f"notebook {notebook} failed{where}: {ename}: {first} (executed notebook kept in {output}"
                         f"{note})", remedy=remedy)


# --------------------------------------------------------------------------- parameters


def parse_assignments(items) -> dict:
    """Split ``-p NOTEBOOK:KEY=VALUE`` options into ``{notebook: {key: Text(value)}}`` (parsed by
    :func:`make_plan`).

    Raises
    ------
    hazardval.errors.InputError
        Malformed item or unknown notebook.
    """
    out: dict[str, dict] = {}
    for item in items:
        target, sep, value = item.partition("=")
        name, colon, key = target.partition(":")
        name, key = name.strip(), key.strip()
        if not sep or not colon or not name or not key:
            raise InputError(f"-p expects NOTEBOOK:KEY=VALUE; got {item!r}")
        if name not in NOTEBOOKS:
            raise InputError(f"-p names an unknown notebook {name!r}; allowed: {', '.join(NOTEBOOKS)}")
        out.setdefault(name, {})[key] = Text(value)
    return out


def _data(name, values, table):
    return [str(Path(values.get("data_dir", "data")) / file) for file in table.get(name, ())]


def _dependents(chosen, values, book_dir=None, exclude=()):
    """``chosen`` plus the notebooks that read what a chosen one writes, in book order.

    A reader whose other inputs are neither written by the run nor in ``book_dir`` is
    not added (it could not run); it is returned in ``skipped`` with what it lacks.
    The notebooks of ``exclude`` (left out of the book) are never added.
    """
    written = {path for name in chosen for path in _data(name, values[name], WRITES)}
    added, skipped = {}, {}
    for name in NOTEBOOKS:
        if name in chosen or name in exclude:
            continue
        reads = _data(name, values[name], READS)
        rewritten = [path for path in reads if path in written]
        if not rewritten:
            continue
        lacking = [path for path in reads if path not in written and book_dir is not None
                   and not (Path(book_dir) / path).is_file()]
        if lacking:
            skipped[name] = lacking
        else:
            added[name] = rewritten
            written.update(_data(name, values[name], WRITES))
    return [n for n in NOTEBOOKS if n in chosen or n in added], added, skipped


def check_skip(skip, only=()):
    """Refuse an unknown page of ``--skip``, or one that ``--only`` also names (before any work)."""
    for name in skip:
        if name not in NOTEBOOKS:
            raise InputError(f"--skip names an unknown page {name!r}; allowed: {', '.join(NOTEBOOKS)}")
        if name in only:
            raise InputError(f"--skip and --only both name {name}; run it (--only) or leave it out (--skip)")


def left_out(skip, values, book_dir=None) -> dict:
    """``{notebook: why}``: the pages of ``skip``, and the readers of what a left-out page writes when that
    dataset is not in ``book_dir`` (with ``book_dir`` None, every such dataset counts as there).

    ``values`` is ``{notebook: parameter values}`` (for ``data_dir``; a notebook it lacks uses ``data``).
    """
    out = {name: f"left out with --skip {name}" for name in NOTEBOOKS if name in skip}
    for name in NOTEBOOKS:
        if name in out:
            continue
        for path in _data(name, values.get(name, {}), READS):
            writer = next((n for n in out if path in _data(n, values.get(n, {}), WRITES)), None)
            if writer and book_dir is not None and not (Path(book_dir) / path).is_file():
                out[name] = f"it reads {path}, which {writer} writes and which is not in book/"
                break
    return out


@dataclass(frozen=True)
class ReproducePlan:
    """What a run will do, decided and checked before any work.

    Attributes
    ----------
    runs : list of (str, dict)
        The notebooks in order, each with the parameters to pass (typed values).
    values : dict
        ``{notebook: every parameter's value}`` of the planned notebooks.
    added : dict
        ``{notebook: [datasets]}``: readers of a rewritten dataset, added to the run.
    skipped : dict
        ``{notebook: [datasets]}``: readers not added because those inputs are missing.
    left_out : dict
        ``{notebook: why}``: pages left out of the run and of the book (``--skip``, see :func:`left_out`).
    """

    runs: list
    values: dict
    added: dict
    skipped: dict
    left_out: dict = field(default_factory=dict)


def make_plan(notebooks_dir, *, quick=False, workers=None, scheduler=None, profile=None, only=(), assignments=None,
              book_dir=None, skip=()) -> ReproducePlan:
    """The notebooks to run and their parameters, parsed and checked before any work.

    Parameters
    ----------
    notebooks_dir : path-like
        Folder of the source notebooks.
    quick : bool, default False
        Start from :data:`QUICK_PARAMETERS`.
    workers, scheduler, profile : optional
        Passed to every notebook that has a ``workers`` / ``scheduler`` / ``profile``
        parameter (:data:`ENGINE_PARAMETERS`); ``profile`` None keeps the book's.
    only : sequence of str
        Run only these notebooks (default: all of :data:`NOTEBOOKS`), plus the notebooks
        that read a dataset one of them writes (they would be stale otherwise).
    assignments : dict, optional
        ``{notebook: {key: value}}`` overrides (see :func:`parse_assignments`); they
        win over ``quick``, ``workers`` and ``scheduler``.
    book_dir : path-like, optional
        Where the datasets of the notebooks not run are; a reader whose other inputs are
        missing there is not added (:attr:`ReproducePlan.skipped`).
    skip : sequence of str
        Leave these notebooks out of the run (and of the book), with the readers of what
        they write when that is not in ``book_dir`` (:attr:`ReproducePlan.left_out`).

    Returns
    -------
    ReproducePlan
    """
    assignments = assignments or {}
    for name in only:
        if name not in NOTEBOOKS:
            raise InputError(f"--only names an unknown notebook {name!r}; allowed: {', '.join(NOTEBOOKS)}")
    check_skip(skip, only)
    for name in assignments:
        if only and name not in only:
            raise InputError(f"-p sets parameters of {name}, which --only leaves out")
        if name in skip:
            raise InputError(f"-p sets parameters of {name}, which --skip leaves out")
    base = {name: dict(QUICK_PARAMETERS.get(name, {})) if quick else {} for name in NOTEBOOKS}
    for name in NOTEBOOKS:  # every name before any value; the engine's go only to the notebooks that have them
        if not (Path(notebooks_dir) / f"{name}.ipynb").is_file():
            raise InputError(f"notebook {name} not found: {Path(notebooks_dir) / f'{name}.ipynb'} is missing")
        unknown = [key for key in {**base[name], **assignments.get(name, {})} if key not in PAGES[name].kinds()]
        if unknown:
            raise InputError(f"notebook {name} has no parameter {unknown[0]!r}; allowed: "
                             f"{', '.join(PAGES[name].kinds()) or 'none'}")
    engine = {key: value for key, value in zip(ENGINE_PARAMETERS, (workers, scheduler, profile)) if value is not None}
    requested = {name: {**base[name], **{k: v for k, v in engine.items() if k in PAGES[name].kinds()},
                        **assignments.get(name, {})} for name in NOTEBOOKS}
    pages = {name: PAGES[name].from_text(requested[name], book_dir) for name in NOTEBOOKS}
    values = {name: page.values() for name, page in pages.items()}
    out = left_out(skip, values, book_dir)
    chosen = [n for n in NOTEBOOKS if (not only or n in only) and n not in out]
    names, added, skipped = _dependents(chosen, values, book_dir, exclude=out)
    return ReproducePlan(runs=[(name, {key: values[name][key] for key in requested[name]}) for name in names],
                         values={name: values[name] for name in names}, added=added, skipped=skipped, left_out=out)


def check_prerequisites(plan, book_dir, *, build=True):
    """Refuse, before any work, a :class:`ReproducePlan` that would fail (an input neither written by an earlier
    notebook nor in ``book/``) or, with ``build``, leave the book incomplete or stale."""
    book_dir = Path(book_dir)
    written = set()
    for name, values in plan.values.items():
        for path in _data(name, values, READS):
            if path not in written and not (book_dir / path).is_file():
                writer = next((n for n in NOTEBOOKS if Path(path).name in WRITES.get(n, ())), None)
                also = f"; run {writer} too (add --only {writer})" if writer else ""
                raise InputError(f"{name} reads {path}, which is not in {book_dir}{also}")
        written.update(_data(name, values, WRITES))
    if not build:
        return
    others = [n for n in NOTEBOOKS if n not in plan.values and n not in plan.left_out]
    missing = [n for n in others if not (book_dir / f"{n}.ipynb").is_file()]
    if missing:
        raise InputError(f"the book needs {book_dir / (missing[0] + '.ipynb')}, which is missing; add --only "
                         f"{missing[0]} (or drop --only to run every notebook), or leave it out: --skip {missing[0]}")
    stale = stale_pages(book_dir, others)
    if stale:
        name, reasons = next(iter(stale.items()))
        raise InputError(f"{book_dir / (name + '.ipynb')} is stale ({reasons[0]}); add --only {name} to rerun it")


# --------------------------------------------------------------------------- running


def _kernel_manager_class(folder):
    """Kernels over IPC sockets (ipykernel warns about unencrypted TCP), with their connection
    file in ``folder`` (a killed run leaves it there, not in /tmp), shut down without the
    interrupt jupyter_client sends first (the kernel logs it as an ERROR)."""
    from jupyter_client.manager import AsyncKernelManager

    class QuietKernelManager(AsyncKernelManager):
        def __init__(self, **kwargs):
            kwargs.setdefault("transport", "ipc")
            kwargs.setdefault("ip", "kernel-ipc")  # the sockets: relative to the working directory, ``folder``
            kwargs.setdefault("connection_file", str(folder / f"kernel-{uuid.uuid4().hex[:12]}.json"))
            super().__init__(**kwargs)

        async def _async_interrupt_kernel(self):
            if not self.shutting_down:
                await super()._async_interrupt_kernel()

    return QuietKernelManager


def run_notebook(name, parameters, *, notebooks_dir, book_dir, output=None, progress=True):
    """Execute one notebook with papermill into ``output`` (default ``book_dir/<name>.ipynb``),
    working directory ``book_dir``.

    With ``progress``, the notebook's long cells report to this process's stderr
    (:func:`hazardval.experiments.progress.progress`), not into the page.

    Raises
    ------
    NotebookFailed
        When a cell raises; the executed notebook stays at ``output``.
    """
    import nbformat
    import papermill
    from papermill.exceptions import PapermillExecutionError

    source = Path(notebooks_dir) / f"{name}.ipynb"
    output = Path(output) if output is not None else Path(book_dir) / f"{name}.ipynb"
    before = os.environ.get(NOTEBOOK_ENV)
    os.environ[NOTEBOOK_ENV] = name if progress else ""  # read by the kernel, which inherits it
    # papermill's own parameter reader warns about every default holding "=" (objective
    # labels) when parameters are passed; they were checked by the declared types already.
    papermill_log = logging.getLogger("papermill")
    level = papermill_log.level
    papermill_log.setLevel(logging.ERROR)
    try:
        papermill.execute_notebook(str(source), str(output), parameters=dict(parameters), cwd=str(book_dir),
                                   progress_bar=False, log_output=False,
                                   kernel_manager_class=_kernel_manager_class(Path(book_dir).resolve()))
    except PapermillExecutionError as error:
        cell, line, _ = failed_cell(nbformat.read(str(output), as_version=4))
        raise NotebookFailed(name, error.ename, error.evalue, output, cell=cell, line=line) from None
    finally:
        papermill_log.setLevel(level)
        if before is None:
            os.environ.pop(NOTEBOOK_ENV, None)
        else:
            os.environ[NOTEBOOK_ENV] = before
    return output


class Staging:
    """The staging copy of ``book/`` a run works in (see the module docstring)."""

    def __init__(self, root: Path):
        self.book = root / "book"
        self.folder = root / STAGING
        self.copy, self.out = self.folder / "book", self.folder / "out"

    def prepare(self):
        """Recover the checkpoints of a killed run, then make a fresh copy of ``book/``."""
        self.close()
        self.folder.mkdir()
        # Copies, not hard links: a notebook may rewrite a file in place (pandas.to_csv,
        # xarray.to_netcdf), which through a link would change book/ itself.
        shutil.copytree(self.book, self.copy, symlinks=True,
                        ignore=shutil.ignore_patterns("_build", "*.failed.ipynb", ".*"))
        return self

    def salvage_checkpoints(self):
        """Move the sweeps' checkpoints (``*.partial``) of the copy back into ``book/``;
        one without any finished chunk is dropped (it would only stand in a rerun's way)."""
        for partial in sorted(self.copy.rglob("*.partial")):
            if partial.is_dir() and not partial.is_symlink() and any(partial.glob("*.npy")):  # a finished chunk
                target = self.book / partial.relative_to(self.copy)
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.rmtree(target, ignore_errors=True)
                os.replace(partial, target)

    def close(self, salvage=True):
        """Remove the staging folder; with ``salvage``, its checkpoints go back into ``book/`` first."""
        if salvage and self.copy.is_dir():
            self.salvage_checkpoints()
        shutil.rmtree(self.folder, ignore_errors=True)


@dataclass(frozen=True)
class Again:
    """The options of a run that a remedy repeats (the parameters that make the pages' keys)."""

    quick: bool = False
    profile: str | None = None
    assignments: dict = field(default_factory=dict)

    def command(self, flag, names, *, keep):
        """``hazardval reproduce`` with ``flag NAME`` for each of ``names`` and the ``-p`` of the notebooks ``keep``
        accepts."""
        words = ["hazardval", "reproduce", *(word for name in names for word in (flag, name))]
        words += ["--quick"] * self.quick + (["--profile", self.profile] if self.profile else [])
        words += [f"-p {shlex.quote(f'{name}:{key}={_typed_text(value)}')}"
                  for name, values in self.assignments.items() if keep(name) for key, value in values.items()]
        return " ".join(words)


def _typed_text(value):
    """A parameter value as ``-p`` takes it: as typed, else as JSON (lists, dicts, numbers, null)."""
    return value if isinstance(value, str) else json.dumps(value)


def failure_remedy(names, again=None, ename=None):
    """What to do after the notebooks ``names`` failed: rerun them after the fix, or build the book without them
    (first, for a stale checkpoint, how to discard it)."""
    again = again or Again()
    it = "it" if len(names) == 1 else "them"
    rerun = f"rerun {it} after the fix: {again.command('--only', names, keep=lambda n: n in names)}"
    # The notebook ran in the copy of book/; a checkpoint is discarded with its parameter.
    if ename == "CheckpointError":
        rerun = f"delete the checkpoint or pass -p {names[0]}:fresh=true ({rerun} -p {names[0]}:fresh=true)"
    return f"{rerun}; or build the book without {it}: {again.command('--skip', names, keep=lambda n: n not in names)}"


def _kept_failure(error, staging, name, again=None):
    """The failure as the user sees it: the failed run kept beside the last good page, and the remedy."""
    kept, last = staging.book / f"{name}.failed.ipynb", staging.book / f"{name}.ipynb"
    if (staging.copy / f"{name}.ipynb").is_file():
        os.replace(staging.copy / f"{name}.ipynb", kept)
    unchanged = f"; {last} is unchanged" if last.is_file() else ""
    return NotebookFailed(name, error.ename, error.evalue, kept, cell=error.cell, line=error.line,
                          note=f"{unchanged}; paths in the error are relative to book/",
                          remedy=failure_remedy([name], again, error.ename))


def _run_failure(failures, again):
    """The one error a run with ``failures`` (the :class:`NotebookFailed` of each failed notebook) ends with."""
    first = failures[0]
    others = "".join(f"; {f.notebook} failed too ({f.output})" for f in failures[1:])
    return NotebookFailed(first.notebook, first.ename, first.evalue, first.output, cell=first.cell, line=first.line,
                          note=first.note + others,
                          remedy=failure_remedy([f.notebook for f in failures], again, first.ename))


@contextlib.contextmanager
def _locked_book(root, needs, echo):
    """``root/book``, locked, once ``root`` is seen to hold ``needs`` and a killed run's publish is finished."""
    from ..experiments.files import output_lock
    from .build import finish_publish

    if not all((root / need).is_dir() if need.endswith("/") else (root / need).is_file() for need in needs):
        raise InputError(f"{root} is not the repository root (needs {', '.join(needs[:-1])} and {needs[-1]}); "
                         "run from the root or pass --root")
    with output_lock(root / "book", name="book"):
        if finish_publish(root):  # first: what follows reads book/
            echo("finished publishing the results of a run that was killed")
        yield root / "book"


def reproduce_book(root=".", *, quick=False, workers=None, scheduler=None, profile=None, only=(), assignments=None,
                   build=True, pdf=None, force=False, progress=True, echo=print, skip=()):
    """Run the notebooks whose pages are out of date, then build the book (the Python form of
    ``hazardval reproduce``).

    Parameters
    ----------
    root : path-like, default "."
        Repository root: holds ``notebooks/``, ``book/`` and ``_config.yml``.
    quick, workers, scheduler, profile, only, assignments, skip
        See :func:`make_plan`; the book is then built without the pages ``skip`` leaves out
        (:func:`hazardval.book.leave_out.book_without`).
    build : bool, default True
        Build ``book/_build/html`` (warnings are errors) when a page or a book file changed,
        and no notebook failed.
    pdf : bool or None, default None
        Typeset the PDF: None when a page it contains changed, True always, False never
        (the PDF already there is kept).
    force : bool, default False
        Execute the chosen notebooks even when their pages are up to date (their readers
        still only when what they read changed).
    progress : bool, default True
        Report the long cells' progress on stderr (a bar on a terminal, lines otherwise).
    echo : callable
        Where status lines go.

    Returns
    -------
    dict
        ``seconds`` per step, ``total`` seconds, ``ran`` (the notebooks executed), ``html``
        (the built folder or None) and ``pdf`` (the PDF or None).

    Raises
    ------
    hazardval.errors.InputError, hazardval.book.BookBuildError
    NotebookFailed
        After the pages that succeeded were published (see the module docstring).
    """
    check_skip(skip, only)
    root = Path(root).resolve()
    with _locked_book(root, ("notebooks/", "book/", BOOK_CONFIG), echo) as book_dir:
        plan = make_plan(root / "notebooks", quick=quick, workers=workers, scheduler=scheduler, profile=profile,
                         only=only, assignments=assignments, book_dir=book_dir, skip=skip)
        _echo_plan(plan, skip, echo)
        check_prerequisites(plan, book_dir, build=build)
        staging = Staging(root)
        staging.close()  # a killed run's copy (its checkpoints go back into book/)
        start = time.perf_counter()
        published = False
        again = Again(quick, profile, dict(assignments or {}))
        try:
            result = _reproduce_staged(root, plan, staging, build, pdf, force, progress, echo)
            published = not result["failed"]  # a failed notebook's checkpoints go back into book/
        finally:
            staging.close(salvage=not published)
        result["total"] = time.perf_counter() - start
        if result["failed"]:
            raise _run_failure(result["failed"], again)
        return result


def _echo_plan(plan, skip, echo):
    """Say which notebooks a plan adds or leaves out, and why."""
    for name, reads in plan.added.items():
        echo(f"also running {name}: it reads {', '.join(reads)}, which this run may rewrite (if it changes)")
    for name, lacking in plan.skipped.items():
        echo(f"not running {name} (it also reads {', '.join(lacking)}, which is missing); its page, if any, "
             "will be stale")
    for name, why in plan.left_out.items():
        if name not in skip:
            echo(f"leaving out {name} too: {why}")


def _waits_for(name, plan, lost):
    """``(dataset, writer)``: an input of ``name`` that a notebook of ``lost`` (failed or not run) would have
    written, or None."""
    for path in _data(name, plan.values[name], READS):
        for writer in lost:
            if path in _data(writer, plan.values[writer], WRITES):
                return path, writer
    return None


def _run_pages(root, plan, staging, force, progress, echo):
    """Execute, in order, the planned notebooks whose page key changed; a failed one does not stop the others,
    only those that read what it would have written. Return ``(seconds, failures, not_run, refreshed)``: the
    pages in ``seconds`` are published; those of ``refreshed`` took their new prose without executing."""
    book_dir, seconds, failed, not_run, refreshed = root / "book", {}, {}, {}, []
    for name, params in plan.runs:
        waits = _waits_for(name, plan, [*failed, *not_run])
        if waits:
            not_run[name] = waits
            why = "failed" if waits[1] in failed else "was not run"
            echo(f"not running {name}: it reads {waits[0]}, which {waits[1]} would have written ({waits[1]} {why})")
            continue
        where = staging.copy if staging.copy.is_dir() else book_dir
        inputs = {path: dataset_identity(where / path) for path in _data(name, plan.values[name], READS)
                  if (where / path).is_file()}
        inputs.update(file_inputs(plan.values[name]))
        key = page_key(root / "notebooks" / f"{name}.ipynb", plan.values[name], inputs)
        page = book_dir / f"{name}.ipynb"
        if ((not force or name in plan.added) and page.is_file() and recorded_key(page) == key
                and page_failure(page) is None and not stale_pages(book_dir, [name])):
            if _prose_refreshed(root, name, staging):
                seconds[name] = 0.0  # published as a page that ran: its prose is new, its outputs are not
                refreshed.append(name)
                echo(f"{name}: code up to date (key {key[:12]}); its prose refreshed from the notebook")
            else:
                echo(f"{name}: up to date (key {key[:12]})")
            continue
        if not staging.copy.is_dir():
            staging.prepare()
        shown = ", ".join(f"{k}={v!r}" for k, v in params.items()) or "defaults"
        echo(f"running {name} ({shown})")
        t0 = time.perf_counter()
        output = staging.copy / f"{name}.ipynb"
        output.unlink(missing_ok=True)  # the copy of the last good page
        try:
            run_notebook(name, params, notebooks_dir=root / "notebooks", book_dir=staging.copy, output=output,
                         progress=progress)
        except NotebookFailed as error:
            failed[name] = _kept_failure(error, staging, name)
            echo(f"{name} failed (kept as {failed[name].output}); the notebooks that do not read what it writes "
                 "go on")
            continue
        record_key(output, key)
        seconds[name] = time.perf_counter() - t0
    return seconds, failed, not_run, refreshed


def _prose_refreshed(root, name, staging) -> bool:
    """Whether the source notebook's markdown differs from the executed page's; if so the staged page
    gets the new prose (:func:`~hazardval.book.provenance.refresh_prose`), its outputs unchanged."""
    source = root / "notebooks" / f"{name}.ipynb"
    if not refresh_prose(root / "book" / f"{name}.ipynb", source):
        return False
    if not staging.copy.is_dir():
        staging.prepare()
    staged = staging.copy / f"{name}.ipynb"
    return refresh_prose(staged, source, staged)


def _page_moves(plan, staging, book_dir, ran, failed, not_run):
    """The moves and removals that publish the pages ``ran`` and every dataset they wrote, but what a notebook of
    ``failed`` wrote (nor its checkpoint: it goes back into book/ as a run's checkpoints do)."""
    moves = [(staging.copy / f"{name}.ipynb", book_dir / f"{name}.ipynb") for name in ran]
    # Every planned page that is now good (run or up to date): an older failed run of it is obsolete.
    removals = [book_dir / f"{name}.failed.ipynb" for name, _ in plan.runs
                if name not in failed and name not in not_run]
    held = {path for name in failed for path in _data(name, plan.values[name], WRITES)}
    for data_dir in sorted({plan.values[name].get("data_dir", "data") for name in ran}):
        new, old = staging.copy / data_dir, book_dir / data_dir
        present = {entry.name for entry in new.iterdir()} if new.is_dir() else set()
        moves += [(new / entry, old / entry) for entry in sorted(present) if not entry.startswith(".")
                  and str(Path(data_dir) / entry.removesuffix(".partial")) not in held]
        # a checkpoint the run consumed
        removals += [entry for entry in (old.iterdir() if old.is_dir() else ())
                     if entry.name.endswith(".partial") and entry.name not in present]
    return moves, removals


def _reproduce_staged(root, plan, staging, build, pdf, force, progress, echo):
    """Execute the planned notebooks whose page key changed, build (when none failed), and publish."""
    book_dir = root / "book"
    seconds, failed, not_run, refreshed = _run_pages(root, plan, staging, force, progress, echo)
    ran = list(seconds)
    moves, removals = _page_moves(plan, staging, book_dir, ran, failed, not_run)
    html = made = None
    if build and failed:
        echo(f"not building the book: {', '.join(failed)} failed (book/_build keeps the last good book)")
    elif build:
        staging.out.mkdir(parents=True, exist_ok=True)
        source = staging.copy if ran else book_dir
        if plan.left_out:
            from .leave_out import book_without

            source = book_without(source, plan.left_out, staging.folder / "source")
            echo(f"building the book without {', '.join(plan.left_out)}")
        book_moves, made = _book_steps(root, source, staging.out, pdf, False, echo, seconds)
        moves += book_moves
        html = book_dir / "_build" / "html"
    publish(root, moves, removals)
    if failed and ran:
        echo(f"published the pages that succeeded: {', '.join(ran)}")
    return {"seconds": seconds, "ran": ran, "refreshed": refreshed, "html": html, "pdf": made,
            "failed": list(failed.values()), "not_run": list(not_run)}


def _book_steps(root, source, out, pdf, force, echo, seconds):
    """Build the HTML of ``source`` and typeset its PDF into ``out``, each only when what it is
    made from changed (or forced); return the moves that publish them and the PDF's final path."""
    from .build import RECORD, build_record, run_build
    from .pdf import PDF_NAME, publish_pdf

    book_build, new_build = root / "book" / "_build", out / "_build"
    key = book_digest(source, root / BOOK_CONFIG)
    record = build_record(book_build)
    rebuild = force or record.get("html") != key
    typeset = pdf is True or (pdf is None and (rebuild or record.get("pdf") != key))
    current_pdf = book_build / "html" / f"{PDF_NAME}.pdf"
    if not rebuild:
        echo(f"book/_build/html is up to date (key {key[:12]})")
        if not typeset:
            return [], current_pdf if current_pdf.is_file() else None
    else:
        echo("building the book (warnings are errors)")
        t0 = time.perf_counter()
        run_build(root, source_dir=source, config=root / BOOK_CONFIG, output_base=out)
        seconds["build"] = time.perf_counter() - t0
    made = None
    (new_build / "html").mkdir(parents=True, exist_ok=True)
    if typeset:  # the whole book as one PDF beside the staged HTML; a failure is one line
        echo("typesetting the PDF supplement")
        done = publish_pdf(root, new_build / "html", book_dir=source, output_dir=out, echo=echo)
        if done is not None:
            seconds["pdf"], made = done["seconds"], done["pdf"]
    kept = _carry_pdf(current_pdf, new_build / "html", echo) if rebuild and not made else None
    # A kept PDF keeps its key: a later run that may typeset (the default) sees whether it is stale.
    pdf_key = key if made else record.get("pdf") if kept or not rebuild else None
    (new_build / RECORD).write_text(json.dumps({"html": key, "pdf": pdf_key}))
    if rebuild:
        return [(new_build, book_build)], current_pdf if made or kept else None
    moves = [(made, current_pdf)] if made else []
    return moves + [(new_build / RECORD, book_build / RECORD)], current_pdf if current_pdf.is_file() or made else None


def _carry_pdf(current, html, echo):
    """Copy the PDF of the last build (``current``) into the new build's ``html`` folder, which will replace the
    last build's: the HTML rebuilt without typesetting (``--no-pdf``, or a failed typesetting) keeps the PDF the
    intro page links, which the run did not make. Return the copy, or None when there was no PDF."""
    if not (current.is_file() or current.is_symlink()):
        return None
    shutil.copy2(current, html / current.name, follow_symlinks=False)
    echo(f"kept the PDF supplement of the last build ({current.name}); it may be older than the pages, and a run "
         "that typesets (without --no-pdf) replaces it")
    return html / current.name


def build_existing(root=".", *, allow_stale=False, pdf=None, force=False, echo=print, skip=()):
    """Build the book from the executed notebooks in ``book/`` (the Python form of ``hazardval build``).

    The HTML is rebuilt, and the PDF typeset, only when what they are made from changed
    (see :func:`reproduce_book`'s ``pdf``), or with ``force``. The pages of ``skip``, and
    the readers of what they write when that is not in ``book/``, are left out of the book
    (:func:`hazardval.book.leave_out.book_without`).

    Returns
    -------
    dict
        ``html`` (the built folder), ``pdf`` (or None) and ``seconds`` per step.

    Raises
    ------
    hazardval.errors.InputError
        A page is missing, a failed run, or stale (unless ``allow_stale``); an unknown page to ``skip``.
    hazardval.book.BookBuildError
    """
    check_skip(skip)
    root = Path(root).resolve()
    with _locked_book(root, ("book/", BOOK_CONFIG), echo) as book_dir:
        out_pages = left_out(skip, {}, book_dir)
        for name, why in out_pages.items():
            echo(f"leaving out {name}: {why}")
        _check_pages(book_dir, [name for name in NOTEBOOKS if name not in out_pages], allow_stale, echo)
        seconds = {}
        with tempfile.TemporaryDirectory(prefix=".build-staging-", dir=root, ignore_cleanup_errors=True) as out:
            source = book_dir
            if out_pages:
                from .leave_out import book_without

                source = book_without(book_dir, out_pages, Path(out) / "source")
            moves, made = _book_steps(root, source, Path(out), pdf, force, echo, seconds)
            publish(root, moves)
        return {"html": book_dir / "_build" / "html", "pdf": made, "seconds": seconds}


def _check_pages(book_dir, names, allow_stale, echo):
    """Refuse a page of ``names`` that is a failed run or missing, or stale (unless ``allow_stale``)."""
    for name in names:  # a failed run first: the page is there, and it must not be built
        failure = (book_dir / f"{name}.ipynb").is_file() and page_failure(book_dir / f"{name}.ipynb")
        if failure:
            raise InputError(f"{book_dir / (name + '.ipynb')} is a failed run ({failure}); the book keeps "
                             f"its last good build; rerun it: hazardval reproduce --only {name}, or build the "
                             f"book without it: hazardval build --skip {name}")
    missing = [n for n in names if not (book_dir / f"{n}.ipynb").is_file()]
    if missing:
        name = missing[0]
        failed = book_dir / f"{name}.failed.ipynb"
        last = f" (its last run failed: {failed})" if failed.is_file() else ""
        raise InputError(
            f"{book_dir / (name + '.ipynb')} is missing{last}; run it first, e.g. hazardval reproduce --only "
            f"{name}, or from book/: papermill ../notebooks/{name}.ipynb {name}.ipynb; or build the book "
            f"without it: hazardval build --skip {name}")
    for name, reasons in stale_pages(book_dir, names).items():
        if not allow_stale:
            raise InputError(f"{book_dir / (name + '.ipynb')} is stale ({reasons[0]}); rerun it "
                             f"(hazardval reproduce --only {name}) or pass --allow-stale")
        echo(f"warning: {name} is stale ({reasons[0]})")
