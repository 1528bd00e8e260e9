"""Experiments layer: Stage 1 / Stage 2 sweeps as self-describing xarray datasets.

A sweep is cut into chunks of ``(scenario, block of seeds)`` that run every method on
the same worlds. Chunks run in this process, in local worker processes, or on an
existing ``dask.distributed`` cluster; every run depends only on its scenario, method
and seed, so the dataset is bit-identical whatever the backend, worker count or order.
Finished chunks are checkpointed (one file each, written atomically) in
``<out>.partial/``; a killed sweep restarted with the same command resumes from them,
and a checkpoint made with other parameters is refused. The final netCDF file is
written atomically.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import shutil
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..errors import HazardvalError
from ..model.validation import check_int
from ..model.execution import METRICS, simulate_seeds
from ..model.objectives import parse_method
from ..model.scenario import Scenario
from .files import atomic_write, check_writable
from .schema import FORMAT_VERSION, to_dataset, write_dataset
from .stages import Stage, check_scenario_keys
from .stages import stage as get_stage
from ..model.world import make_world

SEEDS_PER_CHUNK = 10


class CheckpointError(HazardvalError):
    """A checkpoint that does not belong to this sweep, or is damaged."""


def _scenario_settings(sweep: Stage) -> list:
    """Keywords of the sweep's scenarios, in dataset order (structure x density x lethality)."""
    return [dict(structure=structure, density=density, lethality=lethality, **sweep.scenario)
            for structure, density, lethality in itertools.product(sweep.structures, sweep.densities, sweep.lethalities)]


def scenarios_of(sweep: Stage) -> list:
    """The sweep's :class:`Scenario` objects, in dataset order."""
    return [Scenario(**settings) for settings in _scenario_settings(sweep)]


def validate_stage(sweep: Stage) -> Stage:
    """Check every facet before any work starts (one-line ``ValueError`` otherwise)."""
    if not isinstance(sweep, Stage):
        raise HazardvalError(f"stage must be a hazardval Stage or a stage name; got {sweep!r}")
    check_scenario_keys(sweep.scenario)
    for facet in ("structures", "densities", "lethalities", "methods", "seeds"):
        values = getattr(sweep, facet)
        if len(values) == 0:
            raise HazardvalError(f"{facet} must not be empty")
        if len(set(values)) != len(values):
            raise HazardvalError(f"{facet} must not repeat values; got {list(values)}")
    for seed in sweep.seeds:
        check_int("seeds", seed, low=0)
    labels = [parse_method(m).label for m in sweep.methods]
    if len(set(labels)) != len(labels):
        raise HazardvalError(f"methods must be distinct; got {list(sweep.methods)}")
    scenarios_of(sweep)  # validates every scenario parameter
    return sweep.with_overrides(methods=labels)


def fingerprint(sweep: Stage) -> str:
    """Hash of everything that determines the sweep's numbers.

    Every scenario's canonical parameters, the methods and seeds, and the package's own
    source code: a checkpoint made by other code is refused rather than mixed in.
    """
    payload = json.dumps({
        "scenarios": [scenario.canonical_parameters() for scenario in scenarios_of(sweep)],
        "methods": [parse_method(m).label for m in sweep.methods],
        "seeds": [int(s) for s in sweep.seeds],
        "source": _source_digest(),
        "format": FORMAT_VERSION,
    }, sort_keys=True)
    return hashlib.blake2b(payload.encode(), digest_size=16).hexdigest()


def _source_digest() -> str:
    digest = hashlib.blake2b(digest_size=16)
    package = Path(__file__).resolve().parents[1]
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def chunks_of(sweep: Stage, seeds_per_chunk: int = SEEDS_PER_CHUNK):
    """Work units: ``(chunk_id, scenario_index, seed_slice)``."""
    out = []
    n_seeds = len(sweep.seeds)
    for s in range(sweep.n_scenarios):
        for start in range(0, n_seeds, seeds_per_chunk):
            stop = min(start + seeds_per_chunk, n_seeds)
            out.append((f"s{s:03d}_seeds{start:05d}-{stop:05d}", s, start, stop))
    return out


def run_chunk(scenario_kwargs: dict, methods: tuple, seeds: tuple) -> np.ndarray:
    """Metrics of every method on a block of seeds: ``(methods, seeds, METRICS)``.

    A plain top-level function of plain arguments, so local processes and dask workers
    can run it.
    """
    scenario = Scenario(**scenario_kwargs)
    worlds = [make_world(scenario, seed) for seed in seeds]
    out = np.empty((len(methods), len(seeds), len(METRICS)))
    for m, label in enumerate(methods):
        out[m] = simulate_seeds(scenario, label, seeds, worlds)
    return out


def _scenario_kwargs(sweep: Stage, index: int) -> dict:
    return _scenario_settings(sweep)[index]


class Checkpoint:
    """Finished chunks of one sweep in a folder, one ``.npy`` each, with a manifest."""

    def __init__(self, folder: Path, sweep: Stage, key: str | None = None):
        self.folder = Path(folder)
        self.key = key or fingerprint(sweep)
        self.n_methods = len(sweep.methods)
        manifest = self.folder / "manifest.json"
        if self.folder.exists():
            try:
                found = json.loads(manifest.read_text())["fingerprint"]
            except (OSError, ValueError, KeyError, TypeError):
                raise CheckpointError(f"checkpoint {self.folder} has no readable manifest; delete it or pass --fresh") from None
            if found != self.key:
                raise CheckpointError(f"checkpoint {self.folder} was made with different parameters; delete it or pass --fresh")
        else:
            self.folder.mkdir(parents=True)
            text = json.dumps({"fingerprint": self.key, "stage": asdict(sweep)}, default=str)
            atomic_write(manifest, lambda name: Path(name).write_text(text))

    def path(self, chunk_id: str) -> Path:
        return self.folder / f"{chunk_id}.npy"

    def load(self, chunk_id: str, n_seeds: int):
        path = self.path(chunk_id)
        if not path.exists():
            return None
        try:
            array = np.load(path, allow_pickle=False)
        except (OSError, ValueError, EOFError) as error:  # an empty file raises EOFError
            raise CheckpointError(f"checkpoint file {path} is damaged ({error}); delete it or pass --fresh") from None
        if array.shape != (self.n_methods, n_seeds, len(METRICS)) or array.dtype != np.float64:
            raise CheckpointError(f"checkpoint file {path} has the wrong shape {array.shape}; delete it or pass --fresh")
        return array

    def save(self, chunk_id: str, array: np.ndarray):
        def write(name):
            with open(name, "wb") as handle:
                np.save(handle, array, allow_pickle=False)
                handle.flush()
                os.fsync(handle.fileno())

        atomic_write(self.path(chunk_id), write)


def run_sweep(sweep, *, out=None, workers=None, scheduler=None, fresh=False, progress=True,
              seeds_per_chunk=SEEDS_PER_CHUNK, command=None):
    """Run a sweep and return its :class:`xarray.Dataset` (also written to ``out``).

    Parameters
    ----------
    sweep : Stage or {'stage1', 'stage2'}
        The sweep definition (see :func:`hazardval.experiments.stages.stage` for overrides).
    out : path, optional
        netCDF file to write (atomically). Checkpoints go to ``<out>.partial/``; without
        ``out`` nothing is checkpointed.
    workers : int, optional
        Local worker processes; default: all cores. 1 runs in this process.
    scheduler : str, optional
        Address of an existing dask scheduler (``tcp://host:port``); runs there instead.
    fresh : bool, default False
        Discard an existing checkpoint instead of resuming from it.
    progress : bool, default True
        Show a progress bar (runs done, runs per second, time left).
    seeds_per_chunk : int, default 10
        Seeds per work unit (and per checkpoint file).
    command : str, optional
        The command line recorded in the provenance.
    """
    sweep = validate_stage(get_stage(sweep) if isinstance(sweep, str) else sweep)
    seeds_per_chunk = check_int("seeds_per_chunk", seeds_per_chunk, low=1)
    if workers is not None:
        workers = check_int("workers", workers, low=1)
    if scheduler is not None and (not isinstance(scheduler, str) or "://" not in scheduler):
        raise HazardvalError(f"scheduler must be an address like tcp://host:port; got {scheduler!r}")
    key = fingerprint(sweep)
    checkpoint = None
    if out is not None:
        out = check_writable(out)
        folder = out.with_name(out.name + ".partial")
        if fresh and folder.exists():
            shutil.rmtree(folder)
        checkpoint = Checkpoint(folder, sweep, key)

    chunks = chunks_of(sweep, seeds_per_chunk)
    results = np.full((sweep.n_scenarios, len(sweep.methods), len(sweep.seeds), len(METRICS)), np.nan)
    todo = []
    for chunk_id, s, start, stop in chunks:
        done = checkpoint.load(chunk_id, stop - start) if checkpoint else None
        if done is None:
            todo.append((chunk_id, s, start, stop))
        else:
            results[s, :, start:stop] = done

    bar = _progress(sweep.n_runs, progress, sweep.name)
    runs_per_seed = len(sweep.methods)
    bar.update(sweep.n_runs - sum(stop - start for _, _, start, stop in todo) * runs_per_seed)

    def finish(item, array):
        chunk_id, s, start, stop = item
        results[s, :, start:stop] = array
        if checkpoint:
            checkpoint.save(chunk_id, array)
        bar.update((stop - start) * runs_per_seed)

    tasks = [(item, (_scenario_kwargs(sweep, item[1]), tuple(sweep.methods), tuple(sweep.seeds[item[2]:item[3]])))
             for item in todo]
    try:
        run_tasks(tasks, finish, workers=workers, scheduler=scheduler, tag=key)
    finally:
        bar.close()

    dataset = to_dataset(sweep, results, fingerprint=key, command=command, backend=_backend(scheduler, workers))
    if out is not None:
        write_dataset(dataset, out)
        shutil.rmtree(checkpoint.folder, ignore_errors=True)
    return dataset


def run_tasks(tasks, finish, *, workers=None, scheduler=None, tag=""):
    """Run :func:`run_chunk` on each ``(item, args)`` of ``tasks``; ``finish(item, result)`` as each ends.

    In this process (one worker, or a single task), on local worker processes, or on the
    dask scheduler at ``scheduler``. Results arrive in completion order; callers that need
    determinism store them by ``item``.
    """
    if scheduler is not None:
        _run_dask(tasks, scheduler, finish, tag=tag)
    elif workers == 1 or (workers is None and (os.cpu_count() or 1) == 1) or len(tasks) <= 1:
        for item, args in tasks:
            finish(item, run_chunk(*args))
    else:
        _run_local(tasks, workers or os.cpu_count(), finish)


def _backend(scheduler, workers):
    if scheduler:
        return f"dask {scheduler}"
    return f"local, {workers or os.cpu_count()} worker(s)"


def _progress(total, enabled, name):
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc=name, disable=not enabled, smoothing=0.1, dynamic_ncols=True)


def _warm_up():
    # Compile (or load from the cache) every kernel once before forking workers.
    tiny = Scenario(grid_size=5, deployments=1, horizon=1, density=0.0)
    for label in ("shannon", "behavioral(alpha=0.5,eta=1)", "risk_penalized(eta=1)", "chance_constrained(delta=0.5)"):
        simulate_seeds(tiny, label, [0])


def _run_local(tasks, workers, finish):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    _warm_up()
    context = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {pool.submit(run_chunk, *args): item for item, args in tasks}
        try:
            for future in as_completed(futures):
                finish(futures[future], future.result())
        except BaseException:
            for future in futures:
                future.cancel()
            raise


def _run_dask(tasks, scheduler, finish, tag=""):
    from distributed import Client, as_completed

    # Not the default client: the process-wide dask config is left alone (concurrent
    # sweeps in threads would otherwise leave it pointing at a closed client).
    with Client(scheduler, timeout="30s", set_as_default=False) as client:
        futures = {}
        for item, args in tasks:
            # Keys are global on the scheduler: the sweep's fingerprint keeps two sweeps of
            # this process (e.g. in threads) from sharing the results of same-named chunks.
            key = f"hazardval-{tag}-{item[0]}-{os.getpid()}"
            futures[client.submit(run_chunk, *args, key=key, pure=False, retries=3)] = item
        for future in as_completed(list(futures), loop=client.loop):
            finish(futures[future], future.result())


def run_stage(name, *, data_dir="data", seeds=None, structures=None, densities=None, lethalities=None,
              methods=None, scenario=None, profile="spec", workers=None, scheduler=None, fresh=False, progress=False,
              command=None):
    """Run the stage ``name`` under ``profile`` with optional overrides into ``<data_dir>/<name>.nc``.

    ``None`` (or an empty ``scenario``) keeps the stage's own value; this is the call
    the sweep notebooks make with their parameters.

    Returns
    -------
    xarray.Dataset
    """
    facets = {"seeds": seeds, "structures": structures, "densities": densities,
              "lethalities": lethalities, "methods": methods}
    overrides = {key: value for key, value in facets.items() if value is not None}
    if scenario:
        overrides["scenario"] = dict(scenario)
    sweep = get_stage(name, profile=profile, **overrides)
    folder = Path(data_dir)
    folder.mkdir(parents=True, exist_ok=True)
    return run_sweep(sweep, out=folder / f"{name}.nc", workers=workers, scheduler=scheduler, fresh=fresh,
                     progress=progress, command=command or f"hazardval.experiments.run_stage({name!r}, profile={profile!r}, **{overrides!r})")
