"""Calibration: which reading of what the paper leaves unstated reproduces its Table 2.

A *setting* is one value for every reading of :data:`hazardval.model.scenario.READINGS`
plus the structure shapes the paper describes only in words ("a few Gaussian blobs", "a
band at about half the grid size"), shared by every method: no per-method knob. The
search minimises the mean |relative error| of the 30 cells of the paper's Table 2 (its five
rows times six metrics), measured on Stage 1 runs of the five Table 2 methods. Table 3 and
the case study are never seen by the search: they are the held-out check.

Discrete readings are categorical choices and the shapes bounded ranges of a TPE sampler
(optuna); trials are asked in fixed-size batches, evaluated on the sweep engine (this
process, local workers or a dask scheduler) and told back in order, so the sequence of
settings, and so the dataset, is the same whatever the number of workers. Every evaluated
setting is checkpointed; an interrupted calibration restarted with the same command replays
the sampler through the stored trials and evaluates only the rest.
"""

from __future__ import annotations

import hashlib
import json
import warnings

import numpy as np

from ..errors import HazardvalError, OutputError
from ..model.execution import METRICS
from ..model.scenario import READINGS, Scenario
from ..model.validation import check_int
from .checkpoint import checkpointed
from .files import check_writable
from .schema import write_dataset
from .stages import stage as get_stage
from .sweep import fingerprint as stage_fingerprint
from .sweep import run_tasks

#: The paper's Table 2 (Stage 1 means), rows and columns as the paper prints them.
TABLE2_COLUMNS = ("entropy_reduction", "hazard_risk", "total_risk", "losses", "hazard_losses", "malfunction_losses")
TABLE2 = {
    "shannon": (41.72, 30.96, 33.00, 21.21, 14.62, 7.36),
    "risk_penalized(eta=2)": (38.90, 21.10, 25.37, 16.22, 8.00, 8.55),
    "behavioral(alpha=1,eta=2)": (38.89, 21.19, 25.44, 16.11, 7.97, 8.53),
    "behavioral(alpha=0.8,eta=2)": (18.46, 9.49, 16.39, 11.81, 3.15, 8.79),
    "chance_constrained(delta=0.35)": (8.18, 5.20, 13.07, 9.96, 1.27, 8.76),
}

#: The structure shapes searched, as bounded ranges of plausible readings of the paper's words.
SHAPES = {
    "n_clusters": ("int", 2, 5),          # "a few Gaussian blobs"
    "cluster_sigma": ("float", 1.0, 2.5),  # blob width, in cells
    "frontier_radius": ("float", 6.0, 8.5),  # "a band at about half the grid size" (n / 2 = 7.5)
    "frontier_width": ("float", 0.5, 2.0),  # the band's standard deviation, in cells
}
#: The prior's readings: the SPEC's 0.5, or the hazard density.
PRIORS = (0.5, "density")


def search_space() -> dict:
    """Every searched setting name with its choices (tuple) or its range (kind, low, high)."""
    space = {name: allowed for name, (_, allowed) in READINGS.items()}
    space["prior"] = PRIORS
    space.update(SHAPES)
    return space


def is_range(choices) -> bool:
    """Whether a :func:`search_space` entry is a range ``(kind, low, high)`` rather than choices."""
    return isinstance(choices[0], str) and choices[0] in ("int", "float")


def spec_setting() -> dict:
    """The SPEC's value of every searched setting (the ``spec`` profile)."""
    scenario = Scenario()
    return {name: getattr(scenario, name) if name != "frontier_radius" else scenario.effective_frontier_radius
            for name in search_space()}


def _suggest(trial) -> dict:
    """One setting from an optuna trial (define-by-run: chance_risk='total' needs malfunction per step)."""
    setting = {}
    for name, (_, allowed) in READINGS.items():
        if name == "chance_risk":
            continue
        setting[name] = trial.suggest_categorical(name, list(allowed))
    setting["chance_risk"] = (trial.suggest_categorical("chance_risk", list(READINGS["chance_risk"][1]))
                              if setting["malfunction_per"] == "step" else "hazard")
    setting["prior"] = trial.suggest_categorical("prior", list(PRIORS))
    for name, (kind, low, high) in SHAPES.items():
        suggest = trial.suggest_int if kind == "int" else trial.suggest_float
        setting[name] = suggest(name, low, high)
    return setting


def table2_cells(means: np.ndarray) -> np.ndarray:
    """|relative error| of each Table 2 cell: ``means`` is ``(rows, columns)`` in :data:`TABLE2` order."""
    paper = np.array(list(TABLE2.values()))
    return np.abs(means - paper) / paper


class _TrialStore:
    """The calibration's view of its checkpoint store: a piece per evaluated setting (its Table 2
    means), the setting its metadata."""

    def __init__(self, store):
        self.store, self.folder = store, store.folder

    def load(self, number: int, kind: str = "trial"):
        means = self.store.load(f"{kind}_{number:05d}", (len(TABLE2), len(TABLE2_COLUMNS)))
        return None if means is None else (self.store.meta.get(f"{kind}_{number:05d}"), means)

    def save(self, number: int, setting: dict, means: np.ndarray, kind: str = "trial"):
        self.store.save(f"{kind}_{number:05d}", means, meta=setting)


def _table2_sweep(setting: dict, seeds: int, first_seed: int = 0):
    """The Stage 1 sweep of the Table 2 methods under ``setting``, on seeds ``first_seed, ...``."""
    return get_stage("stage1", seeds=tuple(range(first_seed, first_seed + seeds)), objectives=list(TABLE2),
                     scenario=dict(setting))


def _evaluate(settings: dict, seeds: int, *, workers, scheduler, tag, first_seed=0) -> dict:
    """``{trial: (rows, columns) means over every run}`` of each setting, on the sweep engine."""
    from .sweep import SEEDS_PER_CHUNK, chunks_of, scenarios_of

    columns = [METRICS.index(name) for name in TABLE2_COLUMNS]
    tasks, order = [], {}
    for number, setting in settings.items():
        sweep = _table2_sweep(setting, seeds, first_seed)
        kwargs = [s.parameters() for s in scenarios_of(sweep)]
        order[number] = []
        for chunk_id, s, start, stop in chunks_of(sweep, SEEDS_PER_CHUNK):
            item = (f"t{number:05d}-{chunk_id}", number)
            order[number].append(item)
            tasks.append((item, (kwargs[s], tuple(sweep.objectives), tuple(sweep.seeds[start:stop]))))
    chunks = {}

    def finish(item, array):  # array: (methods, seeds, METRICS)
        chunks[item] = array[:, :, columns]

    run_tasks(tasks, finish, workers=workers, scheduler=scheduler, tag=tag)
    # Chunks finish in any order: join them in chunk order, so the means are bit-identical.
    return {number: np.concatenate([chunks[item] for item in order[number]], axis=1).mean(axis=1)
            for number in settings}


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
        the settings), ``means`` and ``relative_error`` per Table 2 cell, ``mean_relative_error``.
    """
    try:
        import optuna  # noqa: F401 - only whether it is installed, before anything starts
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
    search = dict(budget=budget, seeds=seeds, batch=batch, seed=seed, validate=validate, key=key, workers=workers,
                  scheduler=scheduler, progress=progress, command=command)
    if out is None:
        if report is not None:
            report(estimate.summary())
        return _search(None, **search)
    out = check_writable(out)
    with checkpointed(out, key, fresh=fresh) as store:
        if report is not None:  # the output is ours: the work starts now
            report(estimate.summary())
        dataset = _search(_TrialStore(store), **search)
        write_dataset(dataset, out)
        store.discard()
    return dataset


def calibration_cost(*, budget=500, seeds=100, validate=16, workers=None, scheduler=None, limits=None):
    """The calibration's cost: its ``budget + validate`` evaluations as one Table 2 sweep of that many times
    ``seeds`` seeds, checked against ``limits`` before anything starts (:class:`~.cost.LimitError`)."""
    from .sweep import estimate_cost

    sweep = get_stage("stage1", seeds=seeds * (budget + validate), objectives=list(TABLE2), scenario=spec_setting())
    return estimate_cost(sweep, workers=workers, scheduler=scheduler, limits=limits)


def _search(store, *, budget, seeds, batch, seed, validate, key, workers, scheduler, progress, command):
    """The search and its validation: the calibration dataset (``store``: the checkpoint, or None)."""
    import optuna

    from .progress import progress as progress_bar

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(4 * batch, budget), multivariate=True,
                                         group=True, constant_liar=True)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    study.enqueue_trial(_optuna_params(spec_setting()))
    settings, means = {}, {}
    bar = progress_bar(budget, enabled=progress, desc="calibrate", unit="setting")  # also to reproduce's terminal
    try:
        while len(settings) < budget:
            asked = [study.ask() for _ in range(min(batch, budget - len(settings)))]
            proposed = {trial.number: _suggest(trial) for trial in asked}
            todo = {}
            for number, setting in proposed.items():
                stored = store.load(number) if store else None
                if stored is not None:
                    if stored[0] != _jsonable(setting):
                        raise OutputError(f"checkpoint {store.folder} does not match this calibration; delete it "
                                             "or pass --fresh")
                    means[number] = stored[1]
                else:
                    todo[number] = setting
            if todo:
                fresh_means = _evaluate(todo, seeds, workers=workers, scheduler=scheduler, tag=key)
                for number in sorted(fresh_means):
                    means[number] = fresh_means[number]
                    if store:
                        store.save(number, _jsonable(proposed[number]), fresh_means[number])
            for trial in asked:
                study.tell(trial, float(table2_cells(means[trial.number]).mean()))
                settings[trial.number] = proposed[trial.number]
            bar.update(len(asked))
        validation = _validate(settings, means, validate, seeds, store, workers=workers, scheduler=scheduler, tag=key)
    finally:
        bar.close()
    return calibration_dataset(settings, means, validation, key=key, budget=budget, seeds=seeds, batch=batch,
                               seed=seed, command=command)


def _validate(settings, means, count, seeds, store, **engine) -> dict:
    """Means on fresh seeds of the ``count`` best settings of the search: ``{trial: means}``."""
    ranked = sorted(settings, key=lambda number: (float(table2_cells(means[number]).mean()), number))[:count]
    out, todo = {}, {}
    for number in ranked:
        stored = store.load(number, "validation") if store else None
        if stored is None:
            todo[number] = settings[number]
        else:
            out[number] = stored[1]
    if todo:
        for number, found in _evaluate(todo, seeds, first_seed=seeds, **engine).items():
            out[number] = found
            if store:
                store.save(number, _jsonable(settings[number]), found, "validation")
    return out


def _optuna_params(setting: dict) -> dict:
    params = dict(setting)
    if params["malfunction_per"] != "step":
        params.pop("chance_risk")
    return params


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
    data = {
        "means": (("trial", "row", "column"), stacked,
                  {"long_name": "mean over every Stage 1 run of the Table 2 method", "units": "1"}),
        "relative_error": (("trial", "row", "column"), errors,
                           {"long_name": "|ours - paper| / paper of the Table 2 cell", "units": "1"}),
        "mean_relative_error": (("trial",), errors.mean(axis=(1, 2)),
                                {"long_name": "mean |relative error| over the 30 Table 2 cells", "units": "1"}),
        "max_relative_error": (("trial",), errors.max(axis=(1, 2)),
                               {"long_name": "largest |relative error| of a Table 2 cell", "units": "1"}),
        "paper": (("row", "column"), np.array(list(TABLE2.values())), {"long_name": "the paper's Table 2", "units": "1"}),
    }
    fresh = np.full_like(stacked, np.nan)
    for i, number in enumerate(trials):
        if number in validation:
            fresh[i] = validation[number]
    fresh_error = table2_cells(fresh).mean(axis=(1, 2))
    data["validation_means"] = (("trial", "row", "column"), fresh,
                                {"long_name": "the Table 2 cell's mean on fresh seeds (NaN: not validated)", "units": "1"})
    data["validation_error"] = (("trial",), fresh_error,
                                {"long_name": "mean |relative error| of Table 2 on fresh seeds (NaN: not validated)",
                                 "units": "1"})
    best = int(trials[int(np.nanargmin(fresh_error))])
    search_best = int(trials[int(np.argmin(errors.mean(axis=(1, 2))))])
    attrs = {"title": "hazardval calibration against the paper's Table 2", "Conventions": "CF-1.10",
             "fingerprint": key, "budget": budget, "seeds": seeds, "batch": batch, "sampler_seed": seed,
             "validated": len(validation), "best_trial": best, "search_best_trial": search_best,
             "best_setting": json.dumps(_jsonable(settings[best]), sort_keys=True),
             "hazardval_version": __version__, "command": command or "hazardval.experiments.calibrate(...)"}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def variants(setting: dict) -> dict:
    """One-at-a-time changes of ``setting``: ``{label: setting}`` with one reading flipped, or one
    shape moved to an end of its searched range."""
    out = {}
    for name, choices in search_space().items():
        if is_range(choices):
            candidates = [choices[1], choices[2]]
        else:
            candidates = [c for c in choices if str(c) != str(setting[name])]
        for value in candidates:
            changed = {**setting, name: value}
            if changed["chance_risk"] == "total" and changed["malfunction_per"] != "step":
                continue  # not a valid reading (the total risk then depends on the path)
            if value == setting[name]:
                continue
            out[f"{name}={value}"] = changed
    return out


def reading_effects(setting: dict, *, seeds=100, workers=None, scheduler=None):
    """Table 2 cells of ``setting`` and of each of its :func:`variants` (which option moves which cell).

    Returns
    -------
    xarray.Dataset
        ``means`` and ``relative_error`` over ``variant x row x column``; the first variant,
        ``"as is"``, is ``setting`` itself.
    """
    import xarray as xr

    seeds = check_int("seeds", seeds, low=1, high=100_000)
    labels = ["as is", *variants(setting)]
    settings = {i: s for i, s in enumerate([setting, *variants(setting).values()])}
    means = _evaluate(settings, seeds, workers=workers, scheduler=scheduler, tag="effects")
    stacked = np.stack([means[i] for i in range(len(labels))])
    errors = table2_cells(stacked)
    return xr.Dataset(
        {"means": (("variant", "row", "column"), stacked, {"long_name": "mean of the Table 2 cell", "units": "1"}),
         "relative_error": (("variant", "row", "column"), errors,
                            {"long_name": "|ours - paper| / paper", "units": "1"}),
         "mean_relative_error": (("variant",), errors.mean(axis=(1, 2)),
                                 {"long_name": "mean |relative error| over Table 2", "units": "1"})},
        coords={"variant": labels, "row": list(TABLE2), "column": list(TABLE2_COLUMNS)},
        attrs={"setting": json.dumps(_jsonable(setting), sort_keys=True), "seeds": seeds})


#: The chance constraint's bounds of the delta-sensitivity sweep: 0.20 to 0.60 in steps of 0.01.
DELTA_GRID = tuple(round(0.2 + 0.01 * i, 2) for i in range(41))


def chance_delta_sweep(profile="spec", *, deltas=DELTA_GRID, seeds=100, workers=None, scheduler=None,
                       progress=False):
    """Stage 1 runs of ``chance_constrained(delta)`` for each delta of ``deltas`` under ``profile``.

    The knife edge of the paper's delta = 0.35 = b0 * l (a fresh cell's risk under the
    SPEC's prior) shows as a step in every metric.
    """
    from .sweep import run_sweep

    methods = [f"chance_constrained(delta={float(d)!r})" for d in deltas]
    return run_sweep(get_stage("stage1", profile=profile, objectives=methods, seeds=seeds), workers=workers,
                     scheduler=scheduler, progress=progress, command=f"chance_delta_sweep({profile!r})")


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


def near_best(dataset, *, factor=1.5, max_settings=24) -> list:
    """Trials whose Table 2 error is within ``factor`` times the best, at most ``max_settings`` of them.

    When more qualify, the ones kept are spread evenly over the qualifying trials ranked by
    error (the best and the worst qualifying trial always among them), so the sample spans
    the whole near-best set.
    """
    errors = dataset["mean_relative_error"].to_series().sort_values(kind="mergesort")
    eligible = errors[errors <= factor * errors.iloc[0]]
    max_settings = check_int("max_settings", max_settings, low=1)
    if len(eligible) <= max_settings:
        return [int(t) for t in eligible.index]
    picks = np.unique(np.round(np.linspace(0, len(eligible) - 1, max_settings)).astype(int))
    return [int(eligible.index[i]) for i in picks]
