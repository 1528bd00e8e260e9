"""Benchmark: the numba kernels against the straightforward NumPy implementation.

Run ``python -m hazardval.bench`` (or ``hazardval bench``). Everything is measured in
one process after compilation; figures are printed, never asserted. ``hazardval bench
--memory`` prints the estimated peak memory of a sweep and of ``table`` beside the measured
one (:func:`memory_benchmark`).
"""

from __future__ import annotations

import statistics
import time
import timeit

import numpy as np

from numba import njit, types

from . import reference
from .experiments.stages import STAGE1_OBJECTIVES
from .model.execution import simulate_seeds
from .model.objectives import SCORE_TYPE, parse_objective
from .model.planner import (
    PATH_SETS_TYPE,
    SCRATCH_TYPE,
    BOUND_OBJECTIVE_TYPE,
    choose_set,
    path_template,
    plan,
    plan_scratch,
    bind_objective,
)
from .model.scenario import Scenario
from .model.world import make_world


@njit(types.int64(PATH_SETS_TYPE, types.float64[:, ::1], types.float64[:, ::1], types.int64, types.int64, SCORE_TYPE,
                  BOUND_OBJECTIVE_TYPE, SCRATCH_TYPE), cache=True)
def _plan_batch(sets, gains, survival, n, start, score, valued, scratch):
    # Decisions inside compiled code, so the figure excludes Python call overhead.
    total = 0
    for d in range(gains.shape[0]):
        total += choose_set(sets, gains[d], survival[d], n, start, False, score, valued, scratch)
    return total


def _per_call(fn, repeat):
    fn()  # compile / warm up
    return timeit.timeit(fn, number=repeat) / repeat


def run_benchmark(seeds=20, reference_seeds=2, planner_decisions=50, out=print):
    """Print ms per run and per decision, and the ratios against NumPy."""
    scenario = Scenario()
    seed_list = list(range(seeds))
    worlds = [make_world(scenario, s) for s in seed_list]
    out(f"hazardval benchmark: {scenario.grid_size}x{scenario.grid_size}, H={scenario.horizon}, "
        f"{scenario.deployments} deployments per run, one core")
    out(f"{'method':34s} {'numba ms/run':>13s} {'numpy ms/run':>13s} {'ratio':>8s}")
    families = ["shannon", "behavioral(alpha=0.8,eta=2)", "behavioral(alpha=0.5,eta=0)",
                "risk_penalized(eta=2)", "chance_constrained(delta=0.35)"]
    paths = reference.Paths(scenario.horizon, scenario.connectivity)
    for label in families:
        fast = _per_call(lambda: simulate_seeds(scenario, label, seed_list, worlds), 3) / seeds * 1e3
        chosen = parse_objective(label)
        slow = _per_call(lambda: [reference.simulate(scenario, chosen, s, paths) for s in range(reference_seeds)], 1)
        slow = slow / reference_seeds * 1e3
        out(f"{label:34s} {fast:13.3f} {slow:13.2f} {slow / fast:7.0f}x")
    per_method = []
    for label in STAGE1_OBJECTIVES:
        simulate_seeds(scenario, label, seed_list[:1], worlds[:1])
        start = time.perf_counter()
        simulate_seeds(scenario, label, seed_list, worlds)
        per_method.append((time.perf_counter() - start) / seeds * 1e3)
    median = statistics.median(per_method)
    out(f"median over the {len(STAGE1_OBJECTIVES)} Stage 1 methods: {median:.3f} ms/run "
        f"(max {max(per_method):.3f}); Stage 1 at paper scale = {median * 13600 / 1e3:.1f} s on one core")

    out("planner, one decision from the centre of a random belief:")
    rng = np.random.default_rng(0)
    n = scenario.grid_size
    beliefs = [rng.uniform(0, 1, (n, n)) for _ in range(planner_decisions)]
    for horizon, connectivity in ((5, 4), (8, 4), (5, 8)):
        start = time.perf_counter()
        template = path_template(horizon, connectivity)
        build = (time.perf_counter() - start) * 1e3
        for label in ("shannon", "behavioral(alpha=0.8,eta=2)"):
            chosen = parse_objective(label)
            valued, scratch = bind_objective(chosen), plan_scratch(template)
            gains = np.array([reference.gains(b.ravel(), 0.9, 0.05, *chosen.gain_kind) for b in beliefs])
            survival = np.array([1 - 0.7 * b.ravel() for b in beliefs])

            def decide():
                _plan_batch(template.sets, gains, survival, n, (n // 2) * n + n // 2, chosen.definition.score, valued, scratch)

            fast = _per_call(decide, 3) / planner_decisions * 1e3
            line = (f"  H={horizon} {connectivity}-conn {label:30s} {template.n_sets:7d} sets "
                    f"(template {build:6.1f} ms): {fast:7.3f} ms/decision")
            if (1 + connectivity) ** horizon <= 400_000:
                ref_paths = reference.Paths(horizon, connectivity)
                slow = _per_call(lambda: ref_paths.choose(n * n // 2, n, gains[0], survival[0], chosen), 1) * 1e3
                line += f", numpy {slow:8.2f} ms ({slow / fast:.0f}x)"
            out(line)
    # The public entry (validation + gains + decoding) for reference.
    entry = _per_call(lambda: plan(beliefs[0], 0.7, (n // 2, n // 2), "behavioral(alpha=0.8,eta=2)"), 20) * 1e3
    out(f"public plan() call incl. validation, H=5: {entry:.3f} ms")
    return {"median_ms_per_run": median}


def sweep_benchmark(repeats=3, out=print):
    """Print wall times of the full sweeps: local workers, and 1 vs 2 loopback dask workers."""
    import os

    from distributed import LocalCluster

    from .experiments.sweep import run_sweep
    from .experiments.stages import stage

    for workers in (1, 2):
        run_sweep(stage("stage1", seeds=1), workers=workers, progress=False)  # warm-up
        for name in ("stage1", "stage2"):
            start = time.perf_counter()
            run_sweep(name, workers=workers, progress=False)
            out(f"{name}, {workers} local worker(s): {time.perf_counter() - start:6.2f} s "
                f"({stage(name).n_runs} runs)")
    best = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None) as cluster:
            address = cluster.scheduler_address
            # Warm-up: every worker imports hazardval and loads the compiled kernels.
            run_sweep(stage("stage2", seeds=2 * workers, densities=[0.1], lethalities=[0.7]),
                      scheduler=address, progress=False, seeds_per_chunk=1)
            times = []
            for _ in range(repeats):
                start = time.perf_counter()
                run_sweep("stage2", scheduler=address, progress=False)
                times.append(time.perf_counter() - start)
            best[workers] = min(times)
            out(f"stage2 on {workers} loopback dask worker(s): " + ", ".join(f"{t:.2f}" for t in times)
                + f" s (load {os.getloadavg()[0]:.1f})")
    out(f"dask speed-up of 2 workers over 1 (best of {repeats}): {best[1] / best[2]:.2f}x")


def _peak_rss(args, cwd) -> int:
    """Bytes of the largest resident set of ``python -m hazardval.cli ARGS`` (``/usr/bin/time -v``)."""
    import os
    import re
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    done = subprocess.run(["/usr/bin/time", "-v", sys.executable, "-m", "hazardval.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, check=True)
    return int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", done.stderr).group(1)) * 1024


def memory_benchmark(seed_counts=(1, 2000, 40000), out=print):
    """Print, for Stage 1 with one objective on one worker, the estimated peak memory beside the
    measured one (maxrss of a subprocess) of ``hazardval sweep`` and of ``hazardval table`` on its dataset."""
    import tempfile

    from .experiments.cost import format_bytes, table_memory
    from .experiments.stages import stage
    from .experiments.sweep import estimate_cost

    out(f"{'seeds':>7s} {'sweep estimate':>15s} {'measured':>10s} {'ratio':>6s} {'table estimate':>15s} "
        f"{'measured':>10s} {'ratio':>6s}")
    with tempfile.TemporaryDirectory(prefix="hazardval-memory-") as folder:
        _peak_rss(["sweep", "stage1", "--seeds", "1", "--workers", "1", "--objective", "shannon", "--no-progress",
                   "--out", "warm.nc"], folder)  # the kernels compiled or loaded: not measured
        for seeds in seed_counts:
            sweep = stage("stage1", seeds=seeds, objectives=["shannon"])
            estimated = estimate_cost(sweep, workers=1).peak_memory
            name = f"stage1-{seeds}.nc"
            measured = _peak_rss(["sweep", "stage1", "--seeds", str(seeds), "--workers", "1", "--objective", "shannon",
                                  "--no-progress", "--out", name], folder)
            table = table_memory(sweep.n_scenarios, 1, seeds)
            read = _peak_rss(["table", name], folder)
            out(f"{seeds:7,d} {format_bytes(estimated):>15s} {format_bytes(measured):>10s} {measured / estimated:6.2f} "
                f"{format_bytes(table):>15s} {format_bytes(read):>10s} {read / table:6.2f}")


def main():
    run_benchmark()


if __name__ == "__main__":
    main()
