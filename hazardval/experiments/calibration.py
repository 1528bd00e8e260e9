"""Calibration: which reading of what the paper leaves unstated reproduces its Table 2.

A *setting* is one value for every reading of :data:`hazardval.model.scenario.READINGS`
(except the two that contradict the paper's Eq. (14), :data:`COUNTERFACTUALS`), the prior,
and the structure shapes (our own knobs: the paper says nothing about shapes), shared by
every method: no per-method knob. The search minimises the mean |relative error| of the 30
cells of the paper's Table 2 (:data:`hazardval.analysis.paper.PAPER_TABLES`), measured on
Stage 1 runs of the five Table 2 methods. Table 3 and the case study are never seen by the
search: they are the held-out check.

Discrete readings are categorical choices and the shapes bounded ranges of a TPE sampler
(optuna), asked define-by-run so that a reading that cannot matter under the others
(:func:`inert_readings`) is never asked. Trials are asked in fixed-size batches, evaluated
on local worker processes or a dask scheduler (:class:`Engine`), and told back in order, so
the sequence of settings, and so the dataset, is the same whatever the number of workers.
Every evaluated setting is checkpointed; an interrupted calibration restarted with the same
command replays the sampler through the stored trials and evaluates only the rest.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import resource
import time
import warnings
from pathlib import Path

import numpy as np

from ..analysis.fit import fit_summary
from ..analysis.paper import PAPER_COLUMNS, PAPER_TABLES
from ..errors import HazardvalError
from ..model.execution import METRICS
from ..model.scenario import READINGS, Scenario
from ..model.validation import check_int
from .backends import local_pool
from .checkpoint import CheckpointError, checkpointed
from .files import atomic_write, check_writable
from .profiles import profile_provenance
from .progress import progress as progress_reporter
from .schema import to_dataset, write_dataset
from .stages import stage as get_stage
from .sweep import SEEDS_PER_CHUNK, _scenario_settings, chunks_of, estimate_cost, run_chunk, run_tasks, scenarios_of
from .sweep import fingerprint as stage_fingerprint
from .sweep import validate_stage

#: The paper's Table 2 (Stage 1 means) and its columns: the one copy, in :mod:`hazardval.analysis.paper`.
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


def spec_setting() -> dict:
    """Our defaults' value of every searched setting (the ``spec`` profile)."""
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
    get = {**spec_setting(), **setting}.get
    out = {}
    if get("allow_stay") and not get("start_in_path") and get("chance_risk", "hazard") == "hazard":
        out["infeasible"] = "inert while stays are allowed and the start is not in V (the all-stay path is feasible)"
    if get("protected") != "base_and_neighbours":
        out["prior_safe"] = "inert unless the base's neighbours are protected"
    return out


def _suggest(trial) -> dict:
    """One setting from an optuna trial, asking only the readings that are not inert (define-by-run)."""
    space = search_space()
    first = ("allow_stay", "start_in_path", "protected")  # the readings that decide which others are inert
    chosen = {name: trial.suggest_categorical(name, list(space[name])) for name in first}
    inert = inert_readings(chosen)
    setting = {**spec_setting(), **chosen}  # the inert readings keep our defaults' value
    for name, choices in space.items():
        if name in chosen or name in inert:
            continue
        if is_range(choices):
            kind, low, high = choices
            setting[name] = (trial.suggest_int if kind == "int" else trial.suggest_float)(name, low, high)
        else:
            setting[name] = trial.suggest_categorical(name, list(choices))
    return setting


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


def evaluate_settings(settings: dict, seeds: int, *, first_seed: int = 0, engine: Engine) -> dict:
    """``{key: (rows, columns) Table 2 means}`` of each setting of ``settings`` (``{key: setting}``).

    Each mean is over every Stage 1 run of the row's method (both structures, seeds
    ``first_seed .. first_seed + seeds - 1``), in scenario-then-seed order.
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
        runs = np.concatenate([chunks[item] for item, _ in tasks if item[0] == key], axis=1)
        means = dict(zip(RUN_OBJECTIVES, np.ascontiguousarray(runs[:, :, columns]).mean(axis=1)))
        out[key] = np.stack([means[SAME_RUNS.get(label, label)] for label in TABLE2])
    return out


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
        settings, objectives = _scenario_settings(sweep), tuple(sweep.objectives)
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


def _key(budget, seeds, batch, seed, validate) -> str:
    payload = json.dumps({"budget": budget, "seeds": seeds, "batch": batch, "seed": seed, "validate": validate,
                          "space": {k: list(map(str, v)) for k, v in search_space().items()},
                          "table2": TABLE2, "stage": stage_fingerprint(_table2_sweep({}, seeds))}, sort_keys=True)
    return hashlib.blake2b(payload.encode(), digest_size=16).hexdigest()


def calibrate(*, budget=500, seeds=100, batch=16, seed=0, validate=16, out=None, workers=None, scheduler=None,
              fresh=False, progress=True, command=None, limits=None, report=None):
    """Search the readings and shapes for the setting that best reproduces Table 2.

    Parameters
    ----------
    budget : int, default 500
        Settings to evaluate (the first ``batch`` include the SPEC's, so the search starts
        from it).
    seeds : int, default 100
        Seeds per structure of each evaluation (Stage 1 has 100).
    batch : int, default 16
        Settings asked of the sampler at once and evaluated together. Part of the result's
        identity (like the sampler ``seed``); the number of workers is not.
    seed : int, default 0
        Seed of the TPE sampler.
    validate : int, default 16
        The best this many settings of the search are evaluated again on fresh seeds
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
        One entry per evaluated setting along ``trial``: its values (coordinates named after
        the settings), ``means`` and ``relative_error`` per Table 2 cell, ``mean_relative_error``;
        ``attrs['runs']`` counts the runs simulated for it.
    """
    try:
        import optuna  # before anything starts: whether it is installed
    except ImportError:
        raise HazardvalError("the calibration search needs optuna, which is not installed",
                             remedy="pip install 'hazardval[calibrate]'") from None

    budget = check_int("budget", budget, low=1, high=100_000)
    validate = check_int("validate", validate, low=1, high=budget)
    seeds = check_int("seeds", seeds, low=1, high=100_000)
    batch = check_int("batch", batch, low=1, high=1024)
    seed = check_int("seed", seed, low=0)
    estimate = calibration_cost(budget=budget, seeds=seeds, validate=validate, workers=workers,
                                scheduler=scheduler, limits=limits)
    key = _key(budget, seeds, batch, seed, validate)
    out = None if out is None else check_writable(out)
    with (checkpointed(out, key, fresh=fresh) if out else contextlib.nullcontext()) as store:
        if report is not None:  # the output (if any) is ours: the work starts now
            report(estimate.summary())
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
        sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(4 * batch, budget), multivariate=True,
                                             group=True, constant_liar=True)
        study = optuna.create_study(direction="minimize", sampler=sampler)
        inert = inert_readings(spec_setting())
        study.enqueue_trial({name: value for name, value in spec_setting().items() if name not in inert})
        settings, means = {}, {}
        with (Engine(workers, scheduler, tag=key) as engine,
              progress_reporter(budget, enabled=progress, desc="calibrate", unit="setting") as bar):
            while len(settings) < budget:
                asked = [study.ask() for _ in range(min(batch, budget - len(settings)))]
                proposed = {trial.number: _suggest(trial) for trial in asked}
                means.update(_evaluate(proposed, seeds, 0, store, "trial", engine))
                for trial in asked:
                    study.tell(trial, float(table2_cells(means[trial.number]).mean()))
                settings.update(proposed)
                bar.update(len(asked))
            # The search's own minimum is biased low: its best settings are evaluated again on fresh seeds.
            ranked = sorted(settings, key=lambda n: (float(table2_cells(means[n]).mean()), n))[:validate]
            validation = _evaluate({n: settings[n] for n in ranked}, seeds, seeds, store, "validation", engine)
        dataset = calibration_dataset(settings, means, validation, key=key, budget=budget, seeds=seeds, batch=batch,
                                      seed=seed, command=command)
        if out:
            write_dataset(dataset, out)
            store.discard()
    return dataset


def calibration_cost(*, budget=500, seeds=100, validate=16, workers=None, scheduler=None, limits=None):
    """The calibration's cost: its ``budget + validate`` evaluations as one Table 2 sweep of that many times
    ``seeds`` seeds, checked against ``limits`` before anything starts (:class:`~.cost.LimitError`)."""
    sweep = get_stage("stage1", seeds=seeds * (budget + validate), objectives=list(TABLE2), scenario=spec_setting())
    return estimate_cost(sweep, workers=workers, scheduler=scheduler, limits=limits)


def _evaluate(settings, seeds, first_seed, store, kind, engine) -> dict:
    """``{number: means}`` of ``settings`` (``{trial: setting}``) on seeds from ``first_seed``: read from the
    checkpoint ``store`` (or None) where it holds them, else evaluated and stored (``kind``: trial or validation)."""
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
    found = evaluate_settings(todo, seeds, first_seed=first_seed, engine=engine) if todo else {}
    for number, means in found.items():
        if store:
            store.save(f"{kind}_{number:05d}", means, meta=_jsonable(settings[number]))
    return {**out, **found}


def _jsonable(setting: dict) -> dict:
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in setting.items()}


def calibration_dataset(settings: dict, means: dict, validation: dict, *, key, budget, seeds, batch, seed,
                        command=None):
    """Every evaluated setting with its Table 2 cells, as an xarray Dataset (dims trial x row x column).

    ``validation`` holds the fresh-seed means of the settings validated; the best of those
    (smallest fresh-seed error) is ``attrs['best_trial']``.
    """
    import xarray as xr

    from .. import __version__

    trials = sorted(settings)
    stacked = np.stack([means[t] for t in trials])
    errors = table2_cells(stacked)
    coords = {"trial": np.array(trials, dtype=np.int64), "row": list(TABLE2), "column": list(TABLE2_COLUMNS)}
    for name in search_space():
        values = [settings[t][name] for t in trials]
        numeric = all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in values)
        coords[name] = ("trial", np.array(values, dtype=np.float64) if numeric else np.array([str(v) for v in values]),
                        {"long_name": f"setting {name}"})
    fresh = np.stack([validation[t] if t in validation else np.full_like(means[t], np.nan) for t in trials])
    fresh_error = table2_cells(fresh).mean(axis=(1, 2))
    cells, trial = ("trial", "row", "column"), ("trial",)
    data = {name: (dims, values, {"long_name": long_name, "units": "1"}) for name, dims, values, long_name in (
        ("means", cells, stacked, "mean over every Stage 1 run of the Table 2 method"),
        ("relative_error", cells, errors, "|ours - paper| / paper of the Table 2 cell"),
        ("mean_relative_error", trial, errors.mean(axis=(1, 2)), "mean |relative error| over the 30 Table 2 cells"),
        ("max_relative_error", trial, errors.max(axis=(1, 2)), "largest |relative error| of a Table 2 cell"),
        ("paper", ("row", "column"), np.array(list(TABLE2.values())), "the paper's Table 2"),
        ("validation_means", cells, fresh, "the Table 2 cell's mean on fresh seeds (NaN: not validated)"),
        ("validation_error", trial, fresh_error,
         "mean |relative error| of Table 2 on fresh seeds (NaN: not validated)"),
    )}
    best = int(trials[int(np.nanargmin(fresh_error))])
    search_best = int(trials[int(np.argmin(errors.mean(axis=(1, 2))))])
    runs = (len(trials) + len(validation)) * len(RUN_OBJECTIVES) * 2 * seeds
    attrs = {"title": "hazardval calibration against the paper's Table 2", "Conventions": "CF-1.10",
             "fingerprint": key, "budget": budget, "seeds": seeds, "batch": batch, "sampler_seed": seed,
             "validated": len(validation), "best_trial": best, "search_best_trial": search_best,
             "best_setting": json.dumps(_jsonable(settings[best]), sort_keys=True), "runs": runs,
             "hazardval_version": __version__, "command": command or "hazardval.experiments.calibrate(...)"}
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
def _arguments(dataset) -> dict:
    """The :func:`calibrate` arguments a calibration ``dataset`` was made with, in the CLI's spelling."""
    attrs = dataset.attrs
    return {"budget": int(attrs["budget"]), "seeds": int(attrs["seeds"]), "batch": int(attrs["batch"]),
            "seed": int(attrs["sampler_seed"]), "validate": int(attrs["validated"])}


def recorded_arguments(name="calibrated") -> dict:
    """The :func:`calibrate` arguments (budget, seeds, batch, seed, validate) profile ``name`` was made with."""
    return dict(profile_provenance(name)["arguments"])


def profile_command(arguments: dict) -> str:
    """The ``hazardval calibrate`` command line of ``arguments``."""
    names = ("budget", "seeds", "batch", "seed", "validate")
    return "hazardval calibrate " + " ".join(f"--{name} {int(arguments[name])}" for name in names)


class StaleProfileError(HazardvalError):
    """The shipped profile is not what its recorded command finds with this code."""


def profile_differences(dataset, name="calibrated") -> dict:
    """``{setting: (shipped, found)}`` where the calibration ``dataset``'s result differs from the
    result recorded in profile ``name`` (empty when they are the same, digit for digit)."""
    shipped = profile_provenance(name)["search_result"]
    found = _jsonable(setting_of(dataset, dataset.attrs["best_trial"]))
    return {key: (shipped.get(key), found.get(key)) for key in sorted(set(shipped) | set(found))
            if json.dumps(shipped.get(key)) != json.dumps(found.get(key))}


def check_profile(dataset, name="calibrated") -> bool:
    """Whether ``dataset`` reproduces profile ``name``.

    Returns False when the dataset was made with other arguments than the profile's recorded
    command (nothing to compare); True when it was and it found the shipped setting.

    Raises
    ------
    StaleProfileError
        When it was made with the recorded arguments and found another setting (the line
        names every setting that differs, shipped -> found).
    """
    arguments = recorded_arguments(name)
    if any(made != int(arguments[k]) for k, made in _arguments(dataset).items()):
        return False
    differences = profile_differences(dataset, name)
    if differences:
        listed = "; ".join(f"{key}: shipped {a!r}, found {b!r}" for key, (a, b) in differences.items())
        raise StaleProfileError(f"the shipped {name} profile is stale: its recorded command "
                                f"({profile_command(arguments)}) now finds another setting ({listed})",
                                remedy="regenerate it: hazardval calibrate ... --write-profile "
                                       "hazardval/experiments/profiles/calibrated.json")
    return True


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
    defaults = spec_setting()
    inert = inert_readings(found)
    setting = {k: v for k, v in found.items() if k not in inert and json.dumps(v) != json.dumps(defaults[k])}
    arguments = _arguments(dataset)
    errors = {}
    for profile, chosen in (("spec", {}), ("calibrated", setting)):
        fits = unseen_fit(chosen, seeds_stage1=seeds_stage1, seeds_stage2=seeds_stage2, engine=engine)
        errors[profile] = {stage: round(fit_summary(ds, n_boot=1)["mean_relative_error"], 4)
                           for stage, ds in fits.items()}
    first = UNSEEN_FIRST_SEED
    return {
        "setting": setting,
        "provenance": {
            "command": command or profile_command(arguments),
            "arguments": arguments,
            "calibration_fingerprint": dataset.attrs["fingerprint"],
            "trial": int(dataset.attrs["best_trial"]),
            "settings_evaluated": int(dataset.sizes["trial"]),
            "search_result": found,
            "table2_search_seeds_mean_relative_error": round(float(dataset["mean_relative_error"].sel(
                trial=dataset.attrs["best_trial"])), 4),
            "table2_mean_relative_error": {p: e["stage1"] for p, e in errors.items()},
            "table3_mean_relative_error": {p: e["stage2"] for p, e in errors.items()},
            "measured_with": (f"hazardval.analysis.fit.fit_summary on Stage 1 (Table 2 methods) seeds {first}-"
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


def chance_delta_sweeps(profiles=("spec", "calibrated"), *, deltas=DELTA_GRID, seeds=100, engine: Engine,
                        progress=False) -> dict:
    """Stage 1 runs of ``chance_constrained(delta)`` for each delta of ``deltas``, per profile:
    ``{profile: dataset}``, all on one engine.

    The knife edge of the paper's delta = 0.35 = b0 * l (a fresh cell's risk under our
    defaults' prior) shows as a step in every metric.
    """
    methods = [f"chance_constrained(delta={float(d)!r})" for d in deltas]
    sweeps = {p: get_stage("stage1", profile=p, objectives=methods, seeds=seeds) for p in profiles}
    return run_sweeps(sweeps, engine=engine, progress=progress, desc="delta sweep")
