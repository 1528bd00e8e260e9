"""The ``hazardval`` command line (click).

Errors in arguments print one line naming the argument and exit with status 2; so does every
:class:`~hazardval.errors.HazardvalError` (a :class:`click.ClickException`: click prints it).
"""

from __future__ import annotations

import functools
import shlex
import sys
import time

import click

from .book.parameters import RepeatedKeyError, strict_json
from .book.reproduce import NOTEBOOKS, build_existing, parse_assignments, reproduce_book
from .errors import shown
from .experiments.profiles import PROFILES
from .experiments.stages import check_scenario_keys
from .experiments.sweep import DASK_TIMEOUT


#: Settings of every command.
CONTEXT = {"show_default": True, "help_option_names": ["-h", "--help"], "max_content_width": 100}


def _assignments(ctx, param, values):
    """Callback of ``--set KEY=VALUE``: ``{key: the value read as JSON, else the text}``."""
    out = {}
    for item in values:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise click.BadParameter(f"expected key=value; got {shown(item)}", param_hint="--set")
        try:
            check_scenario_keys({key: None})
        except ValueError as error:
            raise click.BadParameter(str(error), param_hint="--set") from None
        if key in out:
            raise click.BadParameter(f"{shown(key)} is given twice", param_hint="--set")
        try:
            value = strict_json(raw)
        except RepeatedKeyError as error:
            raise click.BadParameter(f"{key} must not repeat a key; {error}", param_hint="--set") from None
        except ValueError:
            value = raw
        out[key] = tuple(value) if isinstance(value, list) and key == "base" else value
    return out


def _items(ctx, param, text):
    """Callback: the comma-separated items of an option; an empty value or item is refused (never "the default")."""
    if text is None:
        return None
    items = tuple(item.strip() for item in text.split(","))
    if not all(items):
        raise click.BadParameter(f"expected a comma-separated list with no empty item; got {shown(text)}",
                                 param_hint=param.opts[0])
    return items


def _floats(ctx, param, text):
    """Callback: :func:`_items` read as numbers."""
    from .model.validation import parse_number

    try:
        return None if text is None else tuple(parse_number(param.opts[0], v) for v in _items(ctx, param, text))
    except ValueError:
        raise click.BadParameter(f"expected comma-separated numbers such as 0.1,0.2; got {shown(text)}",
                                 param_hint=param.opts[0]) from None


_profile_option = click.option(
    "--profile", type=click.Choice(PROFILES), default="defaults", show_default=True,
    help="The reading of the paper's unstated settings to start from: defaults (our defaults) or calibrated (fitted to "
         "the paper's Table 2).")
_workers_option = click.option("--workers", type=click.IntRange(min=1),
                               help="Local worker processes (default: all cores).")
_limit_option = click.option(
    "--limit", "limits", multiple=True, metavar="NAME=VALUE",
    help="Raise a cost limit checked before any work: sets (path sets per decision, default 5000000), memory "
         "(e.g. 16GiB; default half of this machine's), runs (default 10000000), deployments (of all runs, "
         "default 100000000), clusters (n_clusters, default 10000), core_hours (default 24); repeatable.")


def _objective_option(help, default=()):
    """``--objective LABEL``, repeatable, as ``objectives``."""
    return click.option("--objective", "objectives", multiple=True, default=default, show_default=False,
                        metavar="LABEL", help=help)


_report = functools.partial(click.echo, err=True)


def _output(out, default_name):
    """The ``--out`` path: an empty one is refused; without one, ``results/<default_name>``
    (the ``results/`` folder made when missing, once every check has passed)."""
    from pathlib import Path

    if out is not None:
        if not out.strip():
            raise click.BadParameter("expected a file path; got an empty one", param_hint="--out")
        return Path(out)
    folder = Path("results")
    folder.mkdir(exist_ok=True)
    return folder / default_name


@click.group(context_settings=CONTEXT)
@click.version_option(package_name="hazardval")
def cli():
    """hazardval: Behavioral valuation for hazardous robotic exploration (paper companion)."""


@cli.command(context_settings=CONTEXT)
@click.argument("stage", metavar="STAGE", type=click.Choice(["stage1", "stage2"]))
@click.option("--seeds", type=click.IntRange(min=1, max=sys.maxsize), help="Number of seeds (0..N-1) (default: the stage's: 100 / 50).")
@_workers_option
@click.option("--scheduler", metavar="ADDR", help="Address of an existing dask scheduler, e.g. tcp://127.0.0.1:8786 (default: none, run locally).")
@click.option("--out", type=click.Path(dir_okay=False), help="netCDF output (default: results/<stage>.nc).")
@click.option("--resume/--fresh", default=True,
              help="Resume from the checkpoint <out>.partial/ when one exists (the default), or discard it.")
@click.option("--progress/--no-progress", default=True,
              help="Report progress: a bar on a terminal, a line per tenth of the runs in a log.")
@_profile_option
@_limit_option
@click.option("--dask-timeout", type=click.FloatRange(min=0, min_open=True), default=DASK_TIMEOUT, metavar="SECONDS",
              help="With --scheduler: stop (keeping the checkpoint) when the cluster cannot be reached, or has no "
                   "workers, for this long.")
@click.option("--structures", callback=_items, help="Comma-separated hazard structures (default: the stage's).")
@click.option("--densities", callback=_floats, help="Comma-separated hazard densities (default: the stage's).")
@click.option("--lethalities", callback=_floats, help="Comma-separated lethalities (default: the stage's).")
@click.option("--set", "assignments", multiple=True, metavar="KEY=VALUE", callback=_assignments,
              help="Any other scenario parameter, e.g. --set grid_size=21 --set horizon=8; repeatable (default: the "
                   "stage's, else the Scenario defaults).")
@_objective_option("An objective label, e.g. 'behavioral(alpha=0.8,eta=2)'; repeat for several (default: the stage's).")
def sweep(stage, seeds, workers, scheduler, out, resume, progress, profile, limits, dask_timeout, structures, densities,
          lethalities, objectives, assignments):
    """Run the Stage 1 or Stage 2 sweep and write it as a netCDF dataset.

    Before any work the sweep's cost (runs, path sets per decision, memory, compute) is
    printed and checked against the limits; the output is locked while the sweep runs.
    """
    from .analysis import aggregate, format_table
    from .experiments.stages import stage as get_stage
    from .experiments.sweep import check_sweep, run_sweep

    if not all(m.strip() for m in objectives):
        raise click.BadParameter("expected an objective label; got an empty one", param_hint="--objective")
    facets = dict(seeds=seeds, structures=structures, densities=densities, lethalities=lethalities,
                  objectives=objectives or None, scenario=assignments or None)
    definition = get_stage(stage, profile=profile, **{k: v for k, v in facets.items() if v is not None})
    # Every check before the default folder is made: a refused sweep creates nothing.
    checked = check_sweep(definition, workers=workers, scheduler=scheduler, limits=limits)
    out = _output(out, f"{stage}.nc")
    dataset = run_sweep(checked, out=out, workers=workers, scheduler=scheduler, fresh=not resume,
                        progress=progress, command=_command(), limits=limits, dask_timeout=dask_timeout,
                        report=_report)
    click.echo(f"wrote {out} ({definition.n_runs} runs)")
    if len(definition.objectives) <= 24:
        click.echo(format_table(aggregate(dataset)).to_string())


@cli.command(context_settings=CONTEXT)
@click.option("--structure", default="clustered", type=click.Choice(["clustered", "frontier", "uniform", "gradient"]))
@click.option("--density", default=0.10, type=float)
@click.option("--lethality", default=0.70, type=float)
@click.option("--seeds", default=20, type=click.IntRange(min=1, max=sys.maxsize), help="Number of seeds (0..N-1).")
@_objective_option("Objective labels to compare; repeatable (default: shannon, risk_penalized(eta=2), "
                    "behavioral(alpha=1,eta=2), behavioral(alpha=0.8,eta=2), chance_constrained(delta=0.35)).",
                    default=("shannon", "risk_penalized(eta=2)", "behavioral(alpha=1,eta=2)",
                             "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)"))
@click.option("--set", "assignments", multiple=True, metavar="KEY=VALUE", callback=_assignments,
              help="Other scenario parameters, e.g. --set grid_size=21; repeatable (default: the Scenario defaults).")
@_workers_option
@_profile_option
@_limit_option
def run(structure, density, lethality, seeds, objectives, assignments, workers, profile, limits):
    """Run one scenario for a few objectives and print the aggregate table."""
    from .analysis import aggregate, format_table
    from .experiments.profiles import profile_setting
    from .experiments.stages import Stage
    from .experiments.sweep import run_sweep

    scenario = {**profile_setting(profile), **assignments}
    definition = Stage(name="run", structures=(structure,), densities=(density,), lethalities=(lethality,),
                       objectives=tuple(objectives), seeds=range(seeds), scenario=scenario, profile=profile)
    dataset = run_sweep(definition, workers=workers, progress=sys.stderr.isatty(), command=_command(), limits=limits,
                        report=_report)
    click.echo(format_table(aggregate(dataset)).to_string())


@cli.command(context_settings=CONTEXT)
@click.argument("path", type=click.Path(exists=True, dir_okay=False))
@click.option("--vs-paper", is_flag=True, help="Show the paper's numbers beside ours, with deltas.")
@_objective_option("Only these objectives; repeatable (default: all).")
@click.option("--profile", type=click.Choice(PROFILES), help="Refuse a dataset made under another profile "
              "(default: any; the table names the dataset's profile).")
def table(path, vs_paper, objectives, profile):
    """Print the aggregate table of a saved sweep dataset."""
    from .analysis import aggregate, compare_with_paper, format_table
    from .paper import COLUMN_TITLES, PAPER_COLUMNS, display_name
    from .experiments.schema import OBJECTIVE_DIM, load_dataset

    dataset = load_dataset(path)  # refuses a FIFO or any non-regular file before opening it
    if OBJECTIVE_DIM not in dataset.dims:
        raise click.BadParameter(f"{path} is not a hazardval sweep dataset (no {OBJECTIVE_DIM} dimension)", param_hint="PATH")
    made_under = dataset.attrs.get("profile", "defaults")
    if profile is not None and made_under != profile:
        raise click.BadParameter(f"{path} was made under profile {made_under!r}, not {profile!r}", param_hint="PATH")
    click.echo(f"profile: {made_under}")
    if not vs_paper:
        click.echo(format_table(aggregate(dataset, list(objectives) or None)).to_string())
        return
    comparison = compare_with_paper(dataset)
    import pandas as pd

    side_by_side = pd.DataFrame(index=[display_name(m) for m in comparison.index])
    for metric in PAPER_COLUMNS:
        part = comparison[metric]
        side_by_side[COLUMN_TITLES[metric]] = [f"{o:6.2f} vs {p:6.2f} ({d:+.2f})" for o, p, d in zip(part["ours"], part["paper"], part["delta"])]
    side_by_side.index.name = "ours vs paper (delta)"
    click.echo(side_by_side.to_string())


def _read_sweep(path, hint):
    """A sweep dataset read with the dataset loader; a bad file is one line naming ``hint``."""
    from .experiments.schema import OBJECTIVE_DIM, load_dataset

    try:
        dataset = load_dataset(path)
    except (OSError, ValueError) as error:
        raise click.BadParameter(f"{path} is not a readable netCDF dataset ({str(error).splitlines()[0]})",
                                 param_hint=hint) from None
    if OBJECTIVE_DIM not in dataset.dims:
        raise click.BadParameter(f"{path} is not a hazardval sweep dataset (no {OBJECTIVE_DIM} dimension)", param_hint=hint)
    return dataset


@cli.command(context_settings=CONTEXT)
@click.argument("stage1", metavar="STAGE1.nc", type=click.Path(exists=True, dir_okay=False))
@click.argument("stage2", metavar="STAGE2.nc", type=click.Path(exists=True, dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print the verdicts as JSON.")
@click.option("--relabelings", default=499, show_default=True, type=click.IntRange(min=1, max=100_000),
              help="Random relabelings of the objectives drawn for each claim's permutation p-value.")
def claims(stage1, stage2, as_json, relabelings):
    """Test the paper's claims on a Stage 1 and a Stage 2 sweep (exit 0 whatever the verdicts).

    Each claim is decided on its bootstrap interval and against its null model (random
    relabelings of the objectives, Holm over the claims; or every objective's runs Shannon's),
    with the data-level controls. A problem of the input (a table objective a sweep lacks, a
    sweep of the other stage, different seeds) is one line on stderr; the claims it concerns
    have their premise absent.
    """
    from .analysis.claims import claim_data, input_problems
    from .analysis.verdicts import claim_verdicts, claims_json, claims_text

    first, second = _read_sweep(stage1, "STAGE1.nc"), _read_sweep(stage2, "STAGE2.nc")
    for line in input_problems(first, second):
        click.echo(f"hazardval claims: {line}", err=True)
    data = claim_data(first, second)
    verdicts = claim_verdicts(data, n_relabelings=relabelings)
    click.echo(claims_json(data, verdicts) if as_json else claims_text(data, verdicts))


@cli.command(context_settings=CONTEXT)
@click.option("--budget", default=512, show_default=True, type=click.IntRange(min=1, max=100_000),
              help="Settings to evaluate (our defaults, then a scrambled Sobol design).")
@click.option("--seeds", default=100, show_default=True, type=click.IntRange(min=1, max=100_000),
              help="Seeds per structure of the last successive-halving rung (Stage 1 has 100).")
@click.option("--batch", default=32, show_default=True, type=click.IntRange(min=1, max=1024),
              help="Settings evaluated together and checkpointed after each batch (does not change the result).")
@click.option("--seed", "sampler_seed", default=0, show_default=True, type=click.IntRange(min=0, max=2**63 - 1),
              help="Seed of the scrambled Sobol design.")
@click.option("--validate", default=16, show_default=True, type=click.IntRange(min=1),
              help="The search's best settings evaluated again on fresh seeds; the best there is the result.")
@click.option("--out", type=click.Path(dir_okay=False), help="netCDF output (default: results/calibration.nc).")
@_workers_option
@click.option("--scheduler", metavar="ADDR", help="Address of an existing dask scheduler (default: none, run locally).")
@click.option("--resume/--fresh", default=True, help="Resume from <out>.partial/ when it exists (the default), or discard it.")
@click.option("--progress/--no-progress", default=True, help="Show a progress bar.")
@click.option("--write-profile", type=click.Path(dir_okay=False), metavar="FILE",
              help="Also write the result as a profile record (its errors on unseen seeds, its command), e.g. "
                   "hazardval/experiments/profiles/calibrated.json (default: none).")
@_limit_option
def calibrate(budget, seeds, batch, sampler_seed, validate, out, workers, scheduler, resume, progress, write_profile,
              limits):
    """Search the readings of the paper's unstated settings for the best fit to its Table 2 (Table 3 held out).

    Before any work the cost of every evaluation together is printed and checked against
    the limits; the output is locked while the calibration runs.
    """
    from .study.calibration import calibrate as run_calibration
    from .study.calibration import calibration_cost

    if validate > budget:  # before anything is made, the default results/ folder included
        raise click.BadParameter(f"must be at most --budget ({budget}); got {validate}", param_hint="--validate")
    if write_profile:
        from .experiments.files import check_writable

        check_writable(write_profile, "write_profile")
    calibration_cost(budget=budget, seeds=seeds, validate=validate, workers=workers, scheduler=scheduler,
                     limits=limits)
    out = _output(out, "calibration.nc")
    dataset = run_calibration(budget=budget, seeds=seeds, batch=batch, seed=sampler_seed, validate=validate, out=out,
                              workers=workers, scheduler=scheduler, fresh=not resume, progress=progress,
                              command=_command(), limits=limits, report=_report)
    best = dataset.sel(trial=dataset.attrs["best_trial"])
    defaults = dataset.isel(trial=0)
    click.echo(f"wrote {out} ({dataset.sizes['trial']} settings)")
    click.echo(f"Table 2 mean |relative error| on the search's seeds: our defaults {float(defaults.mean_relative_error):.3f}, "
               f"result {float(best.mean_relative_error):.3f} (worst cell {float(best.max_relative_error):.3f}); "
               f"result on fresh seeds {float(best.validation_error):.3f}")
    click.echo(f"best setting: {dataset.attrs['best_setting']}")
    if write_profile:
        from .study.calibration import Engine, profile_record, write_profile as write_record

        with Engine(workers, scheduler, tag="profile") as engine:
            record = profile_record(dataset, engine=engine)
        click.echo(f"wrote {write_record(record, write_profile)}: Table 2 / Table 3 on unseen seeds "
                   f"{record['provenance']['table2_mean_relative_error']} / "
                   f"{record['provenance']['table3_mean_relative_error']}")


@cli.command(context_settings=CONTEXT)
@click.option("--seeds", default=20, type=click.IntRange(min=1), help="Seeds per method for the numba timings.")
@click.option("--sweeps", is_flag=True, help="Also time the full sweeps locally and on 1 vs 2 loopback dask workers.")
@click.option("--memory", "memory_seeds", callback=_items, metavar="N,N,...",
              help="Instead, print the estimated and the measured peak memory (maxrss) of a Stage 1 sweep of one "
                   "objective and of table on it, for these seed counts, e.g. 1,2000,40000 (default: none).")
def bench(seeds, sweeps, memory_seeds):
    """Benchmark the numba kernels against the NumPy implementation (prints figures)."""
    from .bench import memory_benchmark, run_benchmark, sweep_benchmark

    if memory_seeds:
        if not all(item.isdigit() and int(item) >= 1 for item in memory_seeds):
            raise click.BadParameter(f"expected seed counts such as 1,2000; got {shown(','.join(memory_seeds))}",
                                     param_hint="--memory")
        memory_benchmark([int(item) for item in memory_seeds])
        return
    run_benchmark(seeds=seeds)
    if sweeps:
        sweep_benchmark()


def _command():
    """The command line being run, as the datasets record it: the arguments :func:`main` was given."""
    args = click.get_current_context().find_root().obj
    return "hazardval " + " ".join(shlex.quote(str(a)) for a in (sys.argv[1:] if args is None else args))


_pdf_option = click.option("--pdf/--no-pdf", default=None,
                           help="Typeset the PDF supplement always / never (default: when a page it contains changed); "
                                "--no-pdf keeps the PDF already there.")
_skip_option = click.option(
    "--skip", multiple=True, metavar="NAME",
    help=f"Leave this page out of the run and of the book (which then names it), with the pages that read what it "
         f"writes when that is not in book/; repeatable ({', '.join(NOTEBOOKS)}) (default: none).")


@cli.command(context_settings=CONTEXT)
@click.option("--quick", is_flag=True, help="Small parameters (6 Stage 1 seeds, 3 Stage 2 seeds, ...): what CI runs.")
@click.option("--workers", type=click.IntRange(min=1), help="Local worker processes of the sweeps (default: all cores).")
@click.option("--scheduler", metavar="ADDR", help="Address of an existing dask scheduler for the sweeps, e.g. tcp://127.0.0.1:8786 (default: run locally).")
@click.option("--only", multiple=True, metavar="NAME",
              help=f"Consider only this notebook, and those that read what it writes; repeatable "
                   f"({', '.join(NOTEBOOKS)}) (default: all, in this order).")
@click.option("-p", "--parameter", "parameters", multiple=True, metavar="NOTEBOOK:KEY=VALUE",
              help="A notebook parameter, e.g. -p 03_stage1:seeds=20, parsed by the type the notebook declares "
                   "(lists as a,b or JSON, dicts as JSON, null for None); repeatable (default: the notebook's own, "
                   "or --quick's).")
@click.option("--profile", type=click.Choice(PROFILES),
              help="The profile of the Stage 1 and Stage 2 pages (default: the book's, the one that fits the held-out "
                   "Table 3 best).")
@_skip_option
@click.option("--build/--no-build", default=True, help="Build book/_build/html after the notebooks (when changed).")
@_pdf_option
@click.option("--force", is_flag=True, help="Execute the chosen notebooks even when their pages are up to date (their readers only if what they read changed).")
@click.option("--root", type=click.Path(file_okay=False), default=".", help="Repository root.")
@click.option("--progress/--no-progress", default=True,
              help="Report the long cells' progress on stderr: a bar on a terminal, lines in a log.")
def reproduce(quick, workers, scheduler, only, parameters, profile, skip, build, pdf, force, root, progress):
    """Run the notebooks whose pages are out of date with papermill, then build the book.

    A page is rerun only when its notebook, its parameters, the package's code or a
    dataset it reads changed (a content key recorded in the page). A bad parameter, a
    missing input or a page left stale fails before any work. A failing notebook does not
    stop the others, only those that read what it writes: the pages that succeeded are
    published into book/ with their datasets, the failed one is kept as
    book/NN.failed.ipynb beside the last good page (its sweeps' checkpoints too), the book
    is not built, and the command ends with the notebook's name, cell and error and what
    to do next (exit 2): rerun it with --only, or build the book without it with --skip.
    """
    result = reproduce_book(root, quick=quick, workers=workers, scheduler=scheduler, profile=profile, only=only,
                            assignments=parse_assignments(parameters), build=build, pdf=pdf, force=force,
                            progress=progress, echo=click.echo, skip=skip)
    for name, value in result["seconds"].items():
        click.echo(f"  {name:<24s} {value:8.1f} s")
    where = f"; book in {result['html']}" if result["html"] else ""
    where += f"; PDF {result['pdf']}" if result.get("pdf") else ""
    executed = len(result["ran"]) - len(result.get("refreshed", ()))
    ran = f"{executed} notebook(s) executed" if executed else "no notebook executed"
    if result.get("refreshed"):
        ran += f", the prose of {len(result['refreshed'])} page(s) refreshed"
    click.echo(f"reproduced in {result['total']:.1f} s ({ran}){where}")


@cli.command(context_settings=CONTEXT)
@click.option("--root", type=click.Path(file_okay=False), default=".", help="Repository root.")
@click.option("--allow-stale", is_flag=True, help="Build even when a page used datasets that have changed since.")
@_skip_option
@_pdf_option
@click.option("--force", is_flag=True, help="Rebuild the HTML even when no page changed.")
def build(root, allow_stale, skip, pdf, force):
    """Build book/_build/html from the executed notebooks already in book/.

    For notebooks run with plain papermill (see book/rerun.md). Every page must exist,
    be a successful run and match the datasets it used, or be left out with --skip (the
    book then names it); the HTML is built in a staging
    folder and replaces book/_build only on success, and only when a page or a book file
    changed.
    """
    t0 = time.perf_counter()
    result = build_existing(root, allow_stale=allow_stale, pdf=pdf, force=force, echo=click.echo, skip=skip)
    where = f"; PDF {result['pdf']}" if result["pdf"] else ""
    click.echo(f"built in {time.perf_counter() - t0:.1f} s; book in {result['html']}{where}")


@cli.command(context_settings=CONTEXT)
@click.option("--out", type=click.Path(dir_okay=False),
              help="The zip file (default: hazardval-supplement-<version>.zip in the repository root).")
@click.option("--check", "archive", type=click.Path(dir_okay=False), metavar="FILE.zip",
              help="Verify an archive against its SHA-256 manifest instead of writing one (default: write one).")
@click.option("--root", type=click.Path(file_okay=False), default=".", help="Repository root.")
def bundle(out, archive, root):
    """Write the supplement as one zip file, or verify one with --check.

    The archive holds the built HTML book, its PDF, the datasets, the executed notebooks,
    requirements.lock, CITATION.cff, LICENSE, .zenodo.json, a README and a SHA-256 manifest
    of every file (sha256sum -c MANIFEST.sha256 checks it too). It is refused before any
    work when the book is not built, a page is missing or failed, or it would unpack to
    more than 100 MiB.
    """
    from .book.bundle import check_bundle, write_bundle

    if archive is not None:
        if out is not None:
            raise click.UsageError("--check verifies an archive; it takes no --out")
        result = check_bundle(archive)
        click.echo(f"{archive}: all {result['files']} files match {result['top']}/MANIFEST.sha256")
        return
    if out is not None and not out.strip():
        raise click.BadParameter("expected a file path; got an empty one", param_hint="--out")
    result = write_bundle(root, out)
    click.echo(f"wrote {result['out']} ({result['files']} files, {result['bytes'] / 1024 ** 2:.1f} MiB unpacked); "
               f"check it with: hazardval bundle --check {result['out']}")


def main(argv=None):
    """Entry point: one-line errors, exit status 2 for bad arguments and for every HazardvalError."""
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        cli.main(args=args, prog_name="hazardval", standalone_mode=False, obj=args)
    except click.exceptions.NoArgsIsHelpError as done:
        click.echo(done.ctx.get_help() if done.ctx else "", err=True)
        sys.exit(2)
    except click.UsageError as error:  # one line, not click's usage block
        click.echo(f"hazardval: error: {error.format_message()}", err=True)
        sys.exit(2)
    except click.ClickException as error:  # every HazardvalError: its show() prints the one line
        error.show()
        sys.exit(error.exit_code)
    except (click.exceptions.Abort, KeyboardInterrupt):
        click.echo("hazardval: interrupted; run the same command again to resume", err=True)
        sys.exit(130)
    sys.exit(0)


if __name__ == "__main__":
    main()
