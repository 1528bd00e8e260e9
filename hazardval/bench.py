"""Benchmark: the numba kernels against the straightforward NumPy implementation.

Run ``python -m hazardval.bench`` (or ``hazardval bench``). Everything is measured in
one process after compilation; figures are printed, never asserted.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from . import reference
from .execution import simulate_seeds
from .objectives import parse_method
from .planner import _plan, path_template, penalty_table, plan
from .scenario import Scenario
from .stages import STAGE1_METHODS
from .world import make_world


def _per_call(fn, repeat):
    fn()  # compile / warm up
    start = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - start) / repeat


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
        chosen = parse_method(label)
        slow = _per_call(lambda: [reference.simulate(scenario, chosen, s, paths) for s in range(reference_seeds)], 1)
        slow = slow / reference_seeds * 1e3
        out(f"{label:34s} {fast:13.3f} {slow:13.2f} {slow / fast:7.0f}x")
    per_method = []
    for label in STAGE1_METHODS:
        simulate_seeds(scenario, label, seed_list[:1], worlds[:1])
        start = time.perf_counter()
        simulate_seeds(scenario, label, seed_list, worlds)
        per_method.append((time.perf_counter() - start) / seeds * 1e3)
    median = statistics.median(per_method)
    out(f"median over the {len(STAGE1_METHODS)} Stage 1 methods: {median:.3f} ms/run "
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
            chosen = parse_method(label)
            penalty = penalty_table(chosen)
            info, alive, value = (np.empty(template.n_sets) for _ in range(3))
            gains = [reference.gains(b.ravel(), 0.9, 0.05, *chosen.gain_kind) for b in beliefs]
            survival = [1 - 0.7 * b.ravel() for b in beliefs]

            def decide():
                for g, s in zip(gains, survival):
                    _plan(g, s, n, n // 2, n // 2, template.parent, template.offset, template.rank,
                          chosen.spec.score, chosen.param_array, penalty, info, alive, value)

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


def main():
    run_benchmark()


if __name__ == "__main__":
    main()
