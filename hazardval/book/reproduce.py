"""Reproduce the paper: run the book's notebooks in order, then build the book.

* The ``hazardval reproduce`` command (:func:`reproduce`) and its Python form
  :func:`reproduce_book`: every notebook of ``notebooks/`` runs under papermill into
  ``book/<name>.ipynb`` (working directory ``book/``, so datasets land in
  ``book/data/``), then :func:`hazardval.book.build_book` builds ``book/_build/html``
  with warnings as errors. Notebook parameters are checked against each notebook's
  ``parameters`` cell before any work starts.
* The tables the notebooks show live in :mod:`hazardval.analysis`.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from .._click import CONTEXT
from ..errors import HazardvalError


#: The book's notebooks, in the order they run.
NOTEBOOKS = ("01_theory", "02_case_study", "03_stage1", "04_stage2", "05_reproduction_report")

#: Parameters of ``--quick`` (what CI runs): few seeds, same code paths.
QUICK_PARAMETERS = {
    "01_theory": {},
    "02_case_study": {},  # a few seconds at its defaults
    "03_stage1": {"seeds": 6},
    "04_stage2": {"seeds": 3},
    "05_reproduction_report": {},
}

#: Parameters the command itself passes to every notebook that has them.
ENGINE_PARAMETERS = ("workers", "scheduler")


class ParameterError(click.UsageError):
    """A notebook parameter that is malformed or not in the notebook's parameters cell."""


class NotebookFailed(HazardvalError):
    """A notebook raised during execution.

    A user-facing failure (the notebook, its cell and the error are named), so
    :func:`hazardval.cli.main` reports it as one line ``hazardval: error: ...`` with exit
    status 2.

    Attributes
    ----------
    notebook : str
        The notebook's name.
    ename, evalue : str
        The failing cell's exception name and value.
    output : pathlib.Path
        The partly executed notebook, kept for inspection.
    """

    def __init__(self, notebook, ename, evalue, output):
        self.notebook, self.ename, self.evalue, self.output = notebook, ename, evalue, Path(output)
        first = (str(evalue).strip().splitlines() or [""])[0]
        super().__init__(f"notebook {notebook} failed: {ename}: {first} (executed notebook kept in {output})")


# ---------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------


def notebook_parameters(path) -> dict:
    """The parameters of a notebook's ``parameters`` cell.

    Parameters
    ----------
    path : path-like
        The notebook.

    Returns
    -------
    dict
        ``{name: default as written}``, in the cell's order.
    """
    import ast

    import nbformat

    # Python's parser, not papermill's line parser: that one skips assignments with more
    # than one "=" (e.g. a method label such as "behavioral(alpha=0.8,eta=2)").
    found = {}
    notebook = nbformat.read(str(path), as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code" and "parameters" in cell.get("metadata", {}).get("tags", []):
            try:
                tree = ast.parse(cell.source)
            except SyntaxError:
                break
            for node in tree.body:
                if isinstance(node, ast.Assign):
                    targets = node.targets
                elif isinstance(node, ast.AnnAssign) and node.value is not None:
                    targets = [node.target]
                else:
                    continue
                for target in targets:
                    if isinstance(target, ast.Name) and target.id not in found:
                        found[target.id] = ast.get_source_segment(cell.source, node.value)
            break
    return found


def parse_assignments(items) -> dict:
    """Parse ``-p NOTEBOOK:KEY=VALUE`` options into ``{notebook: {key: value}}``.

    Values are YAML (``20`` is an int, ``[1, 2]`` a list, ``{grid_size: 21}`` a dict,
    ``null`` None); anything else stays a string.

    Raises
    ------
    ParameterError
        Malformed item or unknown notebook.
    """
    import yaml

    out: dict[str, dict] = {}
    for item in items:
        target, sep, value = item.partition("=")
        name, colon, key = target.partition(":")
        name, key = name.strip(), key.strip()
        if not sep or not colon or not name or not key:
            raise ParameterError(f"-p expects NOTEBOOK:KEY=VALUE; got {item!r}")
        if name not in NOTEBOOKS:
            raise ParameterError(f"-p names an unknown notebook {name!r}; allowed: {', '.join(NOTEBOOKS)}")
        try:
            parsed = yaml.safe_load(value)
        except yaml.YAMLError:
            parsed = value
        out.setdefault(name, {})[key] = parsed
    return out


def validate_parameters(plan, notebooks_dir) -> dict:
    """Check every planned parameter against its notebook's parameters cell.

    Parameters
    ----------
    plan : list of (str, dict)
        ``(notebook name, parameters)`` pairs.
    notebooks_dir : path-like
        Folder holding ``<name>.ipynb``.

    Returns
    -------
    dict
        ``{notebook name: its parameters}`` (see :func:`notebook_parameters`); each
        notebook is read once.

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
        allowed = found[name] = notebook_parameters(path)
        for key in params:
            if key not in allowed:
                listed = ", ".join(allowed) or "none"
                raise ParameterError(f"notebook {name} has no parameter {key!r}; allowed: {listed}")
    return found


def plan_runs(notebooks_dir, *, quick=False, workers=None, scheduler=None, only=(), assignments=None):
    """The notebooks to run and their parameters, validated.

    Parameters
    ----------
    notebooks_dir : path-like
        Folder of the source notebooks.
    quick : bool, default False
        Start from :data:`QUICK_PARAMETERS`.
    workers, scheduler : optional
        Passed to every notebook that has a ``workers`` / ``scheduler`` parameter
        (:data:`ENGINE_PARAMETERS`).
    only : sequence of str
        Run only these notebooks (default: all of :data:`NOTEBOOKS`).
    assignments : dict, optional
        ``{notebook: {key: value}}`` overrides (see :func:`parse_assignments`); they
        win over ``quick``, ``workers`` and ``scheduler``.

    Returns
    -------
    list of (str, dict)
    """
    assignments = assignments or {}
    for name in only:
        if name not in NOTEBOOKS:
            raise ParameterError(f"--only names an unknown notebook {name!r}; allowed: {', '.join(NOTEBOOKS)}")
    for name in assignments:
        if only and name not in only:
            raise ParameterError(f"-p sets parameters of {name}, which --only leaves out")
    chosen = [n for n in NOTEBOOKS if not only or n in only]
    base = {name: dict(QUICK_PARAMETERS.get(name, {})) if quick else {} for name in chosen}
    # The engine parameters need no check: each goes only to the notebooks that have it.
    allowed = validate_parameters([(name, {**base[name], **assignments.get(name, {})}) for name in chosen],
                                  notebooks_dir)
    given = {"workers": workers, "scheduler": scheduler}
    engine = {key: given[key] for key in ENGINE_PARAMETERS if given[key] is not None}
    return [(name, {**base[name], **{k: v for k, v in engine.items() if k in allowed[name]},
                    **assignments.get(name, {})})
            for name in chosen]


# ---------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------


def run_notebook(name, parameters, *, notebooks_dir, book_dir, progress=True):
    """Execute one notebook with papermill into ``book_dir/<name>.ipynb`` (cwd ``book_dir``).

    Raises
    ------
    NotebookFailed
        When a cell raises; the partly executed notebook stays in ``book_dir``.
    """
    import papermill
    from papermill.exceptions import PapermillExecutionError

    source = Path(notebooks_dir) / f"{name}.ipynb"
    output = Path(book_dir) / f"{name}.ipynb"
    try:
        papermill.execute_notebook(str(source), str(output), parameters=dict(parameters), cwd=str(book_dir),
                                   progress_bar=progress, log_output=False)
    except PapermillExecutionError as error:
        raise NotebookFailed(name, error.ename, error.evalue, output) from None
    return output


def reproduce_book(root=".", *, quick=False, workers=None, scheduler=None, only=(), assignments=None,
                   build=True, progress=True, echo=print):
    """Run the notebooks in order, then build the book (the Python form of ``hazardval reproduce``).

    Parameters
    ----------
    root : path-like, default "."
        Repository root: holds ``notebooks/``, ``book/`` and ``_config.yml``.
    quick, workers, scheduler, only, assignments
        See :func:`plan_runs`.
    build : bool, default True
        Build ``book/_build/html`` (warnings are errors) after the notebooks.
    progress : bool, default True
        Progress bars (notebooks, and papermill's cells).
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
    from tqdm.auto import tqdm

    root = Path(root).resolve()
    notebooks_dir, book_dir = root / "notebooks", root / "book"
    if not notebooks_dir.is_dir() or not book_dir.is_dir() or not (root / "_config.yml").is_file():
        raise ParameterError(f"{root} is not the repository root (needs notebooks/, book/ and _config.yml); "
                             "run from the root or pass --root")
    plan = plan_runs(notebooks_dir, quick=quick, workers=workers, scheduler=scheduler, only=only,
                     assignments=assignments)
    start = time.perf_counter()
    seconds = {}
    bar = tqdm(plan, desc="notebooks", unit="notebook", disable=not progress, position=0, leave=True)
    for name, params in bar:
        bar.set_postfix_str(name)
        shown = ", ".join(f"{k}={v!r}" for k, v in params.items()) or "defaults"
        (tqdm.write if progress else echo)(f"running {name} ({shown})")
        t0 = time.perf_counter()
        run_notebook(name, params, notebooks_dir=notebooks_dir, book_dir=book_dir, progress=progress)
        seconds[name] = time.perf_counter() - t0
    bar.close()
    html = pdf = None
    if build:
        from .build import build_book

        echo("building the book (warnings are errors)")
        t0 = time.perf_counter()
        html = build_book(root)
        seconds["build"] = time.perf_counter() - t0
        pdf = _pdf_supplement(root, html, echo, seconds)
    total = time.perf_counter() - start
    return {"seconds": seconds, "total": total, "html": html, "pdf": pdf}


def _pdf_supplement(root, html, echo, seconds):
    # The whole book as one PDF beside the HTML (hazardval.book.pdf); a failure is one line.
    from .pdf import publish_pdf

    echo("typesetting the PDF supplement")
    made = publish_pdf(root, html, echo=echo)
    if made is None:
        return None
    seconds["pdf"] = made["seconds"]
    return made["pdf"]


@click.command(context_settings=CONTEXT)
@click.option("--quick", is_flag=True, help="Small parameters (6 Stage 1 seeds, 3 Stage 2 seeds, ...): what CI runs.")
@click.option("--workers", type=click.IntRange(min=1), help="Local worker processes of the sweeps (default: all cores).")
@click.option("--scheduler", metavar="ADDR", help="Address of an existing dask scheduler for the sweeps, e.g. tcp://127.0.0.1:8786 (default: run locally).")
@click.option("--only", multiple=True, metavar="NAME", help=f"Run only this notebook; repeatable ({', '.join(NOTEBOOKS)}) (default: all, in this order).")
@click.option("-p", "--parameter", "parameters", multiple=True, metavar="NOTEBOOK:KEY=VALUE",
              help="A notebook parameter, e.g. -p 03_stage1:seeds=20 (YAML value); repeatable (default: the notebook's own, or --quick's).")
@click.option("--build/--no-build", default=True, help="Build book/_build/html after the notebooks.")
@click.option("--root", type=click.Path(file_okay=False), default=".", help="Repository root.")
@click.option("--progress/--no-progress", default=True, help="Show progress bars.")
def reproduce(quick, workers, scheduler, only, parameters, build, root, progress):
    """Run every notebook in order with papermill into book/, then build the book.

    A bad parameter fails before any work; a failing notebook stops the command with its
    name and error (exit 2) and stays in book/ to inspect.
    """
    from .build import BookBuildError

    try:
        result = reproduce_book(root, quick=quick, workers=workers, scheduler=scheduler, only=only,
                                assignments=parse_assignments(parameters), build=build, progress=progress,
                                echo=click.echo)
    except BookBuildError as error:
        # hazardval.cli.main reports ParameterError and NotebookFailed (one line, exit 2);
        # a failed build also shows its warnings and the tail of its log.
        lines = str(error).strip().splitlines()
        click.echo(f"hazardval: error: {lines[0]}", err=True)
        click.echo("\n".join(lines[1:]), err=True)
        sys.exit(2)
    for name, value in result["seconds"].items():
        click.echo(f"  {name:<24s} {value:8.1f} s")
    where = f"; book in {result['html']}" if result["html"] else ""
    where += f"; PDF {result['pdf']}" if result.get("pdf") else ""
    click.echo(f"reproduced in {result['total']:.1f} s{where}")
