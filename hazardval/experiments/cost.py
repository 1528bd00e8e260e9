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
import os
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..model.execution import METRICS
from ..model.validation import check_int, parse_number

#: Distinct entered-cell sets of the planner's path template per horizon 1, 2, ...,
#: measured with ``hazardval.model.planner.path_template(h, c).n_sets`` (stays allowed,
#: revisits allowed; without stays or self-avoiding there are at most as many).
TEMPLATE_SETS = {
    4: (5, 17, 55, 187, 583, 1885, 5880, 18529, 57423, 178863, 550679, 1702097),
    8: (9, 53, 321, 1926, 11214, 64856, 371495, 2113927, 11965435),
}

# Rough costs (seconds, bytes), measured on the development machine, rounded up.
SECONDS_PER_SET_EVALUATION = 12e-9  # one set scored at one decision
SECONDS_PER_DEPLOYMENT = 0.5e-6  # planning and execution overhead of a deployment
SECONDS_PER_RUN_CELL = 40e-9  # per cell and run: belief set-up and final entropy
SECONDS_PER_WORLD_CELL = 200e-9  # per cell and world: weights and the weighted draw
SECONDS_PER_CLUSTER = 5e-6  # per cluster and world (clustered structure) ...
SECONDS_PER_CLUSTER_CELL = 25e-9  # ... plus this per cell
SECONDS_PER_TEMPLATE_SET = 3e-6  # building the template, per set
BYTES_PER_TEMPLATE_SET_BUILD = 320  # peak while building it (hash maps of states and sets)
BYTES_PER_TEMPLATE_SET = 56 + 24  # the kept template, and the planner's per-set arrays
BYTES_PER_GRID_CELL = 200  # per process: world, belief, gains and planner arrays of one run
BYTES_PER_WORLD_CELL = 17  # a drawn world kept for all objectives of a chunk
BYTES_PER_SCENARIO_CELL = 16  # the scenario's lethality and prior maps
BYTES_PER_RESULT = 3 * 8  # a metric of a run: the results array, the dataset, the netCDF bytes
PROCESS_BYTES = 200 * 2**20  # a Python process with numba, xarray and the compiled kernels
WORKER_BYTES = 120 * 2**20  # a forked worker process

#: Headroom kept below the limits for the largest accepted weight, ``distance ** gradient_power``:
#: the weighted draw divides ``log(u)`` by the weights and must stay in normal floats.
MAX_WORLD_WEIGHT = 1e200


def _physical_memory() -> int:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8 * 2**30


@dataclass(frozen=True)
class Limits:
    """What a sweep may use; each can be raised (``--limit NAME=VALUE`` on the command line).

    Attributes
    ----------
    sets : int
        Distinct path sets of the planner's template (default 5,000,000).
    memory : int
        Estimated peak memory in bytes (default: half of this machine's memory).
    runs : int
        Runs of the sweep (default 10,000,000).
    deployments : int
        Deployments of all runs together (default 100,000,000; Stage 2 has 1,440,000).
    clusters : int
        Gaussian blobs of a clustered world, ``n_clusters`` (default 10,000).
    core_hours : float
        Estimated compute time in core-hours (default 24).
    """

    sets: int = 5_000_000
    memory: int = field(default_factory=lambda: _physical_memory() // 2)
    runs: int = 10_000_000
    deployments: int = 100_000_000
    clusters: int = 10_000
    core_hours: float = 24.0

    NAMES = ("sets", "memory", "runs", "deployments", "clusters", "core_hours")


class LimitError(InputError):
    """A cost above a limit; the remedy is data (:attr:`limit`, :attr:`needed`), said for Python in
    ``remedy`` and for the command line in :attr:`cli_remedy`."""

    def __init__(self, message, *, limit: str, needed: str):
        super().__init__(message, remedy=f"or raise the limit with limits={{'{limit}': '{needed}'}}")
        self.limit, self.needed = limit, needed
        self.cli_remedy = f"or raise the limit with --limit {limit}={needed}"


def parse_size(text) -> int:
    """Bytes from ``"16GiB"``, ``"512MB"``, ``"2G"`` or a number (:func:`dask.utils.parse_bytes`, the number
    written plainly: ``1_0GB`` is refused), at least one byte."""
    from dask.utils import parse_bytes

    try:
        parse_number("memory limit", re.match(r"\s*[-+0-9._]*(?:[eE][-+]?[0-9]+)?", str(text)).group())
        value = parse_bytes(text) if isinstance(text, str) else float(text)
    except (ValueError, TypeError):
        raise InputError(f"memory limit must be a size such as 16GiB, 512MB or a number of bytes; got {text!r}") from None
    if not value >= 1 or not math.isfinite(value):
        raise InputError(f"memory limit must be a positive size of at least one byte; got {text!r}")
    return int(value)


def parse_limits(given=None) -> Limits:
    """:class:`Limits` from ``{name: value}`` or ``["name=value", ...]`` (None: the defaults)."""
    if given is None or isinstance(given, Limits):
        return given or Limits()
    if not isinstance(given, dict):
        pairs = {}
        for item in given:
            name, sep, value = str(item).partition("=")
            if not sep:
                raise InputError(f"limit must be NAME=VALUE with NAME among ({', '.join(Limits.NAMES)}); got {item!r}")
            pairs[name.strip()] = value.strip()
        given = pairs
    unknown = sorted(set(given) - set(Limits.NAMES))
    if unknown:
        raise InputError(f"limits must be among ({', '.join(Limits.NAMES)}); got {', '.join(unknown)}")
    values = {}
    for name, text in given.items():
        if name == "memory":
            values[name] = parse_size(text)
            continue
        integer = name != "core_hours"
        values[name] = parse_number(f"{name} limit", text, integer=integer)
        if not math.isfinite(values[name]) or values[name] <= 0:
            raise InputError(f"{name} limit must be a positive {'integer' if integer else 'number'}; got {text!r}")
    return Limits(**values)


def template_sets(horizon: int, connectivity: int) -> int:
    """Distinct path sets of the template of ``(horizon, connectivity)``.

    Measured up to the horizons of :data:`TEMPLATE_SETS`; beyond, extrapolated with the
    last measured growth factor (which falls slowly with the horizon, so this errs high).
    """
    known = TEMPLATE_SETS[connectivity]
    if horizon <= len(known):
        return known[horizon - 1]
    growth = known[-1] / known[-2]
    return int(round(known[-1] * growth ** (horizon - len(known))))


def format_bytes(n: float) -> str:
    """``n`` bytes as ``"3.60 GiB"`` (:func:`dask.utils.format_bytes`)."""
    from dask.utils import format_bytes as dask_format

    return dask_format(int(n))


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
    shape = f"horizon {cost.horizon}, connectivity {cost.connectivity}"
    memory, compute = max(cost.memory, key=cost.memory.get), max(cost.core_seconds, key=cost.core_seconds.get)
    checks = [  # (limit, needed, message, what to change)
        ("sets", cost.sets, f"the path template of {shape} has ~{cost.sets:,} sets (about "
         f"{cost.sets * SECONDS_PER_TEMPLATE_SET:,.0f} s and {format_bytes(cost.sets * BYTES_PER_TEMPLATE_SET_BUILD)} "
         "to build)", "lower horizon or connectivity"),
        ("clusters", cost.clusters, f"n_clusters={cost.clusters:,} Gaussian blobs per world (each a pass over every "
         "cell of every world)", "use fewer clusters"),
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
        limit = getattr(limits, name)
        if needed > limit:
            shown = format_bytes(limit) if name == "memory" else f"{limit:,}" if name != "core_hours" else f"{limit:g}"
            raise LimitError(f"{message}, more than the limit {name}={shown}; {change}", limit=name,
                             needed=f"{math.ceil(needed / 2**30)}GiB" if name == "memory" else _round_up(needed))
    return cost


def _round_up(value: float) -> str:
    """A round number above ``value`` (two significant digits)."""
    if value <= 0:
        return "1"
    if value < 10 and not float(value).is_integer():
        return f"{math.ceil(value * 10) / 10:g}"
    step = 10 ** max(int(math.floor(math.log10(value))) - 1, 0)
    return f"{math.ceil(value / step) * step}"


def check_grid(grid_size, n_scenarios: int = 1, limits=None) -> int:
    """Refuse a grid whose per-cell arrays alone exceed the memory limit.

    Runs before any :class:`~hazardval.model.scenario.Scenario` is made (a scenario
    allocates its lethality and prior maps at once).

    Raises
    ------
    LimitError
    """
    per_cell = BYTES_PER_GRID_CELL + n_scenarios * BYTES_PER_SCENARIO_CELL
    return _check_cells(grid_size, limits, per_cell, "of per-cell arrays", base=PROCESS_BYTES)


#: Bytes per cell a :class:`~hazardval.model.scenario.Scenario` allocates: its lethality and
#: prior maps, and their temporaries while it checks them.
BYTES_PER_SCENARIO_MAP_CELL = 3 * 8


def check_maps(grid_size, limits=None) -> int:
    """Refuse, before it allocates them, a scenario whose per-cell maps exceed the memory limit
    (:class:`LimitError`; its remedy names the scenario's ``limits=`` keyword)."""
    return _check_cells(grid_size, limits, BYTES_PER_SCENARIO_MAP_CELL, "for the scenario's per-cell maps",
                        more=" and far more to run it")


def _check_cells(grid_size, limits, per_cell, what, *, base=0, more=""):
    n = check_int("grid_size", grid_size, low=3)
    need, memory = base + n * n * per_cell, parse_limits(limits).memory
    if need > memory:
        raise LimitError(f"grid_size={n} needs ~{format_bytes(need)} {what} ({n * n:,} cells){more}, more than the "
                         f"limit memory={format_bytes(memory)}; use a smaller grid", limit="memory",
                         needed=f"{math.ceil(need / 2**30)}GiB")
    return n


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
                f"{scenario.grid_size} grid (the largest weight distance ** gradient_power would be 1e{largest:.0f}, "
                f"which degenerates the hazard draw: every hazard would land in row 0); got {scenario.gradient_power:g}")
    elif scenario.structure == "frontier":
        weights = structure_weights(scenario, 0)  # does not depend on the seed
        admissible = weights[weights > 0]
        if admissible.size and np.all(admissible == admissible[0]):
            raise InputError(
                f"frontier_width must let the band reach some cell: with frontier_width={scenario.frontier_width:g} "
                f"around radius {scenario.effective_frontier_radius:g} every admissible cell gets the same weight, so "
                "the hazards would be uniform; use a wider band or an integer frontier_radius")
