"""Experiments layer: Stage 1 / Stage 2 sweeps as self-describing xarray datasets.

A sweep is cut into chunks of ``(scenario, block of seeds)`` that run every method on
the same worlds. Chunks run in this process, in local worker processes, or on an
existing ``dask.distributed`` cluster (:mod:`~hazardval.experiments.backends`); every run
depends only on its scenario, method and seed, so the dataset is bit-identical whatever
the backend, worker count or order.

Before any work the sweep is checked (parameters, its cost against
:class:`~hazardval.experiments.cost.Limits`, its output path). Finished chunks go to the
output's locked checkpoint store (:mod:`~hazardval.experiments.checkpoint`), from which a
killed or interrupted sweep resumes; the final netCDF file is written atomically.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..model.validation import check_int, check_real
from ..model.execution import METRICS, simulate_seeds
from ..model.objective_files import refuse_on_dask
from ..model.objectives import parse_objective
from ..model.scenario import Scenario, check_scenario
from . import cost as costs
from .backends import run_dask, run_local
from .checkpoint import CheckpointError, checkpointed  # noqa: F401 - CheckpointError re-exported
from .files import check_writable
from .progress import progress as progress_reporter
from .schema import ANALYSIS_ATTR, FORMAT_VERSION, to_dataset, write_dataset
from .stages import Stage, check_scenario_keys
from .stages import stage as get_stage
from ..model.world import make_world

SEEDS_PER_CHUNK = 10
#: Default seconds a dask cluster may be unreachable, or without workers, before the sweep stops.
DASK_TIMEOUT = 30.0


def scenario_settings(sweep: Stage) -> list:
    """Keywords of the sweep's scenarios, in dataset order (structure x density x lethality)."""
    return [dict(structure=structure, density=density, lethality=lethality, **sweep.scenario)
            for structure, density, lethality in itertools.product(sweep.structures, sweep.densities, sweep.lethalities)]


def scenarios_of(sweep: Stage) -> list:
    """The sweep's :class:`Scenario` objects, in dataset order."""
    return [Scenario(**settings) for settings in scenario_settings(sweep)]


def _check_shape(sweep) -> None:
    """The checks that cost nothing: the type, the scenario keys, no empty facet."""
    if not isinstance(sweep, Stage):
        raise InputError(f"stage must be a hazardval Stage or a stage name; got {sweep!r}")
    check_scenario_keys(sweep.scenario)
    for facet in ("structures", "densities", "lethalities", "objectives", "seeds"):
        if len(getattr(sweep, facet)) == 0:
            raise InputError(f"{facet} must not be empty")


def validate_stage(sweep: Stage, limits=None) -> Stage:
    """Check every facet, and every scenario's cost against ``limits``, before any work starts
    (one-line ``HazardvalError`` otherwise); the stage returned holds its objectives parsed
    (:class:`~hazardval.model.objectives.Objective`)."""
    _check_shape(sweep)
    for facet in ("structures", "densities", "lethalities", "objectives", "seeds"):
        values = getattr(sweep, facet)
        if len(set(values)) != len(values):
            raise InputError(f"{facet} must not repeat values; got {list(values)}")
    for seed in sweep.seeds:
        check_int("seeds", seed, low=0)
    objectives = [parse_objective(m) for m in sweep.objectives]
    if len({m.label for m in objectives}) != len(objectives):
        raise InputError(f"objectives must be distinct; got {list(sweep.objectives)}")
    for scenario in scenarios_of(sweep):  # validates every scenario parameter
        check_scenario(scenario, limits)
        costs.check_world_weights(scenario)
    return sweep.with_overrides(objectives=objectives)  # parsed once: they travel to the workers as Objectives


def estimate_cost(sweep, *, workers=None, scheduler=None, seeds_per_chunk=SEEDS_PER_CHUNK, limits=None):
    """The sweep's :class:`~hazardval.experiments.cost.Estimate`, checked against ``limits``.

    Cheap whatever the sweep's size: the grid is checked before any scenario (and its
    per-cell maps) exists, then the estimate needs only the scenarios and the sizes.

    Raises
    ------
    HazardvalError
        When a parameter is invalid or the cost exceeds a limit (one line with the numbers).
    """
    sweep = get_stage(sweep) if isinstance(sweep, str) else sweep
    _check_shape(sweep)
    grid = sweep.scenario.get("grid_size", Scenario.__dataclass_fields__["grid_size"].default)
    costs.check_grid(grid, sweep.n_scenarios, limits)
    n_units = sweep.n_scenarios * len(sweep.seeds)
    processes = 1 if scheduler is not None else workers or max(1, min(os.cpu_count() or 1, n_units))
    estimate = costs.estimate(scenarios_of(sweep), len(sweep.objectives), len(sweep.seeds), processes=processes,
                              seeds_per_chunk=seeds_per_chunk)
    return costs.check(estimate, limits)


@dataclass(frozen=True)
class CheckedSweep:
    """A sweep checked before any work (:func:`check_sweep`): :func:`run_sweep` and :func:`run_stage` run it as
    it is, without checking it again."""

    stage: Stage
    estimate: costs.Estimate
    limits: dict | None = None


def check_sweep(sweep, *, workers=None, scheduler=None, seeds_per_chunk=SEEDS_PER_CHUNK, limits=None) -> CheckedSweep:
    """The sweep (a :class:`Stage` or a stage's name) checked: its cost (:func:`estimate_cost`) and every facet
    (:func:`validate_stage`)."""
    sweep = get_stage(sweep) if isinstance(sweep, str) else sweep
    estimate = estimate_cost(sweep, workers=workers, scheduler=scheduler, seeds_per_chunk=seeds_per_chunk,
                             limits=limits)
    return CheckedSweep(validate_stage(sweep, limits), estimate, limits)


def fingerprint(sweep: Stage) -> str:
    """Hash of everything that determines the sweep's numbers.

    Every scenario's canonical parameters, the objectives and seeds, and the package's own
    source code: a checkpoint made by other code is refused rather than mixed in.
    """
    source = hashlib.blake2b(digest_size=16)
    package = Path(__file__).resolve().parents[1]
    for path in sorted(package.rglob("*.py")):
        source.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())
    payload = json.dumps({
        "scenarios": [scenario.canonical_parameters() for scenario in scenarios_of(sweep)],
        "objectives": [parse_objective(m).label for m in sweep.objectives],
        "seeds": [int(s) for s in sweep.seeds],
        "source": source.hexdigest(),
        "format": FORMAT_VERSION,
    }, sort_keys=True)
    return hashlib.blake2b(payload.encode(), digest_size=16).hexdigest()


def chunks_of(sweep: Stage, seeds_per_chunk: int = SEEDS_PER_CHUNK):
    """Work units: ``(chunk_id, scenario_index, seed_slice)``."""
    out = []
    n_seeds = len(sweep.seeds)
    for s in range(sweep.n_scenarios):
        for start in range(0, n_seeds, seeds_per_chunk):
            stop = min(start + seeds_per_chunk, n_seeds)
            out.append((f"s{s:03d}_seeds{start:05d}-{stop:05d}", s, start, stop))
    return out


def run_chunk(scenario_kwargs: dict, methods: tuple, seeds: tuple, limits=None) -> np.ndarray:
    """Metrics of every method on a block of seeds: ``(methods, seeds, METRICS)``.

    A plain top-level function of plain arguments, so local processes and dask workers
    can run it; ``limits`` are the sweep's (:class:`~hazardval.experiments.cost.Limits`).
    """
    scenario = Scenario(**scenario_kwargs)
    worlds = [make_world(scenario, seed, limits=limits) for seed in seeds]
    out = np.empty((len(methods), len(seeds), len(METRICS)))
    for m, label in enumerate(methods):
        out[m] = simulate_seeds(scenario, label, seeds, worlds, limits=limits)
    return out


def run_sweep(sweep, *, out=None, workers=None, scheduler=None, fresh=False, progress=True,
              seeds_per_chunk=SEEDS_PER_CHUNK, command=None, limits=None, dask_timeout=DASK_TIMEOUT,
              attrs=None, report=None):
    """Run a sweep and return its :class:`xarray.Dataset` (also written to ``out``).

    Parameters
    ----------
    sweep : Stage, {'stage1', 'stage2'} or CheckedSweep
        The sweep definition (see :func:`hazardval.experiments.stages.stage` for overrides); a
        :class:`CheckedSweep` runs as it is (with its own ``limits``).
    out : path, optional
        netCDF file to write (atomically); a regular file or a new path. Checkpoints go to
        ``<out>.partial/``; without ``out`` nothing is checkpointed.
    workers : int, optional
        Local worker processes; default: all cores. 1 runs in this process.
    scheduler : str, optional
        Address of an existing dask scheduler (``tcp://host:port``); runs there instead.
    fresh : bool, default False
        Discard an existing checkpoint instead of resuming from it.
    progress : bool, default True
        Report progress (a bar on a terminal, plain lines otherwise).
    seeds_per_chunk : int, default 10
        Seeds per work unit (and per checkpoint file).
    command : str, optional
        The command line recorded in the provenance.
    limits : dict, optional
        Raised cost limits, e.g. ``{"memory": "16GiB", "sets": 2e7}``
        (:class:`~hazardval.experiments.cost.Limits`; default: its defaults).
    dask_timeout : float, default 30
        Seconds a dask scheduler may take to answer, or stay without workers, before the
        sweep stops with one line (the checkpoint is kept for a resume).
    attrs : dict, optional
        Extra attributes of the dataset (e.g. the analysis parameters of a notebook).
    report : callable, optional
        Receives the one-line cost estimate before the work starts.

    Raises
    ------
    HazardvalError
        Every user-facing failure, in one line: bad parameters, a cost over the limits,
        an unusable output, a locked output, a foreign or changed checkpoint, a full disk,
        a failed dask cluster.
    """
    seeds_per_chunk = check_int("seeds_per_chunk", seeds_per_chunk, low=1)
    if workers is not None:
        workers = check_int("workers", workers, low=1)
    if scheduler is not None and (not isinstance(scheduler, str) or "://" not in scheduler):
        raise InputError(f"scheduler must be an address like tcp://host:port; got {scheduler!r}")
    dask_timeout = check_real("dask_timeout", dask_timeout, low=0, low_open=True)
    if not isinstance(sweep, CheckedSweep):
        sweep = check_sweep(sweep, workers=workers, scheduler=scheduler, seeds_per_chunk=seeds_per_chunk,
                            limits=limits)
    sweep, estimate, limits = sweep.stage, sweep.estimate, sweep.limits
    if scheduler is not None:
        refuse_on_dask(sweep.objectives, scheduler)
    run = dict(workers=workers, scheduler=scheduler, progress=progress, seeds_per_chunk=seeds_per_chunk,
               dask_timeout=dask_timeout, report=report and (lambda: report(estimate.summary())), limits=limits)
    key = fingerprint(sweep)
    out = None if out is None else check_writable(out)
    with contextlib.nullcontext() if out is None else checkpointed(out, key, fresh=fresh) as store:
        backend = f"dask {scheduler}" if scheduler else f"local, {workers or os.cpu_count()} worker(s)"
        dataset = to_dataset(sweep, _compute(sweep, key, store, **run), fingerprint=key, command=command,
                             backend=backend)
        dataset.attrs.update(attrs or {})
        if store:
            write_dataset(dataset, out)
            store.discard()
    return dataset


def _compute(sweep, key, store, *, workers, scheduler, progress, seeds_per_chunk, dask_timeout, report, limits):
    """The results array ``(scenarios, methods, seeds, METRICS)``: the stored chunks, the rest computed."""
    chunks = chunks_of(sweep, seeds_per_chunk)
    n_objectives = len(sweep.objectives)
    results = np.full((sweep.n_scenarios, n_objectives, len(sweep.seeds), len(METRICS)), np.nan)
    todo = []
    for chunk_id, s, start, stop in chunks:
        done = store.load(chunk_id, (n_objectives, stop - start, len(METRICS))) if store else None
        if done is None:
            todo.append((chunk_id, s, start, stop))
        else:
            results[s, :, start:stop] = done

    if report is not None:  # every check passed: the work starts now
        report()
    bar = progress_reporter(sweep.n_runs, enabled=progress, desc=sweep.name, unit="run")
    bar.update(sweep.n_runs - sum(stop - start for _, _, start, stop in todo) * n_objectives)
    finished = [len(chunks) - len(todo)]

    def finish(item, array):
        chunk_id, s, start, stop = item
        results[s, :, start:stop] = array
        if store:
            store.save(chunk_id, array)
        finished[0] += 1
        bar.update((stop - start) * n_objectives)

    def kept():
        where = f"checkpointed in {store.folder}; run the same command again to resume" if store \
            else "nothing was kept (no output file)"
        return f"{finished[0]} of {len(chunks)} chunks done, {where}"

    settings = scenario_settings(sweep)
    limits = None if limits is None else costs.parse_limits(limits)  # None: each worker's own defaults
    tasks = [(item, (settings[item[1]], tuple(sweep.objectives), tuple(sweep.seeds[item[2]:item[3]]), limits))
             for item in todo]
    try:
        run_tasks(tasks, finish, workers=workers, scheduler=scheduler, tag=key, dask_timeout=dask_timeout,
                  describe=kept)
    finally:
        bar.close()
        if store:
            store.flush()
    return results


def run_tasks(tasks, finish, *, workers=None, scheduler=None, tag="", dask_timeout=DASK_TIMEOUT,
              describe=lambda: "nothing was kept", pool=None):
    """Run :func:`run_chunk` on each ``(item, args)`` of ``tasks``; ``finish(item, result)`` as each ends.

    In this process (one worker, or a single task), on local worker processes (they die
    with this process), or on the dask scheduler at ``scheduler`` (failures end within
    ``dask_timeout`` seconds, the message ending with ``describe()``). Local workers are those
    of ``pool`` when given (:func:`~hazardval.experiments.backends.local_pool`, kept open by
    the caller across calls). Results arrive in completion order; callers that need
    determinism store them by ``item``.
    """
    # run_chunk is looked up here, at call time, so that tests can wrap it.
    if scheduler is not None:
        run_dask(tasks, scheduler, finish, run_chunk, tag=tag, timeout=dask_timeout, describe=describe)
    elif workers == 1 or (workers is None and (os.cpu_count() or 1) == 1) or len(tasks) <= 1:
        for item, args in tasks:
            finish(item, run_chunk(*args))
    else:
        _warm_up(tasks)
        run_local(tasks, workers or os.cpu_count(), finish, run_chunk, pool=pool)


def _warm_up(tasks):
    """Compile (or load) every kernel and build the tasks' path templates before forking,
    so that the workers share them instead of each building its own."""
    from ..model.planner import path_template

    tiny = Scenario(grid_size=5, deployments=1, horizon=1, density=0.0)
    for label in ("shannon", "behavioral(alpha=0.5,eta=1)", "risk_penalized(eta=1)", "chance_constrained(delta=0.5)"):
        simulate_seeds(tiny, label, [0])
    for horizon, connectivity in {(s.horizon, s.connectivity) for s in (Scenario(**args[0]) for _, args in tasks)}:
        path_template(horizon, connectivity)


def run_stage(name, *, data_dir="data", seeds=None, structures=None, densities=None, lethalities=None,
              objectives=None, scenario=None, profile="defaults", workers=None, scheduler=None, fresh=False, progress=False,
              command=None, limits=None, analysis=None):
    """Run the stage ``name`` under ``profile`` with optional overrides into ``<data_dir>/<name>.nc``; ``name``
    may instead be a :class:`CheckedSweep` (a notebook's, :attr:`hazardval.book.parameters.Page.sweep`), run as
    it is.

    ``None`` (or an empty ``scenario``) keeps the stage's own value; this is the call
    the sweep notebooks make with their parameters.

    Parameters
    ----------
    seeds : int or sequence of int, optional
        A count ``N >= 1`` (seeds ``0..N-1``) or the seeds themselves.
    limits : dict, optional
        Raised cost limits (see :func:`run_sweep`).
    analysis : dict, optional
        The analysis parameters of the calling notebook (bootstrap, degeneracy
        thresholds, ...), recorded in the dataset's ``analysis_parameters`` attribute
        so that later pages read what this stage used.

    Returns
    -------
    xarray.Dataset
    """
    facets = {"seeds": seeds, "structures": structures, "densities": densities,
              "lethalities": lethalities, "objectives": objectives}
    overrides = {key: value for key, value in facets.items() if value is not None}
    if scenario:
        overrides["scenario"] = dict(scenario)
    if isinstance(name, CheckedSweep):  # checked already (a notebook's parameters): run as it is
        sweep, name, profile = name, name.stage.name, name.stage.profile
    else:
        if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
            check_int("seeds", seeds, low=1)
        sweep = get_stage(name, profile=profile, **overrides)
    attrs = {ANALYSIS_ATTR: json.dumps(dict(analysis), sort_keys=True)} if analysis else None
    folder = Path(data_dir)
    folder.mkdir(parents=True, exist_ok=True)
    return run_sweep(sweep, out=folder / f"{name}.nc", workers=workers, scheduler=scheduler, fresh=fresh,
                     progress=progress, limits=limits, attrs=attrs,
                     command=command or f"hazardval.experiments.run_stage({name!r}, profile={profile!r}, **{overrides!r})")
