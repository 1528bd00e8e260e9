"""Calibration: which reading of what the paper leaves unstated reproduces its Table 2.

A *setting* is one value for every reading of :data:`hazardval.model.scenario.READINGS`
(except the two that contradict the paper's Eq. (14), :data:`COUNTERFACTUALS`), the prior,
and the structure shapes (our own knobs: the paper says nothing about shapes), shared by
every method: no per-method knob. The search minimises the mean |relative error| of the 30
cells of the paper's Table 2 (:data:`hazardval.paper.PAPER_TABLES`), measured on
Stage 1 runs of the five Table 2 methods. Table 3 and the case study are never seen by the
search: they are the held-out check.

The search is a design, not a sampler (:func:`calibrate`): our defaults and a scrambled
Sobol design over the readings (choices) and the shapes (bounded ranges), refined by
successive halving over seeds: every setting on a few seeds, the best third on more, and so on
up to the full count. A reading that cannot matter under the others (:func:`inert_readings`)
keeps our defaults' value. The design comes from integer arithmetic and the ranking from the
model's means, summed exactly (``math.fsum``): the result is the same bit for bit on every
CPU (numpy's SIMD level included) and for any number of workers. (An earlier search used a
TPE sampler, whose own floating point follows numpy's SIMD level: its result depended on the
CPU.) Settings are evaluated on local worker processes or a dask scheduler (:class:`Engine`)
in batches, each checkpointed; an interrupted calibration restarted with the same command
evaluates only the rest.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import resource
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import HazardvalError
from ..model.execution import METRICS
from ..model.scenario import READINGS, Scenario
from ..model.validation import check_int
from ..experiments.backends import local_pool
from ..experiments.checkpoint import CheckpointError, checkpointed
from ..experiments.files import atomic_write, check_writable
from ..experiments.profiles import profile_provenance
from ..experiments.progress import progress as progress_reporter
from ..experiments.schema import to_dataset, write_dataset
from ..experiments.stages import stage as get_stage
from ..experiments.sweep import SEEDS_PER_CHUNK, scenario_settings, chunks_of, estimate_cost, run_chunk, run_tasks, scenarios_of
from ..experiments.sweep import fingerprint as stage_fingerprint
from ..experiments.sweep import validate_stage
from ..paper import PAPER_COLUMNS, PAPER_TABLES
from .fit import fit_summary

#: The paper's Table 2 (Stage 1 means) and its columns: the one copy, in :mod:`hazardval.paper`.
TABLE2 = PAPER_TABLES["stage1"]
TABLE2_COLUMNS = PAPER_COLUMNS
#: Table 2 rows whose runs are bit-identical to another row's, so they are run once: Prelec
#: weighting with alpha = beta = 1 is the identity, special-cased, so Beh. risk (1, 2) is
#: Risk-pen. Shannon (2) under every reading (tests/test_calibration_engine.py checks it).
SAME_RUNS = {"behavioral(alpha=1,eta=2)": "risk_penalized(eta=2)"}
#: The Table 2 objectives that are run.
RUN_OBJECTIVES = tuple(label for label in TABLE2 if label not in SAME_RUNS)

#: Readings that contradict Eq. (14) as written (it bounds the hazard risk R with <=): shown
#: apart as counterfactuals, never searched.
COUNTERFACTUALS = {"chance_risk": "total", "chance_comparison": "<"}

#: The structure shapes searched: our own knobs, bounded ranges around our defaults' values.
SHAPES = {
    "n_clusters": ("int", 2, 5),
    "cluster_sigma": ("float", 1.0, 2.5),
    "frontier_radius": ("float", 6.0, 8.5),
    "frontier_width": ("float", 0.5, 2.0),
}
#: The prior's readings: our defaults' 0.5, or the hazard density.
PRIORS = (0.5, "density")
#: Successive halving: each rung keeps the best ``1 / HALVING`` of the settings of the rung
#: before and runs them on ``HALVING`` times its seeds; no rung has fewer than ``MIN_RUNG_SEEDS``.
HALVING = 3
MIN_RUNG_SEEDS = 10
#: The first seed of every number reported as "on unseen seeds": the search uses seeds
#: ``0 .. seeds - 1``, its validation ``seeds .. 2 seeds - 1`` (100-199 at the default).
UNSEEN_FIRST_SEED = 200


def search_space() -> dict:
    """Every searched setting name with its choices (tuple) or its range (kind, low, high)."""
    readings = {name: allowed for name, (_, allowed) in READINGS.items() if name not in COUNTERFACTUALS}
    return {**readings, "prior": PRIORS, **SHAPES}


def is_range(choices) -> bool:
    """Whether a :func:`search_space` entry is a range ``(kind, low, high)`` rather than choices."""
    return isinstance(choices[0], str) and choices[0] in ("int", "float")


def defaults_setting() -> dict:
    """Our defaults' value of every searched setting (the ``defaults`` profile)."""
    scenario = Scenario()
    return {name: getattr(scenario, name) if name != "frontier_radius" else scenario.effective_frontier_radius
            for name in search_space()}


def inert_readings(setting: dict) -> dict:
    """The readings of ``setting`` that cannot change a run under its other readings: ``{name: why}``.

    * ``infeasible``: with stays allowed and the start outside the path's visited set, the
      all-stay path (R = 0) always satisfies the chance constraint of Eq. (14), so no
      deployment is ever infeasible.
    * ``prior_safe``: without protected cells beside the base, the prior knows no more than
      its 0 at the base.

    The search never asks them (they keep our defaults' value), and the readings table marks them.
    """
    get = {**defaults_setting(), **setting}.get
    out = {}
    if get("allow_stay") and not get("start_in_path") and get("chance_risk", "hazard") == "hazard":
        out["infeasible"] = "inert while stays are allowed and the start is not in V (the all-stay path is feasible)"
    if get("protected") != "base_and_neighbours":
        out["prior_safe"] = "inert unless the base's neighbours are protected"
    return out


def design_points(budget: int, seed: int) -> list:
    """The ``budget`` settings of the search: our defaults first, then a scrambled Sobol design.

    Each searched setting is one coordinate of a ``d``-dimensional scrambled Sobol point
    (:class:`scipy.stats.qmc.Sobol`, seeded by ``seed``): a choice of ``k`` values takes value
    ``floor(u k)``, a range ``low + u (high - low)`` (an int range ``floor(u (high - low + 1))``
    steps up from ``low``). The points are dyadic rationals made by integer arithmetic and the
    mapping is a few correctly rounded operations, so the design is the same on every CPU.
    A reading that is inert under the others (:func:`inert_readings`) keeps our defaults' value.
    """
    from scipy.stats import qmc

    space, defaults = search_space(), defaults_setting()
    names = list(space)
    with warnings.catch_warnings():  # a budget that is not a power of 2 only loosens the design's balance
        warnings.simplefilter("ignore", UserWarning)
        points = qmc.Sobol(len(names), scramble=True, rng=np.random.default_rng(seed)).random(max(budget - 1, 0))
    settings = [dict(defaults)]
    for point in points:
        setting = {name: _coordinate(space[name], float(u)) for name, u in zip(names, point)}
        settings.append({**setting, **{name: defaults[name] for name in inert_readings(setting)}})
    return settings[:budget]


def _coordinate(choices, u: float):
    """The value at ``u`` in [0, 1) of one :func:`search_space` entry."""
    if is_range(choices):
        kind, low, high = choices
        if kind == "int":
            return int(low + min(int(u * (high - low + 1)), high - low))
        return low + u * (high - low)
    return choices[min(int(u * len(choices)), len(choices) - 1)]


def rung_seeds(seeds: int) -> tuple:
    """The seed counts of the successive-halving rungs, ending at ``seeds``: each a
    :data:`HALVING`-th of the next (rounded up), none below :data:`MIN_RUNG_SEEDS`
    (fewer seeds than that: one rung)."""
    rungs = [seeds]
    while -(-rungs[0] // HALVING) >= MIN_RUNG_SEEDS and rungs[0] > MIN_RUNG_SEEDS:
        rungs.insert(0, -(-rungs[0] // HALVING))
    return tuple(rungs)


def rung_sizes(budget: int, seeds: int, validate: int) -> tuple:
    """How many settings each rung of :func:`rung_seeds` evaluates: all ``budget`` on the first,
    then the best :data:`HALVING`-th (rounded up) of the rung before, never fewer than
    ``validate`` (the final rung's best ``validate`` are validated)."""
    sizes = [budget]
    for _ in rung_seeds(seeds)[1:]:
        sizes.append(min(sizes[-1], max(-(-sizes[-1] // HALVING), validate)))
    return tuple(sizes)


def mean_error(means: np.ndarray) -> float:
    """Mean |relative error| of the Table 2 cells of ``means``, exactly rounded (``math.fsum``), so
    that the ranking does not depend on how a CPU's SIMD code orders a sum."""
    cells = table2_cells(means)
    return math.fsum(cells.ravel().tolist()) / cells.size


def table2_cells(means: np.ndarray) -> np.ndarray:
    """|relative error| of each Table 2 cell: ``means`` is ``(rows, columns)`` in :data:`TABLE2` order."""
    paper = np.array(list(TABLE2.values()))
    return np.abs(means - paper) / paper


# ----------------------------------------------------------------------------- the engine
class Engine(contextlib.AbstractContextManager):
    """Where the runs of a calibration, a robustness design or a delta sweep go (a context manager):
    this process, local worker processes (one pool for every batch, closed on exit) or a dask
    scheduler, as for a sweep."""

    def __init__(self, workers=None, scheduler=None, tag="calibration"):
        self.workers = None if workers is None else check_int("workers", workers, low=1)
        self.scheduler, self.tag = scheduler, tag
        self._pool = None  # local worker processes, made on first use and kept for every batch

    def __exit__(self, *exc):
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None

    def run(self, tasks, finish) -> None:
        """Run :func:`~hazardval.experiments.sweep.run_chunk` on each ``(item, args)`` of ``tasks``;
        ``finish(item, result)`` here as each ends (:func:`~hazardval.experiments.sweep.run_tasks`)."""
        if tasks:
            if self._pool is None and self.scheduler is None:
                self._pool = local_pool(self.workers or os.cpu_count())
            run_tasks(tasks, finish, workers=self.workers, scheduler=self.scheduler, tag=self.tag, pool=self._pool,
                      describe=lambda: "the settings evaluated so far are checkpointed when an output is given")


def table2_sums(settings: dict, seeds: int, *, first_seed: int = 0, engine: Engine) -> dict:
    """``{key: (rows, columns) sums}`` of each setting of ``settings`` (``{key: setting}``) over every
    Stage 1 run of the row's objective (both structures, seeds ``first_seed .. first_seed + seeds - 1``).

    Each sum is exactly rounded (``math.fsum``): the same bits whatever the CPU, the workers
    or the order the runs come back in.
    """
    tasks = []
    for key, setting in settings.items():
        sweep = _table2_sweep(setting, seeds, first_seed)
        for s, scenario in enumerate(scenarios_of(sweep)):
            tasks.append(((key, s), (scenario.parameters(), RUN_OBJECTIVES, tuple(sweep.seeds))))
    chunks = {}
    engine.run(tasks, chunks.__setitem__)
    columns = [METRICS.index(name) for name in TABLE2_COLUMNS]
    out = {}
    for key in settings:
        runs = np.concatenate([chunks[item] for item, _ in tasks if item[0] == key], axis=1)[:, :, columns]
        sums = {label: [math.fsum(runs[o, :, c].tolist()) for c in range(len(columns))]
                for o, label in enumerate(RUN_OBJECTIVES)}
        out[key] = np.array([sums[SAME_RUNS.get(label, label)] for label in TABLE2])
    return out


def evaluate_settings(settings: dict, seeds: int, *, first_seed: int = 0, engine: Engine) -> dict:
    """``{key: (rows, columns) Table 2 means}`` of each setting of ``settings`` (``{key: setting}``):
    :func:`table2_sums` over the ``2 seeds`` runs of each cell."""
    return {key: sums / (2 * seeds) for key, sums in
            table2_sums(settings, seeds, first_seed=first_seed, engine=engine).items()}


def run_sweeps(sweeps: dict, *, engine: Engine, progress=False, desc="sweeps") -> dict:
    """``{key: dataset}`` of every sweep of ``sweeps`` (``{key: Stage}``), all on one engine.

    Each dataset is the one :func:`hazardval.experiments.run_sweep` makes of the same sweep
    (the same chunks of :func:`~hazardval.experiments.sweep.run_chunk`, the same layout), but
    the chunks of every sweep are run together.
    """
    checked = {key: validate_stage(sweep) for key, sweep in sweeps.items()}
    tasks, arrays = [], {}
    for key, sweep in checked.items():
        arrays[key] = np.full((sweep.n_scenarios, len(sweep.objectives), len(sweep.seeds), len(METRICS)), np.nan)
        settings, objectives = scenario_settings(sweep), tuple(sweep.objectives)
        for _, s, start, stop in chunks_of(sweep, SEEDS_PER_CHUNK):
            tasks.append(((key, s, start, stop), (settings[s], objectives, tuple(sweep.seeds[start:stop]))))

    def finish(item, array):
        key, s, start, stop = item
        arrays[key][s, :, start:stop] = array
        bar.update(array.shape[0] * array.shape[1])

    total = sum(sweep.n_runs for sweep in checked.values())
    with progress_reporter(total, enabled=progress, desc=desc, unit="run") as bar:
        engine.run(tasks, finish)
    return {key: to_dataset(sweep, arrays[key], fingerprint=stage_fingerprint(sweep), command=f"run_sweeps({key!r})",
                            backend="calibration engine") for key, sweep in checked.items()}


def cpu_seconds() -> float:
    """CPU seconds of this process and of its finished child processes (the local workers of the
    runs done) so far; a dask cluster's workers are not counted."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def ms_per_run(*, seeds=20, objectives=RUN_OBJECTIVES, scenario=None) -> float:
    """Measured CPU milliseconds per Stage 1 run of ``objectives`` in this process (both
    structures, ``seeds`` seeds, worlds included, the kernels compiled beforehand)."""
    kwargs = dict(scenario or {})
    run_chunk({**kwargs, "structure": "clustered"}, tuple(objectives), (0,))  # compile / load
    start = time.process_time()
    for structure in ("clustered", "frontier"):
        run_chunk({**kwargs, "structure": structure}, tuple(objectives), tuple(range(seeds)))
    return (time.process_time() - start) * 1e3 / (2 * seeds * len(objectives))


# ----------------------------------------------------------------------------- the search
def _table2_sweep(setting: dict, seeds: int, first_seed: int = 0):
    """The Stage 1 sweep of the Table 2 methods under ``setting``, on seeds ``first_seed, ...``."""
    return get_stage("stage1", seeds=tuple(range(first_seed, first_seed + seeds)), objectives=list(TABLE2),
                     scenario=dict(setting))


def _key(budget, seeds, seed, validate) -> str:
    payload = json.dumps({"search": "sobol+halving", "budget": budget, "seeds": seeds, "seed": seed,
                          "validate": validate, "halving": HALVING, "min_rung_seeds": MIN_RUNG_SEEDS,
                          "space": {k: list(map(str, v)) for k, v in search_space().items()},
                          "table2": TABLE2, "stage": stage_fingerprint(_table2_sweep({}, seeds))}, sort_keys=True)
    return hashlib.blake2b(payload.encode(), digest_size=16).hexdigest()


def search_arguments(budget, validate, seeds, batch, seed) -> tuple:
    """``(budget, validate, seeds, batch, seed)`` of :func:`calibrate`, checked (the calibration page checks
    its parameters with it)."""
    budget = check_int("budget", budget, low=1, high=100_000)
    return (budget, check_int("validate", validate, low=1, high=budget), check_int("seeds", seeds, low=1, high=100_000),
            check_int("batch", batch, low=1, high=1024), check_int("seed", seed, low=0, high=2**63 - 1))


def calibrate(*, budget=512, seeds=100, batch=32, seed=0, validate=16, out=None, workers=None, scheduler=None,
              fresh=False, progress=True, command=None, limits=None, report=None):
    """Search the readings and shapes for the setting that best reproduces Table 2.

    The ``budget`` settings (:func:`design_points`: our defaults, then a scrambled Sobol
    design) are ranked by successive halving over seeds (:func:`rung_seeds`,
    :func:`rung_sizes`): every setting on the first rung's few seeds, the best third of them
    on the next rung's (the seeds already run are kept), and so on up to ``seeds``. The final
    rung's best ``validate`` settings are evaluated again on fresh seeds and the best *there*
    is the result. The ranking rests only on the model's means, exactly rounded, so the
    result is the same bit for bit on every CPU and for any number of workers.

    Parameters
    ----------
    budget : int, default 512
        Settings to evaluate (the first is our defaults).
    seeds : int, default 100
        Seeds per structure of the final rung (Stage 1 has 100).
    batch : int, default 32
        Settings evaluated together, checkpointed after each batch; it does not change the
        result.
    seed : int, default 0
        Seed of the scrambled Sobol design.
    validate : int, default 16
        The final rung's best this many settings are evaluated again on fresh seeds
        (``seeds, ..., 2 seeds - 1``) and the best of them *there* is the result: the search's
        own minimum is biased low (it is the luckiest of many noisy evaluations).
    out : path, optional
        netCDF file of every evaluated setting (written atomically); checkpoints go to
        ``<out>.partial/`` and an interrupted calibration resumes from them. The output is
        locked while the calibration runs (as a sweep's is).
    workers, scheduler, fresh, progress, command, limits, report
        As in :func:`hazardval.experiments.run_sweep`; the cost of every evaluation together
        is checked against ``limits`` before anything starts.

    Returns
    -------
    xarray.Dataset
        One entry per setting along ``trial``: its values (coordinates named after the
        settings), ``means`` and ``relative_error`` per Table 2 cell on the seeds it reached
        (``seeds_evaluated``), ``mean_relative_error``, ``rung_error`` per rung;
        ``attrs['runs']`` counts the runs simulated.
    """
    try:
        from scipy.stats import qmc  # noqa: F401 (before anything starts: whether it is installed)
    except ImportError:
        raise HazardvalError("the calibration search needs scipy, which is not installed",
                             remedy="pip install 'hazardval[calibrate]'") from None
    budget, validate, seeds, batch, seed = search_arguments(budget, validate, seeds, batch, seed)
    estimate = calibration_cost(budget=budget, seeds=seeds, validate=validate, workers=workers,
                                scheduler=scheduler, limits=limits)
    key = _key(budget, seeds, seed, validate)
    out = None if out is None else check_writable(out)
    with (checkpointed(out, key, fresh=fresh) if out else contextlib.nullcontext()) as store:
        if report is not None:  # the output (if any) is ours: the work starts now
            report(estimate.summary())
        settings = dict(enumerate(design_points(budget, seed)))
        rungs, sizes = rung_seeds(seeds), rung_sizes(budget, seeds, validate)
        sums, rung_errors = {}, np.full((budget, len(rungs)), np.nan)
        with (Engine(workers, scheduler, tag=key) as engine,
              progress_reporter(sum(sizes) + validate, enabled=progress, desc="calibrate", unit="setting") as bar):
            alive, done = list(settings), 0
            for rung, (count, size) in enumerate(zip(rungs, sizes)):
                if rung:  # the best of the rung before go on, ties to the earlier setting
                    alive = sorted(alive, key=lambda n: (rung_errors[n, rung - 1], n))[:size]
                kind = f"rung{rung}" if rung else "trial"  # a checkpoint's names: trial_00012, rung1_00012, ...
                found = _evaluate({n: settings[n] for n in alive}, count - done, done, store, kind, engine, batch, bar)
                for number in alive:
                    sums[number] = found[number] if rung == 0 else sums[number] + found[number]
                    rung_errors[number, rung] = mean_error(sums[number] / (2 * count))
                done = count
            ranked = sorted(alive, key=lambda n: (rung_errors[n, -1], n))[:validate]
            validation = _evaluate({n: settings[n] for n in ranked}, seeds, seeds, store, "validation", engine,
                                   batch, bar)
        dataset = calibration_dataset(settings, sums, rung_errors, validation, key=key, budget=budget, seeds=seeds,
                                      batch=batch, seed=seed, validate=validate, command=command)
        if out:
            write_dataset(dataset, out)
            store.discard()
    return dataset


def _setting_seeds(budget, seeds, validate) -> int:
    """Seeds per structure run by a calibration, added over its settings: its rungs' new seeds and the validation's."""
    rungs, sizes = rung_seeds(seeds), rung_sizes(budget, seeds, validate)
    return sum(size * (count - before) for size, count, before in zip(sizes, rungs, (0, *rungs))) + validate * seeds


def calibration_cost(*, budget=512, seeds=100, validate=16, workers=None, scheduler=None, limits=None):
    """The calibration's cost: its rungs and validation as one Table 2 sweep of as many seeds as they run
    together, checked against ``limits`` before anything starts (:class:`~.cost.LimitError`)."""
    budget = check_int("budget", budget, low=1, high=100_000)
    seeds = check_int("seeds", seeds, low=1, high=100_000)
    validate = check_int("validate", validate, low=1, high=budget)
    sweep = get_stage("stage1", seeds=_setting_seeds(budget, seeds, validate), objectives=list(TABLE2),
                      scenario=defaults_setting())
    return estimate_cost(sweep, workers=workers, scheduler=scheduler, limits=limits)


def _evaluate(settings, seeds, first_seed, store, kind, engine, batch, bar) -> dict:
    """``{number: sums}`` (:func:`table2_sums`) of ``settings`` (``{trial: setting}``) on seeds from ``first_seed``,
    ``batch`` settings at a time: read from the checkpoint ``store`` (or None) where it holds them, else
    evaluated and stored (``kind``: the rung, or validation)."""
    out, todo = {}, {}
    for number, setting in settings.items():
        name = f"{kind}_{number:05d}"
        stored = store.load(name, (len(TABLE2), len(TABLE2_COLUMNS))) if store else None
        if stored is None:
            todo[number] = setting
        elif store.meta.get(name) != _jsonable(setting):
            raise CheckpointError(f"checkpoint {store.folder} does not match this calibration")
        else:
            out[number] = stored
    bar.update(len(out))
    numbers = list(todo)
    for start in range(0, len(numbers), batch):
        chosen = {number: todo[number] for number in numbers[start:start + batch]}
        found = table2_sums(chosen, seeds, first_seed=first_seed, engine=engine)
        for number, sums in found.items():
            if store:
                store.save(f"{kind}_{number:05d}", sums, meta=_jsonable(chosen[number]))
        out.update(found)
        bar.update(len(chosen))
    return out


def _jsonable(setting: dict) -> dict:
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in setting.items()}


def calibration_dataset(settings: dict, sums: dict, rung_errors, validation: dict, *, key, budget, seeds, batch, seed,
                        validate, command=None):
    """Every evaluated setting with its Table 2 cells, as an xarray Dataset (dims trial x row x column).

    ``sums`` holds each setting's Table 2 sums on the seeds it reached (its last rung),
    ``rung_errors`` its mean error on every rung (NaN: not reached) and ``validation`` the
    fresh-seed sums of the settings validated; the best of those (smallest fresh-seed error)
    is ``attrs['best_trial']``.
    """
    import xarray as xr

    from .. import __version__
    from ..experiments.environment import environment_json

    trials = sorted(settings)
    rungs = rung_seeds(seeds)
    reached = np.array([rungs[int(np.flatnonzero(np.isfinite(rung_errors[t]))[-1])] for t in trials])
    stacked = np.stack([sums[t] / (2 * count) for t, count in zip(trials, reached)])
    errors = table2_cells(stacked)
    coords = {"trial": np.array(trials, dtype=np.int64), "row": list(TABLE2), "column": list(TABLE2_COLUMNS),
              "rung": np.arange(len(rungs), dtype=np.int64),
              "rung_seeds": ("rung", np.array(rungs, dtype=np.int64), {"long_name": "seeds per structure of the rung"})}
    for name in search_space():
        values = [settings[t][name] for t in trials]
        numeric = all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in values)
        coords[name] = ("trial", np.array(values, dtype=np.float64) if numeric else np.array([str(v) for v in values]),
                        {"long_name": f"setting {name}"})
    fresh = np.stack([validation[t] / (2 * seeds) if t in validation else np.full((len(TABLE2), len(TABLE2_COLUMNS)),
                                                                                  np.nan) for t in trials])
    fresh_error = np.array([mean_error(f) if t in validation else np.nan for t, f in zip(trials, fresh)])
    cells, trial = ("trial", "row", "column"), ("trial",)
    data = {name: (dims, values, {"long_name": long_name, "units": "1"}) for name, dims, values, long_name in (
        ("means", cells, stacked, "mean over every Stage 1 run of the Table 2 objective on the seeds the setting reached"),
        ("relative_error", cells, errors, "|ours - paper| / paper of the Table 2 cell"),
        ("mean_relative_error", trial, np.array([mean_error(m) for m in stacked]),
         "mean |relative error| over the 30 Table 2 cells on the seeds the setting reached"),
        ("max_relative_error", trial, errors.max(axis=(1, 2)), "largest |relative error| of a Table 2 cell"),
        ("rung_error", ("trial", "rung"), np.asarray(rung_errors, dtype=float),
         "mean |relative error| of Table 2 on the rung's seeds (NaN: the setting did not reach the rung)"),
        ("paper", ("row", "column"), np.array(list(TABLE2.values())), "the paper's Table 2"),
        ("validation_means", cells, fresh, "the Table 2 cell's mean on fresh seeds (NaN: not validated)"),
        ("validation_error", trial, fresh_error,
         "mean |relative error| of Table 2 on fresh seeds (NaN: not validated)"),
    )}
    data["seeds_evaluated"] = (trial, reached.astype(np.int64), {"long_name": "seeds per structure the setting reached"})
    best = int(trials[int(np.nanargmin(fresh_error))])
    final = [t for t in trials if reached[t] == seeds]
    search_best = min(final, key=lambda t: (rung_errors[t, -1], t))
    runs = int((reached.sum() + len(validation) * seeds) * len(RUN_OBJECTIVES) * 2)
    attrs = {"title": "hazardval calibration against the paper's Table 2", "Conventions": "CF-1.10",
             "fingerprint": key, "search": "scrambled Sobol design, successive halving over seeds",
             "budget": budget, "seeds": seeds, "batch": batch, "sampler_seed": seed, "validated": validate,
             "halving": HALVING, "best_trial": best, "search_best_trial": int(search_best),
             "best_setting": json.dumps(_jsonable(settings[best]), sort_keys=True), "runs": runs,
             "hazardval_version": __version__, "environment": environment_json(),
             "command": command or "hazardval.experiments.calibrate(...)"}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def setting_of(dataset, trial: int) -> dict:
    """The setting of ``trial`` in a calibration dataset, with its values' own types back."""
    setting = {}
    for name, choices in search_space().items():
        value = dataset[name].sel(trial=trial).values.item()
        if is_range(choices):
            setting[name] = int(round(value)) if choices[0] == "int" else float(value)
        else:
            setting[name] = next(c for c in choices if str(c) == str(value))
    return setting


# ----------------------------------------------------------------------------- the shipped profile
#: The :func:`calibrate` arguments that decide its result (``batch`` and the workers do not).
IDENTITY = ("budget", "seeds", "seed", "validate")


def _arguments(dataset) -> dict:
    """The :func:`calibrate` arguments a calibration ``dataset`` was made with (:data:`IDENTITY`)."""
    attrs = dataset.attrs
    return {"budget": int(attrs["budget"]), "seeds": int(attrs["seeds"]), "seed": int(attrs["sampler_seed"]),
            "validate": int(attrs["validated"])}


def recorded_arguments(name="calibrated") -> dict:
    """The :func:`calibrate` arguments (:data:`IDENTITY`) profile ``name`` was made with."""
    recorded = profile_provenance(name)["arguments"]
    return {key: int(recorded[key]) for key in IDENTITY}


def profile_command(arguments: dict) -> str:
    """The ``hazardval calibrate`` command line of ``arguments``."""
    return "hazardval calibrate " + " ".join(f"--{name} {int(arguments[name])}" for name in IDENTITY)


class StaleProfileError(HazardvalError):
    """The shipped profile is not what its recorded command finds with this code."""


def profile_differences(dataset, name="calibrated") -> dict:
    """``{setting: (shipped, found)}`` where the calibration ``dataset``'s result differs from the
    result recorded in profile ``name`` (empty when they are the same, digit for digit)."""
    shipped = profile_provenance(name)["search_result"]
    found = _jsonable(setting_of(dataset, dataset.attrs["best_trial"]))
    return {key: (shipped.get(key), found.get(key)) for key in sorted(set(shipped) | set(found))
            if json.dumps(shipped.get(key)) != json.dumps(found.get(key))}


@dataclass(frozen=True)
class ProfileStatus:
    """How a calibration dataset compares with a shipped profile (:func:`profile_status`).

    Attributes
    ----------
    comparable : bool
        The dataset was made with the profile's recorded arguments (:data:`IDENTITY`).
    differences : dict
        ``{setting: (shipped, found)}`` where the results differ (empty: reproduced, or not comparable).
    environment : dict
        ``{entry: (recorded, here)}`` where the profile's recorded environment differs from the dataset's.
    """

    comparable: bool
    differences: dict
    environment: dict

    @property
    def reproduced(self) -> bool:
        return self.comparable and not self.differences


def profile_status(dataset, name="calibrated") -> ProfileStatus:
    """Whether ``dataset`` reproduces profile ``name``, what differs, and in which environment."""
    from ..experiments.environment import environment_differences

    provenance = profile_provenance(name)
    comparable = _arguments(dataset) == recorded_arguments(name)
    differences = profile_differences(dataset, name) if comparable else {}
    made_in = json.loads(dataset.attrs.get("environment", "{}"))
    return ProfileStatus(comparable, differences, environment_differences(provenance.get("environment", {}), made_in))


def status_line(status: ProfileStatus, name="calibrated") -> str:
    """One line on ``status``: reproduced, not comparable, or which settings and environment entries differ."""
    from ..experiments.environment import describe_differences

    command = profile_command(recorded_arguments(name))
    if not status.comparable:
        return f"this calibration ran with other arguments than the {name} profile's recorded command ({command})"
    if status.reproduced:
        return f"the recorded command ({command}) found exactly the shipped {name} setting"
    listed = "; ".join(f"{key}: shipped {a!r}, found {b!r}" for key, (a, b) in status.differences.items())
    return (f"the recorded command ({command}) found another setting than the shipped {name} profile ({listed}); "
            f"environment differences: {describe_differences(status.environment)}")


def check_profile(dataset, name="calibrated") -> bool:
    """Whether ``dataset`` reproduces profile ``name``, strictly (the tests' check).

    Returns False when the dataset was made with other arguments than the profile's recorded
    command (nothing to compare); True when it was and it found the shipped setting.

    Raises
    ------
    StaleProfileError
        When it was made with the recorded arguments and found another setting (the line
        names every setting that differs, shipped -> found, and the environment's differences).
    """
    status = profile_status(dataset, name)
    if status.comparable and not status.reproduced:
        raise StaleProfileError(status_line(status, name),
                                remedy="the book reports both settings; a maintainer ships the new one with "
                                       f"{profile_command(recorded_arguments(name))} --write-profile "
                                       f"hazardval/experiments/profiles/{name}.json")
    return status.comparable


def unseen_fit(setting: dict, *, seeds_stage1=100, seeds_stage2=50, first_seed=UNSEEN_FIRST_SEED, engine: Engine,
               progress=False) -> dict:
    """Table 2 and Table 3 of ``setting`` on seeds no search or selection saw: ``{stage: dataset}``.

    Stage 1 runs the Table 2 methods on seeds ``first_seed ..`` (+ ``seeds_stage1``), Stage 2
    the Table 3 methods on seeds ``first_seed ..`` (+ ``seeds_stage2``), every scenario.
    """
    sweeps = {name: get_stage(name, objectives=list(PAPER_TABLES[name]), scenario=dict(setting),
                              seeds=tuple(range(first_seed, first_seed + count)))
              for name, count in (("stage1", seeds_stage1), ("stage2", seeds_stage2))}
    return run_sweeps(sweeps, engine=engine, progress=progress, desc="unseen seeds")


def profile_record(dataset, *, command=None, engine: Engine, seeds_stage1=100, seeds_stage2=50) -> dict:
    """The JSON record of the ``calibrated`` profile made from a calibration ``dataset``.

    ``setting`` holds the result's values that differ from our defaults and are not inert;
    ``provenance.search_result`` every value of the result (what :func:`check_profile`
    compares); the errors are on seeds from :data:`UNSEEN_FIRST_SEED` for both profiles.
    """
    found = _jsonable(setting_of(dataset, dataset.attrs["best_trial"]))
    defaults = defaults_setting()
    inert = inert_readings(found)
    setting = {k: v for k, v in found.items() if k not in inert and json.dumps(v) != json.dumps(defaults[k])}
    arguments = _arguments(dataset)
    errors = {}
    for profile, chosen in (("defaults", {}), ("calibrated", setting)):
        fits = unseen_fit(chosen, seeds_stage1=seeds_stage1, seeds_stage2=seeds_stage2, engine=engine)
        errors[profile] = {stage: round(fit_summary(ds, n_boot=1)["mean_relative_error"], 4)
                           for stage, ds in fits.items()}
    first = UNSEEN_FIRST_SEED
    return {
        "setting": setting,
        "provenance": {
            "command": command or profile_command(arguments),
            "arguments": arguments,
            "environment": json.loads(dataset.attrs["environment"]),
            "calibration_fingerprint": dataset.attrs["fingerprint"],
            "trial": int(dataset.attrs["best_trial"]),
            "settings_evaluated": int(dataset.sizes["trial"]),
            "search_result": found,
            "table2_search_seeds_mean_relative_error": round(float(dataset["mean_relative_error"].sel(
                trial=dataset.attrs["best_trial"])), 4),
            "table2_mean_relative_error": {p: e["stage1"] for p, e in errors.items()},
            "table3_mean_relative_error": {p: e["stage2"] for p, e in errors.items()},
            "measured_with": (f"hazardval.study.fit.fit_summary on Stage 1 (Table 2 methods) seeds {first}-"
                              f"{first + seeds_stage1 - 1} and Stage 2 (Table 3 methods) seeds {first}-"
                              f"{first + seeds_stage2 - 1}, seeds neither the search nor its selection saw"),
            "note": ("setting leaves out the values equal to our defaults' and the inert readings; the shapes keep "
                     "every digit: they are part of the worlds' random keys, so a rounded value meets other worlds."),
        },
    }


def write_profile(record: dict, path) -> Path:
    """Write a profile record (:func:`profile_record`) as JSON, atomically."""
    path = check_writable(path)
    atomic_write(path, (json.dumps(record, indent=2, sort_keys=True) + "\n").encode())
    return path


# ----------------------------------------------------------------------------- the delta sweep
#: The chance constraint's bounds of the delta-sensitivity sweep: 0.20 to 0.60 in steps of 0.01.
DELTA_GRID = tuple(round(0.2 + 0.01 * i, 2) for i in range(41))


def chance_delta_sweeps(profiles=("defaults", "calibrated"), *, deltas=DELTA_GRID, seeds=100, engine: Engine,
                        progress=False) -> dict:
    """Stage 1 runs of ``chance_constrained(delta)`` for each delta of ``deltas``, per profile:
    ``{profile: dataset}``, all on one engine.

    The knife edge of the paper's delta = 0.35 = b0 * l (a fresh cell's risk under our
    defaults' prior) shows as a step in every metric.
    """
    methods = [f"chance_constrained(delta={float(d)!r})" for d in deltas]
    sweeps = {p: get_stage("stage1", profile=p, objectives=methods, seeds=seeds) for p in profiles}
    return run_sweeps(sweeps, engine=engine, progress=progress, desc="delta sweep")
