"""Reproduce the paper: run the book's notebooks in order, then build the book.

Two parts:

* The ``hazardval reproduce`` command (:func:`reproduce`) and its Python form
  :func:`reproduce_book`: every notebook of ``notebooks/`` runs under papermill into
  ``book/<name>.ipynb`` (working directory ``book/``, so datasets land in
  ``book/data/``), then :func:`hazardval.book.build_book` builds ``book/_build/html``
  with warnings as errors. Notebook parameters are checked against each notebook's
  ``parameters`` cell before any work starts.
* The tables the Stage 1 / Stage 2 / reproduction-report notebooks show
  (:func:`stage1_points`, :func:`behavioral_regimes`, :func:`frontier_membership`,
  :func:`format_comparison`, :func:`paper_claims`, :func:`settings_table`). They only
  combine :mod:`hazardval.analysis` results; no model code lives here.
"""

from __future__ import annotations

import json
import logging
import math
import sys
import time
from pathlib import Path

import click
import numpy as np
import pandas as pd

from .analysis import (
    COLUMN_TITLES,
    DEGENERACY_DEFAULTS,
    PAPER_COLUMNS,
    PAPER_TABLES,
    SCENARIO_DIMS,
    degenerate,
    display_name,
    frontier_frequency,
    nondominated,
)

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


class NotebookFailed(RuntimeError):
    """A notebook raised during execution.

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
    import papermill

    logger = logging.getLogger("papermill")
    level = logger.level
    logger.setLevel(logging.ERROR)  # its "Unable to parse line" warnings are handled below
    try:
        found = {name: info["default"] for name, info in papermill.inspect_notebook(str(path)).items()}
    finally:
        logger.setLevel(level)
    # papermill's line parser skips assignments with more than one "=" (e.g. a method
    # label such as "behavioral(alpha=0.8,eta=2)"); Python's parser does not.
    notebook = nbformat.read(str(path), as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code" and "parameters" in cell.get("metadata", {}).get("tags", []):
            try:
                tree = ast.parse(cell.source)
            except SyntaxError:
                break
            for node in tree.body:
                targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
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


def validate_parameters(plan, notebooks_dir) -> None:
    """Check every planned parameter against its notebook's parameters cell.

    Parameters
    ----------
    plan : list of (str, dict)
        ``(notebook name, parameters)`` pairs.
    notebooks_dir : path-like
        Folder holding ``<name>.ipynb``.

    Raises
    ------
    ParameterError
        One line naming the notebook and the parameter and listing the allowed ones,
        or naming a missing notebook.
    """
    for name, params in plan:
        path = Path(notebooks_dir) / f"{name}.ipynb"
        if not path.is_file():
            raise ParameterError(f"notebook {name} not found: {path} is missing")
        allowed = notebook_parameters(path)
        for key in params:
            if key not in allowed:
                listed = ", ".join(allowed) or "none"
                raise ParameterError(f"notebook {name} has no parameter {key!r}; allowed: {listed}")


def plan_runs(notebooks_dir, *, quick=False, workers=None, scheduler=None, only=(), assignments=None):
    """The notebooks to run and their parameters, validated.

    Parameters
    ----------
    notebooks_dir : path-like
        Folder of the source notebooks.
    quick : bool, default False
        Start from :data:`QUICK_PARAMETERS`.
    workers, scheduler : optional
        Passed to every notebook that has a ``workers`` / ``scheduler`` parameter.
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
    plan = []
    for name in chosen:
        path = Path(notebooks_dir) / f"{name}.ipynb"
        params = dict(QUICK_PARAMETERS.get(name, {})) if quick else {}
        engine = {"workers": workers, "scheduler": scheduler}
        if path.is_file():
            allowed = notebook_parameters(path)
            params.update({k: v for k, v in engine.items() if v is not None and k in allowed})
        params.update(assignments.get(name, {}))
        plan.append((name, params))
    validate_parameters(plan, notebooks_dir)
    return plan


# ---------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------


def run_notebook(name, parameters, *, notebooks_dir, book_dir, progress=True, kernel_name=None):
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
                                   progress_bar=progress, kernel_name=kernel_name, log_output=False)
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
    html = None
    if build:
        from .book import build_book

        echo("building the book (warnings are errors)")
        t0 = time.perf_counter()
        html = build_book(root)
        seconds["build"] = time.perf_counter() - t0
    total = time.perf_counter() - start
    return {"seconds": seconds, "total": total, "html": html}


@click.command(context_settings={"show_default": True, "help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.option("--quick", is_flag=True, help="Small parameters (6 Stage 1 seeds, 3 Stage 2 seeds, ...): what CI runs.")
@click.option("--workers", type=click.IntRange(min=1), help="Local worker processes of the sweeps (default: all cores).")
@click.option("--scheduler", metavar="ADDR", help="Address of an existing dask scheduler for the sweeps, e.g. tcp://127.0.0.1:8786.")
@click.option("--only", multiple=True, metavar="NAME", help=f"Run only this notebook; repeatable ({', '.join(NOTEBOOKS)}).")
@click.option("-p", "--parameter", "parameters", multiple=True, metavar="NOTEBOOK:KEY=VALUE",
              help="A notebook parameter, e.g. -p 03_stage1:seeds=20 (YAML value); repeatable.")
@click.option("--build/--no-build", default=True, help="Build book/_build/html after the notebooks.")
@click.option("--root", type=click.Path(file_okay=False), default=".", help="Repository root.")
@click.option("--progress/--no-progress", default=True, help="Show progress bars.")
def reproduce(quick, workers, scheduler, only, parameters, build, root, progress):
    """Run every notebook in order with papermill into book/, then build the book.

    A bad parameter fails before any work; a failing notebook stops the command with its
    name and error (exit 2) and stays in book/ to inspect.
    """
    from .book import BookBuildError

    try:
        result = reproduce_book(root, quick=quick, workers=workers, scheduler=scheduler, only=only,
                                assignments=parse_assignments(parameters), build=build, progress=progress,
                                echo=click.echo)
    except (NotebookFailed, BookBuildError) as error:
        lines = str(error).strip().splitlines()
        click.echo(f"hazardval: error: {lines[0]}", err=True)
        if isinstance(error, BookBuildError):
            click.echo("\n".join(lines[1:]), err=True)
        sys.exit(2)
    for name, value in result["seconds"].items():
        click.echo(f"  {name:<24s} {value:8.1f} s")
    where = f"; book in {result['html']}" if result["html"] else ""
    click.echo(f"reproduced in {result['total']:.1f} s{where}")


# ---------------------------------------------------------------------------
# Tables of the Stage 1 / Stage 2 / report notebooks
# ---------------------------------------------------------------------------

FAMILIES = ("Shannon", "Behavioral IG", "Behavioral risk", "Risk-penalized Shannon", "Chance-constrained Shannon")
REGIMES = ("aggressive", "intermediate", "conservative", "suppressed")
REGIME_DEFAULTS = {"aggressive_risk_fraction": 0.9, "conservative_risk_fraction": 0.6}


def family(label: str) -> str:
    """The method family of a label (pure Behavioral IG, ``eta = 0``, is its own family)."""
    from .objectives import parse_method

    m = parse_method(label)
    if m.objective == "behavioral":
        return "Behavioral IG" if m.get("eta") == 0 else "Behavioral risk"
    return {"shannon": "Shannon", "risk_penalized": "Risk-penalized Shannon",
            "chance_constrained": "Chance-constrained Shannon"}.get(m.objective, m.objective)


def _degeneracy(options):
    options = dict(options)
    unknown = set(options) - set(DEGENERACY_DEFAULTS)
    if unknown:
        raise ValueError(f"degeneracy thresholds must be among ({', '.join(DEGENERACY_DEFAULTS)}); got {', '.join(sorted(unknown))}")
    return {**DEGENERACY_DEFAULTS, **options}


def pooled(dataset):
    """Means over all runs (every scenario and seed) as a one-scenario, one-seed dataset.

    The analysis functions (:func:`~hazardval.analysis.degenerate`,
    :func:`~hazardval.analysis.nondominated`) then apply to the pooled means.
    """
    dims = (*SCENARIO_DIMS, "seed")
    means = dataset.mean(dims, keep_attrs=True)
    return means.expand_dims(structure=["pooled"], density=[np.nan], lethality=[np.nan], seed=[0]).transpose(
        *SCENARIO_DIMS, "method", "seed")


def stage1_points(dataset, **degeneracy):
    """One row per method: means over all runs, family, and frontier status.

    ``degenerate`` and ``frontier`` are computed on the pooled means (thresholds as in
    :func:`hazardval.analysis.degenerate`); ``paper`` marks the methods of the paper's
    table for the dataset's stage.

    Returns
    -------
    pandas.DataFrame
        Index: method label.
    """
    options = _degeneracy(degeneracy)
    data = pooled(dataset)
    table = data.isel(structure=0, density=0, lethality=0, seed=0, drop=True).to_dataframe()
    table = table[[v for v in dataset.data_vars]]
    table["degenerate"] = degenerate(data, **options).values.ravel()
    table["frontier"] = nondominated(data, **options).values.ravel()
    for coord in ("objective", "alpha", "eta", "delta", "beta"):
        table[coord] = dataset[coord].values
    table["name"] = [display_name(m) for m in table.index]
    table["family"] = [family(m) for m in table.index]
    deployments = float(dataset.attrs.get("scenario_deployments", 40))
    table["noop_fraction"] = table["noops"] / deployments
    table["paper"] = [m in PAPER_TABLES.get(dataset.attrs.get("stage"), {}) for m in table.index]
    table["status"] = np.where(table["degenerate"], "degenerate", np.where(table["frontier"], "on frontier", "dominated"))
    table.index.name = "method"
    return table


def _reference(points):
    for label in ("shannon", "behavioral(alpha=1,eta=0)"):
        if label in points.index:
            return points.loc[label]
    raise ValueError("dataset must contain the Shannon method (shannon or behavioral(alpha=1,eta=0)) as the risk reference")


def behavioral_regimes(dataset, *, aggressive_risk_fraction=REGIME_DEFAULTS["aggressive_risk_fraction"],
                       conservative_risk_fraction=REGIME_DEFAULTS["conservative_risk_fraction"], **degeneracy):
    """The regime of every Behavioral setting (``beta = 1``) of a sweep.

    Rules, on means over all runs, with Shannon's mean hazard risk as the reference:

    * ``suppressed``: the setting is degenerate (:func:`hazardval.analysis.degenerate`
      on the pooled means);
    * ``aggressive``: hazard risk at least ``aggressive_risk_fraction`` of Shannon's;
    * ``conservative``: hazard risk at most ``conservative_risk_fraction`` of Shannon's;
    * ``intermediate``: the rest.

    Returns
    -------
    pandas.DataFrame
        One row per setting: ``alpha``, ``eta``, the means, ``risk_fraction``,
        ``information_per_risk`` (entropy reduction per unit hazard risk; NaN at zero
        risk), ``regime``, ``frontier``.
    """
    aggressive = float(aggressive_risk_fraction)
    conservative = float(conservative_risk_fraction)
    if not 0 < conservative < aggressive:
        raise ValueError(f"conservative_risk_fraction must be in (0, aggressive_risk_fraction); got {conservative!r}")
    points = stage1_points(dataset, **degeneracy)
    reference = _reference(points)["hazard_risk"]
    table = points[(points["objective"] == "behavioral") & (points["beta"] == 1)].copy()
    table["risk_fraction"] = table["hazard_risk"] / reference
    with np.errstate(divide="ignore", invalid="ignore"):
        table["information_per_risk"] = np.where(table["hazard_risk"] > 0,
                                                 table["entropy_reduction"] / table["hazard_risk"], np.nan)
    table["regime"] = np.select(
        [table["degenerate"], table["risk_fraction"] >= aggressive, table["risk_fraction"] <= conservative],
        ["suppressed", "aggressive", "conservative"], "intermediate")
    return table


def frontier_membership(dataset, **degeneracy):
    """Frontier membership per (scenario, method), long format, for the Stage 2 charts.

    Returns
    -------
    pandas.DataFrame
        Columns ``method``, ``name``, ``family``, ``structure``, ``density``,
        ``lethality``, ``frontier`` and ``degenerate`` (0/1), ``entropy_reduction`` and
        ``hazard_risk`` (means over seeds).
    """
    options = _degeneracy(degeneracy)
    front = nondominated(dataset, **options).to_dataframe()["nondominated"]
    bad = degenerate(dataset, **options).to_dataframe()["degenerate"]
    means = dataset[["entropy_reduction", "hazard_risk"]].mean("seed").to_dataframe()
    table = pd.DataFrame({"frontier": front.astype(int), "degenerate": bad.astype(int)}).join(means).reset_index()
    table["name"] = [display_name(m) for m in table["method"]]
    table["family"] = [family(m) for m in table["method"]]
    return table


def format_comparison(comparison, digits=2, confidence=0.95):
    """Display form of :func:`hazardval.analysis.compare_with_paper`, one row per (method, metric).

    Returns
    -------
    pandas.DataFrame
        Index ``(Method, Metric)`` with the paper's names and column titles; columns
        ``ours`` (mean), ``95% CI``, ``paper`` and ``Δ = ours - paper``, as strings.
    """
    rows, index = [], []
    for label in comparison.index:
        for metric in PAPER_COLUMNS:
            part = comparison.loc[label, metric]
            index.append((display_name(label), COLUMN_TITLES[metric]))
            rows.append({
                "ours": f"{part['ours']:.{digits}f}",
                f"{confidence:.0%} CI": f"[{part['low']:.{digits}f}, {part['high']:.{digits}f}]",
                "paper": f"{part['paper']:.{digits}f}",
                "Δ = ours − paper": f"{part['delta']:+.{digits}f}",
            })
    return pd.DataFrame(rows, index=pd.MultiIndex.from_tuples(index, names=["Method", "Metric"]))


CLAIM_DEFAULTS = {
    "high_information_fraction": 0.95,
    "high_risk_quantile": 0.75,
    "min_risk_reduction": 0.10,
    "max_information_loss": 0.10,
    "repeated_frequency": 0.5,
    "nearby_fraction": 0.05,
    "lower_risk_fraction": 0.8,
}


def _paper_row(stage, label):
    return dict(zip(PAPER_COLUMNS, PAPER_TABLES[stage][label]))


def _verdict(ok):
    return "holds" if bool(ok) else "does not hold"


def _same_runs(dataset, a, b):
    if a not in dataset["method"].values or b not in dataset["method"].values:
        return None
    return all(np.array_equal(dataset[v].sel({"method": a}).values, dataset[v].sel({"method": b}).values)
               for v in dataset.data_vars)


def paper_claims(stage1, stage2, *, degeneracy=None, regimes=None, **thresholds):
    """Test the paper's qualitative claims (sec. 4, 6.2, 7) on our sweeps.

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The Stage 1 and Stage 2 sweeps (any seeds).
    degeneracy : dict, optional
        Thresholds of :func:`hazardval.analysis.degenerate`.
    regimes : dict, optional
        Fractions of :func:`behavioral_regimes`.
    **thresholds
        The numeric criteria (:data:`CLAIM_DEFAULTS`).

    Returns
    -------
    pandas.DataFrame
        One row per claim: ``claim``, ``where`` (in the paper), ``criterion``, ``ours``
        (our numbers), ``paper`` (the paper's numbers where it reports them) and
        ``verdict`` (``holds`` / ``does not hold``).
    """
    unknown = set(thresholds) - set(CLAIM_DEFAULTS)
    if unknown:
        raise ValueError(f"claim thresholds must be among ({', '.join(CLAIM_DEFAULTS)}); got {', '.join(sorted(unknown))}")
    t = {**CLAIM_DEFAULTS, **thresholds}
    degeneracy = _degeneracy(degeneracy or {})
    for stage, ds in (("stage1", stage1), ("stage2", stage2)):
        missing = [m for m in PAPER_TABLES[stage] if m not in ds["method"].values]
        if missing:
            raise ValueError(f"paper_claims needs the methods of the paper's {stage} table; {stage} lacks {', '.join(missing)}")
    p1 = stage1_points(stage1, **degeneracy)
    p2 = stage1_points(stage2, **degeneracy)
    reg = behavioral_regimes(stage1, **{**REGIME_DEFAULTS, **(regimes or {})}, **degeneracy)
    rows = []

    def add(claim, where, criterion, ours, paper, ok):
        rows.append({"claim": claim, "where": where, "criterion": criterion, "ours": ours, "paper": paper,
                     "verdict": _verdict(ok)})

    # 1. Shannon occupies the high-information / high-risk region (Stage 1).
    ok1 = p1[~p1["degenerate"]]
    s = p1.loc["shannon"]
    top_info = ok1["entropy_reduction"].max()
    risk_q = ok1["hazard_risk"].quantile(t["high_risk_quantile"])
    paper = _paper_row("stage1", "shannon")
    add("Shannon occupies the high-information/high-risk region", "sec. 7.1, fig. stage1_pareto",
        f"Stage 1: Shannon's entropy reduction ≥ {t['high_information_fraction']:.0%} of the largest non-degenerate "
        f"method's, and its hazard risk ≥ the {t['high_risk_quantile']:.0%} quantile of the non-degenerate methods'",
        f"entropy {s.entropy_reduction:.2f} vs max {top_info:.2f} ({s.entropy_reduction / top_info:.1%}); "
        f"hazard risk {s.hazard_risk:.2f} vs quantile {risk_q:.2f}",
        f"entropy {paper['entropy_reduction']:.2f}, hazard risk {paper['hazard_risk']:.2f}: the highest of Table 2's rows",
        s.entropy_reduction >= t["high_information_fraction"] * top_info and s.hazard_risk >= risk_q)

    # 2. A linear risk penalty reduces hazard exposure with modest loss in entropy reduction.
    rp = p1.loc["risk_penalized(eta=2)"]
    cut, loss = 1 - rp.hazard_risk / s.hazard_risk, 1 - rp.entropy_reduction / s.entropy_reduction
    pp = _paper_row("stage1", "risk_penalized(eta=2)")
    pcut, ploss = 1 - pp["hazard_risk"] / paper["hazard_risk"], 1 - pp["entropy_reduction"] / paper["entropy_reduction"]
    add("A linear risk penalty reduces hazard exposure with modest loss in entropy reduction", "sec. 7.1, Table 2",
        f"Stage 1, risk-penalized Shannon (η=2) vs Shannon: hazard risk lower by ≥ {t['min_risk_reduction']:.0%} "
        f"and entropy reduction lower by ≤ {t['max_information_loss']:.0%}",
        f"hazard risk {rp.hazard_risk:.2f} vs {s.hazard_risk:.2f} ({-cut:+.1%}); entropy {rp.entropy_reduction:.2f} vs "
        f"{s.entropy_reduction:.2f} ({-loss:+.1%})",
        f"hazard risk {-pcut:+.1%}, entropy {-ploss:+.1%}",
        cut >= t["min_risk_reduction"] and loss <= t["max_information_loss"])

    # 3. Behavioral valuation adds nonlinear intermediate and conservative regimes along the frontier.
    nonlinear = reg[(reg["alpha"] != 1) & (reg["eta"] > 0)]
    inter = nonlinear[nonlinear["regime"] == "intermediate"]
    cons = nonlinear[nonlinear["regime"] == "conservative"]
    on_front = nonlinear[nonlinear["frontier"] & nonlinear["regime"].isin(["intermediate", "conservative"])]
    add("Behavioral valuation adds (nonlinear) intermediate and conservative regimes along the frontier",
        "sec. 7.1, figs. stage1_pareto and alpha_eta_efficiency",
        "Stage 1: the regime rules label ≥ 1 Behavioral setting with α ≠ 1, η > 0 intermediate and ≥ 1 conservative, "
        "and ≥ 1 of them is on the pooled non-degenerate frontier",
        f"{len(inter)} intermediate, {len(cons)} conservative; on the frontier: "
        + (", ".join(on_front["name"]) or "none"),
        "regimes shown in fig. alpha_eta_efficiency (no numbers given)",
        len(inter) > 0 and len(cons) > 0 and len(on_front) > 0)

    # 4. ... operating points a single linear penalty does not reach.
    linear = p1[(p1["objective"] == "risk_penalized") & ~p1["degenerate"]]
    beh_front = p1[(p1["objective"] == "behavioral") & (p1["alpha"] != 1) & (p1["eta"] > 0) & p1["frontier"]]
    lowest_linear = linear["hazard_risk"].min() if len(linear) else math.inf
    below = beh_front[beh_front["hazard_risk"] < lowest_linear]
    add("Behavioral valuation exposes conservative operating points a single linear risk penalty may not capture",
        "sec. 7.1 (after Table 2)",
        "Stage 1: ≥ 1 Behavioral setting (α ≠ 1) on the pooled frontier has a lower hazard risk than every "
        "non-degenerate risk-penalized Shannon setting of the sweep",
        f"lowest non-degenerate risk-penalized hazard risk {lowest_linear:.2f}; below it on the frontier: "
        + (", ".join(f"{n} ({r:.2f})" for n, r in zip(below["name"], below["hazard_risk"])) or "none"),
        f"Beh. risk (α=0.8, η=2) {_paper_row('stage1', 'behavioral(alpha=0.8,eta=2)')['hazard_risk']:.2f} vs "
        f"risk-pen. (η=2) {pp['hazard_risk']:.2f} (the only risk-penalized row reported)",
        len(below) > 0)

    # 5. Risk-aware objectives reduce hazard losses (Tables 2 and 3 rows).
    parts, ok = [], True
    for stage, points in (("stage1", p1), ("stage2", p2)):
        ref = points.loc["shannon", "hazard_losses"]
        for label in PAPER_TABLES[stage]:
            if label == "shannon" or label not in points.index:
                continue
            value = points.loc[label, "hazard_losses"]
            ok &= value < ref
        rows_ = [f"{display_name(m)} {points.loc[m, 'hazard_losses']:.2f}" for m in PAPER_TABLES[stage] if m in points.index]
        parts.append(f"{'Stage 1' if stage == 'stage1' else 'Stage 2'}: " + "; ".join(rows_))
    paper_text = "; ".join(
        f"{'S1' if st == 'stage1' else 'S2'} " + ", ".join(f"{_paper_row(st, m)['hazard_losses']:.2f}" for m in PAPER_TABLES[st])
        for st in ("stage1", "stage2"))
    add("Risk-aware objectives reduce hazard losses", "abstract, sec. 7.1, Tables 2-3",
        "Stages 1 and 2: every risk-aware method of the paper's tables has lower mean hazard losses than Shannon",
        " | ".join(parts), paper_text + " (Shannon first)", ok)

    # 6. Risk awareness preserves realized information by avoiding premature failure.
    aware = ok1[ok1["objective"].isin(["risk_penalized", "chance_constrained"])
                | ((ok1["objective"] == "behavioral") & (ok1["eta"] > 0))]
    better = aware[(aware["entropy_reduction"] >= s.entropy_reduction) & (aware["losses"] < s.losses)]
    best = better.sort_values("entropy_reduction", ascending=False).head(3)
    add("Risk awareness can preserve realized information gain by avoiding premature failure",
        "abstract, sec. 7.1, conclusion",
        "Stage 1: ≥ 1 non-degenerate risk-aware method has at least Shannon's entropy reduction with fewer losses",
        f"{len(better)} methods; e.g. " + (", ".join(f"{n} ({e:.2f} nats, {l:.2f} losses)" for n, e, l in
                                               zip(best["name"], best["entropy_reduction"], best["losses"])) or "none")
        + f"; Shannon {s.entropy_reduction:.2f} nats, {s.losses:.2f} losses",
        "no reported method beats Shannon's 41.72 nats", len(better) > 0)

    # 7. Beh(alpha=1, eta) equals risk-penalized Shannon(eta), bit for bit here.
    pairs, ok = [], True
    for ds in (stage1, stage2):
        for label in ds["method"].values:
            label = str(label)
            if not label.startswith("risk_penalized("):
                continue
            eta = float(ds["eta"].sel({"method": label}))
            twin = f"behavioral(alpha=1,eta={eta:g})"
            same = _same_runs(ds, twin, label)
            if same is not None:
                pairs.append(f"η={eta:g}")
                ok &= same
        same = _same_runs(ds, "behavioral(alpha=1,eta=0)", "shannon")
        if same is not None:
            pairs.append("η=0 vs Shannon")
            ok &= same
    add("Beh. risk (α=1, η) equals risk-penalized Shannon (η); Beh. IG (α=1) equals Shannon", "sec. 4.3 special cases",
        "every metric of every run identical (bit for bit) for every such pair in both sweeps",
        f"{len(pairs)} pairs compared ({', '.join(dict.fromkeys(pairs))})",
        "Table 2: 38.89 vs 38.90 nats, 21.19 vs 21.10 hazard risk (close, not identical)",
        ok and len(pairs) > 0)

    # 8. Tight risk-aware baselines can avoid exploration altogether (degenerate policies exist).
    tight = p1[p1["degenerate"] & p1["objective"].isin(["risk_penalized", "chance_constrained"])]
    add("Tight risk-aware baselines can avoid exploration altogether (degenerate policies)", "sec. 6.2",
        "Stage 1: ≥ 1 risk-penalized or chance-constrained setting is degenerate",
        ", ".join(tight["name"]) or "none", "not quantified", len(tight) > 0)

    # 9. Behavioral settings repeatedly appear on the Stage 2 frontier.
    freq = frontier_frequency(stage2, **degeneracy)
    labels = list(freq.index)
    beh = freq[[family(m) == "Behavioral risk" and float(stage2["alpha"].sel({"method": m})) != 1 for m in labels]]
    repeated = beh[beh["frequency"] >= t["repeated_frequency"]]
    add("Risk-augmented Behavioral settings repeatedly appear on the Stage 2 frontier",
        "sec. 7.2, fig. stage2_nondominated",
        f"Stage 2: ≥ 1 Behavioral setting with α ≠ 1, η > 0 is on the frontier in ≥ {t['repeated_frequency']:.0%} of the scenarios",
        f"{len(repeated)} settings; " + ", ".join(f"{display_name(m)} {f:.0%}" for m, f in repeated["frequency"].head(5).items()),
        "shown in fig. stage2_nondominated (no numbers given)", len(repeated) > 0)

    # 10. Risk-penalized Shannon remains a strong baseline.
    rpf = freq[[m.startswith("risk_penalized(") for m in labels]]
    top = rpf["frequency"].max() if len(rpf) else 0.0
    add("Risk-penalized Shannon remains a strong baseline", "sec. 7.2, fig. stage2_nondominated",
        f"Stage 2: some risk-penalized Shannon setting is on the frontier in ≥ {t['repeated_frequency']:.0%} of the scenarios",
        ", ".join(f"{display_name(m)} {f:.0%}" for m, f in rpf["frequency"].items()),
        "shown in fig. stage2_nondominated (no numbers given)", top >= t["repeated_frequency"])

    # 11. Stage 2: Shannon high entropy with high hazard exposure.
    table3 = [m for m in PAPER_TABLES["stage2"] if m in p2.index]
    s2 = p2.loc["shannon"]
    top2 = p2.loc[table3, "entropy_reduction"].max()
    add("Stage 2: Shannon achieves high entropy reduction with high hazard exposure", "sec. 7.2, Table 3",
        f"Stage 2: among Table 3's methods Shannon has the largest hazard risk and ≥ {t['high_information_fraction']:.0%} "
        "of the largest entropy reduction",
        f"Shannon {s2.entropy_reduction:.2f} nats (max {top2:.2f}), hazard risk {s2.hazard_risk:.2f} (next "
        f"{p2.loc[[m for m in table3 if m != 'shannon'], 'hazard_risk'].max():.2f})",
        "44.15 nats, hazard risk 30.62 (next 21.79)",
        s2.hazard_risk >= p2.loc[table3, "hazard_risk"].max() and s2.entropy_reduction >= t["high_information_fraction"] * top2)

    # 12. Stage 2: Behavioral contributes nearby high-information points and more conservative regimes.
    a, b, r = (p2.loc[m] for m in ("behavioral(alpha=1,eta=2)", "behavioral(alpha=0.5,eta=1)", "risk_penalized(eta=2)"))
    near = abs(a.entropy_reduction / r.entropy_reduction - 1)
    lower = b.hazard_risk / r.hazard_risk
    pa, pb, pr = (_paper_row("stage2", m) for m in ("behavioral(alpha=1,eta=2)", "behavioral(alpha=0.5,eta=1)", "risk_penalized(eta=2)"))
    add("Stage 2: Behavioral valuation contributes nearby high-information points and more conservative lower-risk regimes",
        "sec. 7.2, Table 3",
        f"Stage 2: Beh. risk (α=1, η=2) entropy within {t['nearby_fraction']:.0%} of risk-pen. (η=2)'s, and "
        f"Beh. risk (α=0.5, η=1) hazard risk ≤ {t['lower_risk_fraction']:.0%} of risk-pen. (η=2)'s",
        f"{a.entropy_reduction:.2f} vs {r.entropy_reduction:.2f} nats ({near:.1%} apart); hazard risk "
        f"{b.hazard_risk:.2f} vs {r.hazard_risk:.2f} ({lower:.0%})",
        f"{pa['entropy_reduction']:.2f} vs {pr['entropy_reduction']:.2f}; {pb['hazard_risk']:.2f} vs "
        f"{pr['hazard_risk']:.2f} ({pb['hazard_risk'] / pr['hazard_risk']:.0%})",
        near <= t["nearby_fraction"] and lower <= t["lower_risk_fraction"])
    table = pd.DataFrame(rows)
    table.index = pd.RangeIndex(1, len(table) + 1, name="#")
    return table


def settings_table(stage1, stage2=None, *, degeneracy=None, regimes=None):
    """Every setting the paper leaves unstated, and what this implementation chose.

    Numbers come from the datasets' recorded scenario parameters, so the table is true
    of the data it describes.

    Returns
    -------
    pandas.DataFrame
        Columns ``setting``, ``paper`` (what the paper says) and ``ours``.
    """
    a = stage1.attrs
    params = json.loads(a["scenario_parameters"])
    n = int(params["grid_size"])
    base = params["base"] or [n // 2, n // 2]
    radius = params["frontier_radius"] if params["frontier_radius"] is not None else n / 2
    deg = _degeneracy(degeneracy or {})
    reg = {**REGIME_DEFAULTS, **(regimes or {})}
    densities = sorted(set(map(float, stage1["density"].values))
                       | (set(map(float, stage2["density"].values)) if stage2 is not None else set()))
    counts = ", ".join(f"{d:g} → {round(d * n * n)}" for d in densities)
    horizon, connectivity = int(params["horizon"]), int(params["connectivity"])
    actions = "stay, N, S, E, W" + (", NE, NW, SE, SW" if connectivity == 8 else "")
    rows = [
        ("Grid and base", f"{n}×{n} grid (Table 1); base not specified",
         f"{n}×{n}, cells row-major c = r·n + col; base (start) cell ({base[0]}, {base[1]}) (the centre); the base and its "
         "4-neighbours never hold a hazard"),
        ("Action set and horizon", "finite-horizon paths over an action set; H not stated",
         f"H = {horizon} actions from {{{actions}}}; every sequence that stays on the grid is a candidate "
         f"({1 + connectivity}^{horizon} sequences before the grid constraint)"),
        ("Hazard structures", "clustered, frontier (Stage 1) + two more (Stage 2); not defined",
         f"a weight map per structure, hazards drawn without replacement from it (Efraimidis-Spirakis): clustered = "
         f"{params['n_clusters']} Gaussian blobs (centres uniform over cells, σ = {params['cluster_sigma']:g} cells); "
         f"frontier = Gaussian band in Manhattan distance from the base around radius {radius:g} (σ = "
         f"{params['frontier_width']:g}); uniform = constant; gradient = distance^{params['gradient_power']:g}; every "
         "admissible cell keeps a tiny positive weight so the count is exact"),
        ("Number of hazards", "density only",
         f"exactly round(density·n²) hazard cells with Python's round (half to even): {counts}"),
        ("Prior belief", "not stated", f"b₀(c) = {params['prior']} for every cell, b₀(base) = 0"),
        ("Sensor", f"p_TP = {params['p_tp']:g}, p_FP = {params['p_fp']:g} (Table 1)",
         "one binary observation per unique cell a path enters; exact Bayes update of the per-cell Bernoulli marginal; "
         "cells independent"),
        ("Lethality", "0.70 (Stage 1), 0.5/0.7/0.9 (Stage 2)",
         "a per-cell map, constant over the grid; a hazard strikes with probability l(c) on the first entry of a cell "
         "in the current path"),
        ("Malfunction", f"rate {params['malfunction']:g} (Table 1); when not stated",
         f"probability {params['malfunction']:g} at every step of a path, stay steps included; a hazard and a "
         "malfunction at the same step are one loss counted under both causes"),
        ("Revisits and the start cell", "unique visited cells V(ζ)",
         "a cell entered several times in one path counts once (information, risk, observation, hazard draw); the "
         "path's start cell is excluded"),
        ("Failure", "execution stops, later cells are not observed, restart from the base",
         "the cell where the robot fails yields no observation; the next deployment starts from the base with a new "
         "robot and the belief is kept; after a completed path the next deployment starts where it ended"),
        ("Random numbers", "not stated",
         "common random numbers: the world depends on (world parameters, seed); every execution draw (malfunction, "
         "hazard, observation streams) on (scenario, seed, deployment, step) only, from a counter-based generator, so "
         "every method meets the same world and luck and results do not depend on worker count or order"),
        ("Planner", "finite-horizon dynamic-programming planner",
         "exact maximiser of J over the whole path set, computed on the distinct entered-cell sets (a cached template "
         "built by dynamic programming over partial paths) with pruning by J ≤ information and a tabulated risk "
         "penalty bound"),
        ("Ties", "not stated",
         "values within 1e-12 of the maximum tie; the first path in lexicographic order of action sequences wins "
         "(action order stay, N, S, E, W)"),
        ("Chance constraint infeasible", "not stated",
         "paths with R_fail > δ score −∞; the all-stay path (R_fail = 0) is always feasible, so when nothing else is the "
         "robot stays put: a no-op deployment (a chosen path that enters no cell, for any objective)"),
        ("Prelec β", "β = 1", "β = 1; at α = β = 1 the weighting is the identity exactly (special-cased), so "
         "Behavioral valuation with α = 1 reproduces the Shannon baselines bit for bit"),
        ("Degenerate policies", "near-zero entropy reduction, near-base behaviour, frequent no-ops; no thresholds",
         f"mean entropy reduction < {deg['min_entropy_reduction']:g} nats, or mean farthest distance < "
         f"{deg['min_max_distance']:g} cells, or more than {deg['max_noop_fraction']:.0%} no-op deployments; means over "
         "seeds per scenario (Stage 2 frontier) or over all runs (Stage 1 figure)"),
        ("Frontier", "filtered non-degenerate frontier",
         "non-degenerate methods not Pareto-dominated in (entropy reduction ↑, hazard risk ↓); Stage 1 on means over "
         "all runs, Stage 2 per scenario on means over seeds"),
        ("Regimes (fig. alpha_eta_efficiency)", "aggressive, intermediate, conservative, suppressed; no rules",
         f"suppressed = degenerate; aggressive = hazard risk ≥ {reg['aggressive_risk_fraction']:.0%} of Shannon's; "
         f"conservative = ≤ {reg['conservative_risk_fraction']:.0%}; intermediate = the rest"),
        ("Metrics", "entropy reduction (nats, summed, not normalised), expected hazard and total risk, losses",
         "entropy reduction = Σ_c H(b₀(c)) − H(b_final(c)); hazard risk = Σ over deployments of the chosen path's "
         "R_fail (at planning time); total risk = Σ 1 − (1 − R_fail)(1 − malfunction)^H; losses (hazard, malfunction, "
         "both counted once); no-ops; max_distance = largest Manhattan distance from the base of a cell the robot "
         "occupied and survived (0 if it never left); observations collected"),
        ("Aggregates", "mean values", "means over all runs (scenarios × seeds) with 95% percentile-bootstrap intervals "
         "(2000 resamples of runs)"),
        ("Runs", f"{int(params['deployments'])} deployments per run",
         f"Stage 1: {stage1.sizes['seed']} seeds here; " + (f"Stage 2: {stage2.sizes['seed']} seeds here" if stage2 is not None else "")),
    ]
    return pd.DataFrame(rows, columns=["setting", "paper", "ours"]).set_index("setting")


def dataset_summary(datasets) -> pd.DataFrame:
    """Size and provenance of sweep datasets, one column per dataset.

    Parameters
    ----------
    datasets : dict
        ``{title: xarray.Dataset}``.
    """
    rows = {}
    for title, ds in datasets.items():
        a = ds.attrs
        n_scenarios = int(np.prod([ds.sizes[d] for d in SCENARIO_DIMS]))
        rows[title] = {
            "runs": n_scenarios * ds.sizes["method"] * ds.sizes["seed"],
            "scenarios": n_scenarios,
            "methods": ds.sizes["method"],
            "seeds": ds.sizes["seed"],
            "deployments per run": a.get("scenario_deployments"),
            "hazardval": a.get("hazardval_version"),
            "git commit": a.get("git_commit"),
            "created": a.get("created"),
            "backend": a.get("backend"),
            "command": a.get("command"),
            "fingerprint": a.get("fingerprint"),
        }
    return pd.DataFrame(rows)


def claims_markdown(claims) -> str:
    """The claims table of :func:`paper_claims` as Markdown, one block per claim."""
    blocks = []
    for number, row in claims.iterrows():
        blocks.append(
            f"**{number}. {row['claim']}** ({row['where']}): **{row['verdict'].upper()}**\n\n"
            f"- *criterion:* {row['criterion']}\n- *ours:* {row['ours']}\n- *paper:* {row['paper']}\n")
    return "\n".join(blocks)


def settings_markdown(settings) -> str:
    """The table of :func:`settings_table` as Markdown, one item per setting."""
    return "\n".join(f"- **{name}.** *Paper:* {row['paper']}. *Ours:* {row['ours']}."
                      for name, row in settings.iterrows())
