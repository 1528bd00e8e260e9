"""Reproduce the paper: run the book's notebooks in order, then build the book.

* The ``hazardval reproduce`` command (:func:`reproduce`) and its Python form
  :func:`reproduce_book`. Before any work: every ``-p`` value is parsed by its declared
  type and checked (:mod:`hazardval.book.parameters`), the notebooks that read a dataset
  a rerun notebook rewrites are added to the run, and every page the book needs must
  exist and be up to date.
* The run happens in a staging copy of ``book/`` (``.book-staging/``):
  notebooks execute there under papermill (working directory: the copy, so datasets land
  in its ``data/``), then the book is built from the copy. Only when everything
  succeeded are the new notebooks, datasets and HTML moved into ``book/``. A failing
  notebook stops the run with its name, cell and error; its executed copy is kept as
  ``book/NN.failed.ipynb`` beside the last good ``book/NN.ipynb``, which is unchanged,
  and the sweeps' checkpoints are kept for a resume.
* The ``hazardval build`` command (:func:`build`) builds the HTML from the executed
  notebooks already in ``book/`` (e.g. after plain ``papermill`` runs), refusing missing
  or stale pages.
"""

from __future__ import annotations

import os
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import click

from .._click import CONTEXT
from ..errors import BuildError, HazardvalError, InputError
from . import parameters as P


#: The book's notebooks, in the order they run.
NOTEBOOKS = ("01_theory", "02_case_study", "03_stage1", "04_stage2", "05_reproduction_report", "06_calibration")

#: Parameters of ``--quick`` (what CI runs): few seeds, same code paths.
QUICK_PARAMETERS = {
    "01_theory": {},
    "02_case_study": {},  # a few seconds at its defaults
    "03_stage1": {"seeds": 6},
    "04_stage2": {"seeds": 3},
    "05_reproduction_report": {},
    "06_calibration": {"budget": 8, "seeds": 4, "batch": 4, "validate": 2, "stage1_seeds": 6, "stage2_seeds": 3,
                       "case_seeds": 10, "effects_seeds": 4, "delta_seeds": 4, "robustness_settings": 2, "robustness_seeds_stage1": 3,
                       "robustness_seeds_stage2": 2, "n_boot": 200},
}

#: Parameters the command itself passes to every notebook that has them.
ENGINE_PARAMETERS = ("workers", "scheduler", "profile")

#: Datasets each notebook writes and reads, relative to its ``data_dir`` parameter.
WRITES = {"01_theory": ("theory.nc",), "02_case_study": ("case_study.nc",), "03_stage1": ("stage1.nc",),
          "04_stage2": ("stage2.nc",),
          "06_calibration": ("calibration.nc", "calibration_spec_stage1.nc", "calibration_spec_stage2.nc",
                             "calibration_calibrated_stage1.nc", "calibration_calibrated_stage2.nc",
                             "calibration_effects.nc", "claims_robustness.csv")}
READS = {"05_reproduction_report": ("stage1.nc", "stage2.nc")}

#: The staging copy of ``book/`` (in the repository root), and the lock of a run.
STAGING = ".book-staging"


#: A notebook parameter that is malformed or not in the notebook's parameters cell, or a run
#: that cannot make a complete, up-to-date book: an :class:`~hazardval.errors.InputError`
#: (this name is kept for the callers that still catch it).
ParameterError = InputError


class NotebookFailed(BuildError):
    """A notebook raised during execution.

    A user-facing failure (the notebook, its cell and the error are named), so
    :func:`hazardval.cli.main` reports it as one line ``hazardval: error: ...`` with exit
    status 2.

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

    def __init__(self, notebook, ename, evalue, output, cell=None, line="", note=""):
        self.notebook, self.ename, self.evalue, self.output = notebook, ename, evalue, Path(output)
        self.cell, self.line = cell, line
        first = (str(evalue).strip().splitlines() or [""])[0]
        where = f" in cell {cell} ({line!r})" if cell is not None else ""
        super().__init__(f"notebook {notebook} failed{where}: {ename}: {first} (executed notebook kept in {output}"
                         f"{note})")


class Text(str):
    """A parameter value as typed on the command line (parsed by the declared type)."""


# ---------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------


def notebook_parameters(path) -> dict:
    """The parameters of a notebook's ``parameters`` cell: ``{name: default as written}``."""
    return {name: p.default_source for name, p in P.declared(P.notebook_cell(path)).items()}


def parse_assignments(items) -> dict:
    """Split ``-p NOTEBOOK:KEY=VALUE`` options into ``{notebook: {key: Text(value)}}``.

    The values stay text here; :func:`plan_runs` parses each by the type its notebook
    declares (nothing is guessed: ``010`` is not 8 and ``no`` is not False).

    Raises
    ------
    ParameterError
        Malformed item or unknown notebook.
    """
    out: dict[str, dict] = {}
    for item in items:
        target, sep, value = item.partition("=")
        name, colon, key = target.partition(":")
        name, key = name.strip(), key.strip()
        if not sep or not colon or not name or not key:
            raise ParameterError(f"-p expects NOTEBOOK:KEY=VALUE; got {item!r}")
        if name not in NOTEBOOKS:
            raise ParameterError(f"-p names an unknown notebook {name!r}; allowed: {', '.join(NOTEBOOKS)}")
        if key in P.DEPRECATED_PARAMETERS:
            print(f"hazardval: note: -p {name}:{key} is deprecated; use {name}:{P.DEPRECATED_PARAMETERS[key]}",
                  file=sys.stderr)
            key = P.DEPRECATED_PARAMETERS[key]
        out.setdefault(name, {})[key] = Text(value)
    return out


def validate_parameters(plan, notebooks_dir) -> dict:
    """Check every planned parameter name against its notebook's parameters cell.

    Returns
    -------
    dict
        ``{notebook name: {name: Parameter}}``; each notebook is read once.

    Raises
    ------
    ParameterError
        One line naming the notebook and the parameter and listing the allowed ones,
        or naming a missing notebook.
    """
    found = {}
    for name, params in plan:
        path = Path(notebooks_dir) / f"{name}.ipynb"
        if not path.is_file():
            raise ParameterError(f"notebook {name} not found: {path} is missing")
        allowed = found[name] = P.declared(P.notebook_cell(path))
        for key in params:
            if key not in allowed:
                listed = ", ".join(allowed) or "none"
                raise ParameterError(f"notebook {name} has no parameter {key!r}; allowed: {listed}")
    return found


def _typed(name, key, value, parameter):
    if isinstance(value, Text) or (isinstance(value, str) and parameter.kind.base != "str"):
        return P.parse_text(key, value, parameter.kind, notebook=name)
    return P.check_type(key, value, parameter.kind, notebook=name)


def _limit_hint(name):
    return "-p " + name + ':limits={{"{name}": "{value}"}}'


def _typed_values(name, params, declared):
    """The given parameters of one notebook, parsed and checked with its defaults."""
    try:
        given = {key: _typed(name, key, value, declared[key]) for key, value in params.items()}
        values = {key: p.default for key, p in declared.items()} | given
        P.check_notebook_values(name, declared, values, limit_hint=_limit_hint(name))
    except HazardvalError as error:
        raise ParameterError(str(error)) from None
    data_dir = values.get("data_dir")
    if data_dir is not None and (Path(data_dir).is_absolute() or ".." in Path(data_dir).parts):
        raise ParameterError(f"notebook {name}: parameter data_dir must be a folder inside book/; got {data_dir!r}")
    return given, values


def _data(name, values, table):
    return [str(Path(values.get("data_dir", "data")) / file) for file in table.get(name, ())]


def _dependents(chosen, values, book_dir=None):
    """``chosen`` plus the notebooks that read what a chosen one writes, in book order.

    A reader whose other inputs are neither written by the run nor in ``book_dir`` is
    not added (it could not run); it is returned in ``skipped`` with what it lacks.
    """
    written = {path for name in chosen for path in _data(name, values[name], WRITES)}
    added, skipped = {}, {}
    for name in NOTEBOOKS:
        if name in chosen:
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
    """

    runs: list
    values: dict
    added: dict
    skipped: dict


def make_plan(notebooks_dir, *, quick=False, workers=None, scheduler=None, profile=None, only=(), assignments=None,
              book_dir=None) -> ReproducePlan:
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
        missing there is not added (:attr:`Plan.skipped`).

    Returns
    -------
    Plan
    """
    assignments = assignments or {}
    for name in only:
        if name not in NOTEBOOKS:
            raise ParameterError(f"--only names an unknown notebook {name!r}; allowed: {', '.join(NOTEBOOKS)}")
    for name in assignments:
        if only and name not in only:
            raise ParameterError(f"-p sets parameters of {name}, which --only leaves out")
    base = {name: dict(QUICK_PARAMETERS.get(name, {})) if quick else {} for name in NOTEBOOKS}
    # The engine parameters need no name check: each goes only to the notebooks that have it.
    declared = validate_parameters([(name, {**base[name], **assignments.get(name, {})}) for name in NOTEBOOKS],
                                   notebooks_dir)
    given = {"workers": workers, "scheduler": scheduler, "profile": profile}
    engine = {key: given[key] for key in ENGINE_PARAMETERS if given[key] is not None}
    requested = {name: {**base[name], **{k: v for k, v in engine.items() if k in declared[name]},
                        **assignments.get(name, {})} for name in NOTEBOOKS}
    typed = {name: _typed_values(name, requested[name], declared[name]) for name in NOTEBOOKS}
    chosen = [n for n in NOTEBOOKS if not only or n in only]
    names, added, skipped = _dependents(chosen, {name: v for name, (_, v) in typed.items()}, book_dir)
    return ReproducePlan(runs=[(name, typed[name][0]) for name in names], values={name: typed[name][1] for name in names},
                added=added, skipped=skipped)


def plan_runs(notebooks_dir, **options):
    """The :attr:`Plan.runs` of :func:`make_plan` (same options)."""
    return make_plan(notebooks_dir, **options).runs


def check_prerequisites(plan, values, book_dir, *, build=True):
    """Refuse, before any work, a run that would fail or leave the book incomplete or stale.

    * every dataset a planned notebook reads is written by an earlier one or is in ``book/``;
    * with ``build``, every page not rerun exists in ``book/`` and is up to date
      (:func:`hazardval.book.provenance.stale_pages`).

    Parameters
    ----------
    plan : list of (str, dict)
    values : dict
        ``{notebook: every parameter's value}`` (see :func:`plan_runs`).
    book_dir : path-like
    build : bool, default True
    """
    from .provenance import stale_pages

    book_dir = Path(book_dir)
    names = [name for name, _ in plan]
    written = set()
    for name in names:
        for path in _data(name, values[name], READS):
            if path not in written and not (book_dir / path).is_file():
                writer = next((n for n in NOTEBOOKS if Path(path).name in WRITES.get(n, ())), None)
                also = f"; run {writer} too (add --only {writer})" if writer else ""
                raise ParameterError(f"{name} reads {path}, which is not in {book_dir}{also}")
        written.update(_data(name, values[name], WRITES))
    if not build:
        return
    others = [n for n in NOTEBOOKS if n not in names]
    missing = [n for n in others if not (book_dir / f"{n}.ipynb").is_file()]
    if missing:
        raise ParameterError(f"the book needs {book_dir / (missing[0] + '.ipynb')}, which is missing; add --only "
                             f"{missing[0]} (or drop --only to run every notebook)")
    stale = stale_pages(book_dir, others)
    if stale:
        name, reasons = next(iter(stale.items()))
        raise ParameterError(f"{book_dir / (name + '.ipynb')} is stale ({reasons[0]}); add --only {name} to rerun it")


# ---------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------


def _kernel_manager_class():
    """Kernels over IPC sockets: nothing on TCP (ipykernel warns about unencrypted TCP)."""
    from jupyter_client.manager import AsyncKernelManager

    class IPCKernelManager(AsyncKernelManager):
        def __init__(self, **kwargs):
            kwargs.setdefault("transport", "ipc")
            super().__init__(**kwargs)

    return IPCKernelManager


#: Cells papermill adds to an executed notebook (not in the source notebook).
_ADDED_TAGS = ("injected-parameters", "papermill-error-cell-tag")


def _failed_cell(executed):
    """``(index in the source notebook, first source line)`` of the cell that raised."""
    index = 0
    for cell in executed.cells:
        if any(tag in cell.get("metadata", {}).get("tags", []) for tag in _ADDED_TAGS):
            continue
        if any(output.get("output_type") == "error" for output in cell.get("outputs", [])):
            return index, (cell.source.strip().splitlines() or [""])[0]
        index += 1
    return None, ""


def run_notebook(name, parameters, *, notebooks_dir, book_dir, output=None, progress=True):
    """Execute one notebook with papermill into ``output`` (default ``book_dir/<name>.ipynb``),
    working directory ``book_dir``.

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
    bar = {"desc": name, "file": sys.stderr} if progress and sys.stderr.isatty() else False
    try:
        papermill.execute_notebook(str(source), str(output), parameters=dict(parameters), cwd=str(book_dir),
                                   progress_bar=bar, log_output=False,
                                   kernel_manager_class=_kernel_manager_class())
    except PapermillExecutionError as error:
        cell, line = _failed_cell(nbformat.read(str(output), as_version=4))
        raise NotebookFailed(name, error.ename, error.evalue, output, cell=cell, line=line) from None
    return output


class Staging:
    """The staging copy of ``book/`` a run works in (see the module docstring)."""

    def __init__(self, root: Path):
        self.root, self.book = root, root / "book"
        self.folder = root / STAGING
        self.copy, self.out = self.folder / "book", self.folder / "out"

    def prepare(self):
        """Recover the checkpoints of a killed run, then make a fresh linked copy of ``book/``."""
        if self.copy.is_dir():
            self.salvage_checkpoints()
        shutil.rmtree(self.folder, ignore_errors=True)
        self.folder.mkdir()
        # Copies, not hard links: a notebook may rewrite a file in place (pandas.to_csv,
        # xarray.to_netcdf), which through a link would change book/ itself.
        shutil.copytree(self.book, self.copy, symlinks=True,
                        ignore=shutil.ignore_patterns("_build", "*.failed.ipynb", ".*"))

    def salvage_checkpoints(self):
        """Move the sweeps' checkpoints (``*.partial``) of the copy back into ``book/``."""
        for partial in sorted(self.copy.rglob("*.partial")):
            if partial.is_dir() and not partial.is_symlink():
                target = self.book / partial.relative_to(self.copy)
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.rmtree(target, ignore_errors=True)
                os.replace(partial, target)

    def notebook(self, name) -> Path:
        """Where the run writes the executed notebook ``name`` (its old copy removed first)."""
        path = self.copy / f"{name}.ipynb"
        path.unlink(missing_ok=True)
        return path

    def keep_failed(self, name) -> Path:
        kept = self.book / f"{name}.failed.ipynb"
        source = self.copy / f"{name}.ipynb"
        if source.is_file():
            os.replace(source, kept)
        return kept

    def publish(self, names, data_dirs, built):
        """Move the run's results into ``book/``: notebooks, datasets, then the HTML."""
        from .build import swap_in

        for name in names:
            os.replace(self.copy / f"{name}.ipynb", self.book / f"{name}.ipynb")
            (self.book / f"{name}.failed.ipynb").unlink(missing_ok=True)
        for data_dir in sorted(set(data_dirs)):
            _mirror(self.copy / data_dir, self.book / data_dir)
        if built:
            swap_in(self.out / "_build", self.book / "_build")

    def close(self):
        shutil.rmtree(self.folder, ignore_errors=True)


def _mirror(new: Path, old: Path):
    """Make the folder ``old`` hold what ``new`` holds (``new`` began as a linked copy of it)."""
    if not new.is_dir():
        return
    old.mkdir(parents=True, exist_ok=True)
    for entry in new.iterdir():
        if entry.name.startswith("."):
            continue  # lock files of the run
        target = old / entry.name
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(target, ignore_errors=True)
        os.replace(entry, target)
    present = {entry.name for entry in new.iterdir()}
    for entry in list(old.iterdir()):
        if entry.name not in present and not entry.name.startswith(".") and entry.name.endswith(".partial"):
            shutil.rmtree(entry, ignore_errors=True)  # a checkpoint the run consumed


def _run_all(plan, staging, notebooks_dir, progress, echo):
    seconds = {}
    for name, params in plan:
        shown = ", ".join(f"{k}={v!r}" for k, v in params.items()) or "defaults"
        echo(f"running {name} ({shown})")
        t0 = time.perf_counter()
        try:
            run_notebook(name, params, notebooks_dir=notebooks_dir, book_dir=staging.copy,
                         output=staging.notebook(name), progress=progress)
        except NotebookFailed as error:
            raise _kept_failure(error, staging, name) from None
        seconds[name] = time.perf_counter() - t0
    return seconds


def _kept_failure(error, staging, name):
    """The failure as the user sees it: the failed run kept beside the last good page."""
    from ..experiments.sweep import PYTHON_FRESH_HINT

    kept = staging.keep_failed(name)
    last = staging.book / f"{name}.ipynb"
    unchanged = f"; {last} is unchanged" if last.is_file() else ""
    # The notebook ran in the copy of book/; a checkpoint is discarded with its parameter.
    evalue = str(error.evalue).replace(PYTHON_FRESH_HINT, f"pass -p {name}:fresh=true")
    return NotebookFailed(name, error.ename, evalue, kept, cell=error.cell, line=error.line,
                          note=f"{unchanged}; paths in the error are relative to book/")


def reproduce_book(root=".", *, quick=False, workers=None, scheduler=None, profile=None, only=(), assignments=None,
                   build=True, progress=True, echo=print):
    """Run the notebooks in order, then build the book (the Python form of ``hazardval reproduce``).

    Parameters
    ----------
    root : path-like, default "."
        Repository root: holds ``notebooks/``, ``book/`` and ``_config.yml``.
    quick, workers, scheduler, profile, only, assignments
        See :func:`make_plan`.
    build : bool, default True
        Build ``book/_build/html`` (warnings are errors) after the notebooks.
    progress : bool, default True
        Show papermill's cell progress on a terminal (plain status lines otherwise).
    echo : callable
        Where status lines go.

    Returns
    -------
    dict
        ``seconds`` per notebook, ``total`` seconds and ``html`` (the built folder or None).

    Raises
    ------
    ParameterError, NotebookFailed, hazardval.book.BookBuildError
    """
    from ..experiments.files import output_lock

    root = Path(root).resolve()
    notebooks_dir, book_dir = root / "notebooks", root / "book"
    if not notebooks_dir.is_dir() or not book_dir.is_dir() or not (root / "_config.yml").is_file():
        raise ParameterError(f"{root} is not the repository root (needs notebooks/, book/ and _config.yml); "
                             "run from the root or pass --root")
    plan = make_plan(notebooks_dir, quick=quick, workers=workers, scheduler=scheduler, profile=profile, only=only,
                     assignments=assignments, book_dir=book_dir)
    for name, reads in plan.added.items():
        echo(f"also running {name}: it reads {', '.join(reads)}, which this run rewrites")
    for name, lacking in plan.skipped.items():
        echo(f"not running {name} (it also reads {', '.join(lacking)}, which is missing); its page, if any, "
             "will be stale")
    with output_lock(book_dir, name="book"):
        check_prerequisites(plan.runs, plan.values, book_dir, build=build)
        data_dirs = [plan.values[name].get("data_dir", "data") for name, _ in plan.runs]
        return _reproduce_staged(root, plan.runs, data_dirs, notebooks_dir, build, progress, echo)


def _reproduce_staged(root, plan, data_dirs, notebooks_dir, build, progress, echo):
    staging = Staging(root)
    staging.prepare()
    start = time.perf_counter()
    published = False
    pdf = None
    try:
        seconds = _run_all(plan, staging, notebooks_dir, progress, echo)
        html = None
        if build:
            from .build import run_build

            echo("building the book (warnings are errors)")
            t0 = time.perf_counter()
            run_build(root, source_dir=staging.copy, config=root / "_config.yml", output_base=staging.out)
            seconds["build"] = time.perf_counter() - t0
            html = staging.book / "_build" / "html"
            pdf = _pdf_supplement(root, staging, echo, seconds)
        staging.publish([name for name, _ in plan], data_dirs, built=build)
        published = True
    finally:
        if not published:
            staging.salvage_checkpoints()
        staging.close()
    return {"seconds": seconds, "total": time.perf_counter() - start, "html": html,
            "pdf": html / pdf.name if pdf is not None else None}


def _pdf_supplement(root, staging, echo, seconds):
    # The whole book as one PDF beside the staged HTML (hazardval.book.pdf); a failure is one line.
    from .pdf import publish_pdf

    echo("typesetting the PDF supplement")
    made = publish_pdf(root, staging.out / "_build" / "html", book_dir=staging.copy, output_dir=staging.out, echo=echo)
    if made is None:
        return None
    seconds["pdf"] = made["seconds"]
    return made["pdf"]


def _echo_build_error(error):
    # hazardval.cli.main reports ParameterError and NotebookFailed (one line, exit 2);
    # a failed build also shows its warnings and the tail of its log.
    lines = str(error).strip().splitlines()
    click.echo(f"hazardval: error: {lines[0]}", err=True)
    click.echo("\n".join(lines[1:]), err=True)
    sys.exit(2)


@click.command(context_settings=CONTEXT)
@click.option("--quick", is_flag=True, help="Small parameters (6 Stage 1 seeds, 3 Stage 2 seeds, ...): what CI runs.")
@click.option("--workers", type=click.IntRange(min=1), help="Local worker processes of the sweeps (default: all cores).")
@click.option("--scheduler", metavar="ADDR", help="Address of an existing dask scheduler for the sweeps, e.g. tcp://127.0.0.1:8786 (default: run locally).")
@click.option("--only", multiple=True, metavar="NAME",
              help=f"Run only this notebook, and those that read what it writes; repeatable ({', '.join(NOTEBOOKS)}) "
                   "(default: all, in this order).")
@click.option("-p", "--parameter", "parameters", multiple=True, metavar="NOTEBOOK:KEY=VALUE",
              help="A notebook parameter, e.g. -p 03_stage1:seeds=20, parsed by the type the notebook declares "
                   "(lists as a,b or JSON, dicts as JSON, null for None); repeatable (default: the notebook's own, "
                   "or --quick's).")
@click.option("--profile", type=click.Choice(["spec", "calibrated"]),
              help="The profile of the Stage 1 and Stage 2 pages (default: the book's, the one that fits the held-out "
                   "Table 3 best).")
@click.option("--build/--no-build", default=True, help="Build book/_build/html after the notebooks.")
@click.option("--root", type=click.Path(file_okay=False), default=".", help="Repository root.")
@click.option("--progress/--no-progress", default=True, help="Show papermill's cell progress on a terminal.")
def reproduce(quick, workers, scheduler, only, parameters, profile, build, root, progress):
    """Run every notebook in order with papermill, then build the book; book/ changes only on success.

    A bad parameter, a missing input or a page left stale fails before any work. A failing
    notebook stops the command with its name, cell and error (exit 2); its executed copy
    is kept as book/NN.failed.ipynb beside the last good page, and the sweeps' checkpoints
    are kept, so the same command resumes.
    """
    from .build import BookBuildError

    try:
        result = reproduce_book(root, quick=quick, workers=workers, scheduler=scheduler, profile=profile, only=only,
                                assignments=parse_assignments(parameters), build=build, progress=progress,
                                echo=click.echo)
    except BookBuildError as error:
        _echo_build_error(error)
    for name, value in result["seconds"].items():
        click.echo(f"  {name:<24s} {value:8.1f} s")
    where = f"; book in {result['html']}" if result["html"] else ""
    where += f"; PDF {result['pdf']}" if result.get("pdf") else ""
    click.echo(f"reproduced in {result['total']:.1f} s{where}")


def build_existing(root=".", *, allow_stale=False, echo=print) -> Path:
    """Build the book from the executed notebooks in ``book/`` (the Python form of ``hazardval build``).

    Raises
    ------
    ParameterError
        A page is missing, or stale (unless ``allow_stale``).
    hazardval.book.BookBuildError
    """
    from ..experiments.files import output_lock
    from .build import build_book
    from .provenance import stale_pages

    root = Path(root).resolve()
    book_dir = root / "book"
    if not book_dir.is_dir() or not (root / "_config.yml").is_file():
        raise ParameterError(f"{root} is not the repository root (needs book/ and _config.yml); run from the root "
                             "or pass --root")
    with output_lock(book_dir, name="book"):
        missing = [n for n in NOTEBOOKS if not (book_dir / f"{n}.ipynb").is_file()]
        if missing:
            raise ParameterError(
                f"{book_dir / (missing[0] + '.ipynb')} is missing; run it first, e.g. hazardval reproduce --only "
                f"{missing[0]}, or from book/: papermill ../notebooks/{missing[0]}.ipynb {missing[0]}.ipynb")
        for name, reasons in stale_pages(book_dir, NOTEBOOKS).items():
            if not allow_stale:
                raise ParameterError(f"{book_dir / (name + '.ipynb')} is stale ({reasons[0]}); rerun it "
                                     f"(hazardval reproduce --only {name}) or pass --allow-stale")
            echo(f"warning: {name} is stale ({reasons[0]})")
        return build_book(root)


@click.command(context_settings=CONTEXT)
@click.option("--root", type=click.Path(file_okay=False), default=".", help="Repository root.")
@click.option("--allow-stale", is_flag=True, help="Build even when a page used datasets that have changed since.")
def build(root, allow_stale):
    """Build book/_build/html from the executed notebooks already in book/.

    For notebooks run with plain papermill (from book/: papermill ../notebooks/NN.ipynb
    NN.ipynb). Every page must exist and match the datasets it used; the HTML is built
    in a staging folder and replaces book/_build only on success.
    """
    from .build import BookBuildError

    t0 = time.perf_counter()
    try:
        html = build_existing(root, allow_stale=allow_stale, echo=click.echo)
    except BookBuildError as error:
        _echo_build_error(error)
    click.echo(f"built in {time.perf_counter() - t0:.1f} s; book in {html}")
