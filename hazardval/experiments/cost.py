"""What a sweep will cost, estimated before any work, and the limits it must stay within.

Settings that pass every parameter check can still not finish (horizon 9 with 8 neighbours:
twelve million path sets; ``grid_size=30000``, ``deployments=1e9``, ``n_clusters=1e9``,
``--seeds 1e10``). :func:`estimate` counts, from the settings alone, runs, deployments,
clusters, path sets, peak memory and compute time (rough upper constants measured on the
2-core development machine); :func:`check` refuses what exceeds :class:`Limits` in one
line with the numbers and the limit to raise. :func:`check_grid` runs before any per-cell
array exists, :func:`check_maps` in every :class:`~hazardval.model.scenario.Scenario`, and
:func:`check_world_weights` refuses structure settings whose hazard weights degenerate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.execution import METRICS
from ..model.limits import (  # noqa: F401 - the limits, shared with the model layer, are re-exported here
    BYTES_PER_SCENARIO_MAP_CELL,
    BYTES_PER_TEMPLATE_SET_BUILD,
    SECONDS_PER_TEMPLATE_SET,
    TEMPLATE_SETS,
    LimitError,
    Limits,
    check_cells,
    check_maps,
    clusters_message,
    format_bytes,
    parse_limits,
    parse_size,
    refuse_above,
    sets_message,
    template_sets,
)

# Rough costs (seconds, bytes), measured on the development machine, rounded up.
SECONDS_PER_SET_EVALUATION = 12e-9  # one set scored at one decision
SECONDS_PER_DEPLOYMENT = 0.5e-6  # planning and execution overhead of a deployment
SECONDS_PER_RUN_CELL = 40e-9  # per cell and run: belief set-up and final entropy
SECONDS_PER_WORLD_CELL = 200e-9  # per cell and world: weights and the weighted draw
SECONDS_PER_CLUSTER = 5e-6  # per cluster and world (clustered structure) ...
SECONDS_PER_CLUSTER_CELL = 25e-9  # ... plus this per cell
BYTES_PER_TEMPLATE_SET = 56 + 24  # the kept template, and the planner's per-set arrays
BYTES_PER_GRID_CELL = 200  # per process: world, belief, gains and planner arrays of one run
BYTES_PER_WORLD_CELL = 17  # a drawn world kept for all objectives of a chunk
BYTES_PER_SCENARIO_CELL = 16  # the scenario's lethality and prior maps
BYTES_PER_RESULT = 3 * 8  # a metric of a run: the results array, the dataset, the netCDF bytes
PROCESS_BYTES = 200 * 2**20  # a Python process with numba, xarray and the compiled kernels
WORKER_BYTES = 120 * 2**20  # a forked worker process
#: The bootstrap of the intervals (:func:`hazardval.analysis.aggregate`, the table a sweep prints
#: and ``hazardval table``): its resample counts are built whole up to this many bytes (the
#: intervals of earlier versions, bit for bit), otherwise its seed draws are streamed in blocks
#: of BOOTSTRAP_BLOCK_BYTES (which do not change the result).
BOOTSTRAP_WHOLE_BYTES = 32 * 2**20
BOOTSTRAP_BLOCK_BYTES = 8 * 2**20
BOOTSTRAP_RESAMPLES = 2000  # the printed table's

#: Headroom kept below the limits for the largest accepted weight, ``distance ** gradient_power``:
#: the weighted draw divides ``log(u)`` by the weights and must stay in normal floats.
MAX_WORLD_WEIGHT = 1e200


@dataclass(frozen=True)
class Estimate:
    """The estimated cost of a sweep (see :func:`estimate`)."""

    runs: int
    scenarios: int
    objectives: int
    seeds: int
    deployments: int  # of all runs
    clusters: int  # the most Gaussian blobs of a world
    sets: int  # the largest template of the sweep
    horizon: int
    connectivity: int
    memory: dict  # part -> bytes
    core_seconds: dict  # part -> seconds

    @property
    def peak_memory(self) -> int:
        return int(sum(self.memory.values()))

    @property
    def core_hours(self) -> float:
        return sum(self.core_seconds.values()) / 3600.0

    def summary(self) -> str:
        """One line: the numbers the limits are checked against."""
        return (f"cost estimate: {self.runs:,} runs ({self.scenarios} scenario(s) x {self.objectives} objectives x "
                f"{self.seeds:,} seeds; {self.deployments:,} deployments), {self.sets:,} path sets per decision (horizon {self.horizon}, "
                f"connectivity {self.connectivity}), peak memory ~{format_bytes(self.peak_memory)}, "
                f"~{_hours(self.core_hours)} of compute")


def _hours(hours: float) -> str:
    seconds = hours * 3600
    if seconds < 120:
        return f"{seconds:.1f} core-seconds"
    if hours < 2:
        return f"{seconds / 60:.1f} core-minutes"
    return f"{hours:,.1f} core-hours"


def estimate(scenarios, n_objectives: int, n_seeds: int, *, processes: int = 1, seeds_per_chunk: int = 10) -> Estimate:
    """The cost of running ``n_objectives`` objectives on ``n_seeds`` seeds of each scenario.

    Parameters
    ----------
    scenarios : sequence of Scenario
        Validated scenarios (their maps exist: see :func:`check_grid` for the grid alone).
    n_objectives, n_seeds : int
    processes : int, default 1
        Processes computing at once on this machine (local workers; 1 for a dask worker).
    seeds_per_chunk : int, default 10
        Seeds per work unit: their worlds are kept for every method of the chunk.

    Returns
    -------
    Estimate
    """
    n_scenarios = len(scenarios)
    runs = n_scenarios * n_objectives * n_seeds
    templates = {(s.horizon, s.connectivity) for s in scenarios}
    sets = {key: template_sets(*key) for key in templates}
    widest = max(sets, key=sets.get)
    cells = max(s.n_cells for s in scenarios)
    # A run without a trace keeps one row of trace buffers and one belief.
    worst_run = max(s.n_cells * 8 + s.horizon * 64 for s in scenarios)
    per_process = (sets[widest] * BYTES_PER_TEMPLATE_SET + cells * BYTES_PER_GRID_CELL
                   + min(seeds_per_chunk, n_seeds) * cells * BYTES_PER_WORLD_CELL + worst_run)
    memory = {
        "processes": PROCESS_BYTES + max(processes - 1, 0) * WORKER_BYTES,
        "results": runs * len(METRICS) * BYTES_PER_RESULT,
        "scenario maps": n_scenarios * cells * BYTES_PER_SCENARIO_CELL,
        "path template build": sets[widest] * BYTES_PER_TEMPLATE_SET_BUILD,
        "per-run arrays": processes * per_process,
        "analysis": analysis_memory(n_scenarios, n_objectives, n_seeds),
    }
    seconds = {"path template build": sum(n * SECONDS_PER_TEMPLATE_SET for n in sets.values()), "worlds": 0.0,
               "runs": 0.0}
    for s in scenarios:
        n_sets = sets[(s.horizon, s.connectivity)]
        world = s.n_cells * SECONDS_PER_WORLD_CELL
        if s.structure == "clustered":
            world += s.n_clusters * (SECONDS_PER_CLUSTER + s.n_cells * SECONDS_PER_CLUSTER_CELL)
        seconds["worlds"] += n_seeds * world
        per_run = s.n_cells * SECONDS_PER_RUN_CELL + s.deployments * (
            n_sets * SECONDS_PER_SET_EVALUATION + SECONDS_PER_DEPLOYMENT)
        seconds["runs"] += n_objectives * n_seeds * per_run
    deployments = sum(s.deployments for s in scenarios) * n_objectives * n_seeds
    clusters = max(s.n_clusters if s.structure == "clustered" else 0 for s in scenarios)
    return Estimate(runs=runs, scenarios=n_scenarios, objectives=n_objectives, seeds=n_seeds, deployments=deployments,
                    clusters=clusters, sets=sets[widest],
                    horizon=widest[0], connectivity=widest[1], memory=memory, core_seconds=seconds)


def analysis_memory(n_scenarios: int, n_objectives: int, n_seeds: int, n_boot: int = BOOTSTRAP_RESAMPLES) -> int:
    """Peak bytes of the bootstrap intervals of the aggregate table of a sweep of this shape.

    The whole count matrix and its temporaries (about four copies) while it is at most
    :data:`BOOTSTRAP_WHOLE_BYTES`; beyond, two blocks of draws: bounded whatever the seeds.
    The runs' values of every objective and metric (at most every metric) are copied twice.
    """
    runs, columns = n_scenarios * n_seeds, n_objectives * len(METRICS)
    counts = n_boot * runs * 8
    resampling = 4 * counts if counts <= BOOTSTRAP_WHOLE_BYTES else 2 * BOOTSTRAP_BLOCK_BYTES
    return resampling + 2 * (runs + n_boot) * columns * 8


def table_memory(n_scenarios: int, n_objectives: int, n_seeds: int) -> int:
    """Estimated peak bytes of ``hazardval table`` on a sweep dataset of this shape: the process,
    the dataset read and checked, and the bootstrap (:func:`analysis_memory`)."""
    runs = n_scenarios * n_objectives * n_seeds
    return PROCESS_BYTES + runs * len(METRICS) * BYTES_PER_RESULT + analysis_memory(n_scenarios, n_objectives, n_seeds)


def check(cost: Estimate, limits=None) -> Estimate:
    """Refuse ``cost`` when it exceeds ``limits``: one line with the numbers and the limit to raise.

    Parameters
    ----------
    cost : Estimate
    limits : Limits, dict or list of "name=value", optional

    Raises
    ------
    LimitError
    """
    limits = parse_limits(limits)
    memory, compute = max(cost.memory, key=cost.memory.get), max(cost.core_seconds, key=cost.core_seconds.get)
    checks = [  # (limit, needed, message, what to change)
        ("sets", cost.sets, sets_message(cost.sets, cost.horizon, cost.connectivity), "lower horizon or connectivity"),
        ("clusters", cost.clusters, clusters_message(cost.clusters), "use fewer clusters"),
        ("runs", cost.runs, f"the sweep has {cost.runs:,} runs ({cost.scenarios} scenario(s) x {cost.objectives} "
         f"objectives x {cost.seeds:,} seeds)", "use fewer seeds or objectives"),
        ("deployments", cost.deployments, f"the sweep has {cost.deployments:,} deployments ({cost.runs:,} runs)",
         "use fewer deployments, seeds or objectives"),
        ("memory", cost.peak_memory, f"the sweep needs ~{format_bytes(cost.peak_memory)} of memory ({memory}: "
         f"{format_bytes(cost.memory[memory])})", "use smaller settings"),
        ("core_hours", cost.core_hours, f"the sweep needs ~{_hours(cost.core_hours)} of compute ({compute}: "
         f"{_hours(cost.core_seconds[compute] / 3600)}; {cost.runs:,} runs, {cost.sets:,} path sets per decision)",
         "use smaller settings"),
    ]
    for name, needed, message, change in checks:
        refuse_above(limits, name, needed, message, change)
    return cost


def check_grid(grid_size, n_scenarios: int = 1, limits=None) -> int:
    """Refuse a grid whose per-cell arrays alone exceed the memory limit.

    Runs before any :class:`~hazardval.model.scenario.Scenario` is made (a scenario
    allocates its lethality and prior maps at once).

    Raises
    ------
    LimitError
    """
    per_cell = BYTES_PER_GRID_CELL + n_scenarios * BYTES_PER_SCENARIO_CELL
    return check_cells(grid_size, limits, per_cell, "of per-cell arrays", base=PROCESS_BYTES)


def _power_of_ten(exponent: float) -> str:
    """``10 ** exponent`` written shortly: ``1e175``, or ``10^1.15e+308`` for a huge exponent."""
    return f"1e{exponent:.0f}" if exponent < 1e6 else f"10^{exponent:.3g}"


def check_world_weights(scenario) -> None:
    """Refuse structure settings whose hazard weight map degenerates.

    * ``gradient``: the largest weight ``distance ** gradient_power`` must stay below
      :data:`MAX_WORLD_WEIGHT` (beyond, it overflows and the weighted draw puts every
      hazard in row 0).
    * ``frontier``: some admissible cell must weigh more than the floor that keeps every
      cell drawable (otherwise the band is empty and the hazards are uniform).

    Raises
    ------
    InputError
    """
    from ..model.world import manhattan_distance, structure_weights

    if scenario.structure == "gradient":
        farthest = float(manhattan_distance(scenario.grid_size, scenario.base).max())
        largest = math.log10(farthest) * scenario.gradient_power
        if largest > math.log10(MAX_WORLD_WEIGHT):
            bound = math.log10(MAX_WORLD_WEIGHT) / math.log10(farthest)
            raise InputError(
                f"gradient_power must be at most {math.floor(bound * 10) / 10:g} on this {scenario.grid_size}x"
                f"{scenario.grid_size} grid (the largest weight distance ** gradient_power would be {_power_of_ten(largest)}, "
                f"which degenerates the hazard draw: every hazard would land in row 0); got {scenario.gradient_power:g}")
    elif scenario.structure == "frontier":
        weights = structure_weights(scenario, 0)  # does not depend on the seed
        admissible = weights[weights > 0]
        if admissible.size and np.all(admissible == admissible[0]):
            raise InputError(
                f"frontier_width must let the band reach some cell: with frontier_width={scenario.frontier_width:g} "
                f"around radius {scenario.effective_frontier_radius:g} every admissible cell gets the same weight, so "
                "the hazards would be uniform; use a wider band or an integer frontier_radius")
