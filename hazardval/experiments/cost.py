"""What a sweep will cost, estimated before any work, and the limits it must stay within.

Some settings pass every parameter check and still cannot finish: an 8-neighbour planner
with horizon 9 has about twelve million distinct path sets (3.5 GB to build them), with
horizon 12 billions; ``grid_size=30000`` needs hundreds of GB of per-cell arrays,
``deployments=1e9`` or ``n_clusters=1e9`` run for centuries, ``--seeds 10000000`` fills
memory with results.
:func:`estimate` computes, from the settings alone, the number of runs, the path-template
sets per decision, the peak memory and the compute time; :func:`check` compares them
with :class:`Limits` and refuses with one line that prints the numbers and says how to
raise the limit. :func:`check_grid` runs first, before any per-cell array exists.

The constants are rough upper estimates measured on the 2-core development machine
(numba kernels warm); they are meant to tell seconds from days, not to time a run.

:func:`check_world_weights` refuses structure settings whose hazard weights degenerate
(``gradient_power=1e6`` overflows ``distance ** gradient_power`` and would put every
hazard in row 0; a frontier band too narrow to reach any cell makes the draw uniform).
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..model.execution import METRICS
from ..model.validation import check_int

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
BYTES_PER_WORLD_CELL = 17  # a drawn world kept for all methods of a chunk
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
    core_hours : float
        Estimated compute time in core-hours (default 24).
    """

    sets: int = 5_000_000
    memory: int = field(default_factory=lambda: _physical_memory() // 2)
    runs: int = 10_000_000
    core_hours: float = 24.0

    NAMES = ("sets", "memory", "runs", "core_hours")


def parse_size(text) -> int:
    """Bytes from ``"16GiB"``, ``"512MB"``, ``"2G"`` or a plain number of bytes."""
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        match = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([kKmMgGtT]?)(i?)[bB]?\s*", str(text))
        if not match:
            raise InputError(f"memory limit must be a size such as 16GiB, 512MB or a number of bytes; got {text!r}")
        number, prefix, binary = match.groups()
        base = 1024 if binary or not prefix else 1000
        value = float(number) * base ** " KMGT".index(prefix.upper() or " ")
    if not math.isfinite(value) or value <= 0:
        raise InputError(f"memory limit must be a positive size; got {text!r}")
    return int(value)


def _positive(name, text, kind):
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value) or value <= 0:
        raise InputError(f"{name} limit must be a positive number; got {text!r}")
    return int(value) if kind is int else value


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
    for name, value in given.items():
        if name == "memory":
            values[name] = parse_size(value)
        else:
            values[name] = _positive(name, value, float if name == "core_hours" else int)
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
    """``n`` bytes as ``"3.6 GiB"``."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n / 2**10:.1f} KiB"


@dataclass(frozen=True)
class Estimate:
    """The estimated cost of a sweep (see :func:`estimate`)."""

    runs: int
    scenarios: int
    methods: int
    seeds: int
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
        return (f"cost estimate: {self.runs:,} runs ({self.scenarios} scenario(s) x {self.methods} methods x "
                f"{self.seeds:,} seeds), {self.sets:,} path sets per decision (horizon {self.horizon}, "
                f"connectivity {self.connectivity}), peak memory ~{format_bytes(self.peak_memory)}, "
                f"~{_hours(self.core_hours)} of compute")


def _hours(hours: float) -> str:
    seconds = hours * 3600
    if seconds < 120:
        return f"{seconds:.1f} core-seconds"
    if hours < 2:
        return f"{seconds / 60:.1f} core-minutes"
    return f"{hours:,.1f} core-hours"


def _world_seconds(scenario) -> float:
    cells = scenario.n_cells
    seconds = cells * SECONDS_PER_WORLD_CELL
    if scenario.structure == "clustered":
        seconds += scenario.n_clusters * (SECONDS_PER_CLUSTER + cells * SECONDS_PER_CLUSTER_CELL)
    return seconds


def estimate(scenarios, n_methods: int, n_seeds: int, *, processes: int = 1, seeds_per_chunk: int = 10) -> Estimate:
    """The cost of running ``n_methods`` methods on ``n_seeds`` seeds of each scenario.

    Parameters
    ----------
    scenarios : sequence of Scenario
        Validated scenarios (their maps exist: see :func:`check_grid` for the grid alone).
    n_methods, n_seeds : int
    processes : int, default 1
        Processes computing at once on this machine (local workers; 1 for a dask worker).
    seeds_per_chunk : int, default 10
        Seeds per work unit: their worlds are kept for every method of the chunk.

    Returns
    -------
    Estimate
    """
    n_scenarios = len(scenarios)
    runs = n_scenarios * n_methods * n_seeds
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
        seconds["worlds"] += n_seeds * _world_seconds(s)
        per_run = s.n_cells * SECONDS_PER_RUN_CELL + s.deployments * (
            n_sets * SECONDS_PER_SET_EVALUATION + SECONDS_PER_DEPLOYMENT)
        seconds["runs"] += n_methods * n_seeds * per_run
    return Estimate(runs=runs, scenarios=n_scenarios, methods=n_methods, seeds=n_seeds, sets=sets[widest],
                    horizon=widest[0], connectivity=widest[1], memory=memory, core_seconds=seconds)


def _or_raise(hint, name: str, value: str) -> str:
    """``", or raise the limit with ..."`` (nothing when the caller cannot raise limits)."""
    return "" if hint is None else f", or raise the limit with {hint.format(name=name, value=value)}"


#: How to raise a limit, from Python (the command line passes its own ``--limit`` form).
PYTHON_HINT = "limits={{'{name}': '{value}'}}"
CLI_HINT = "--limit {name}={value}"


def check(cost: Estimate, limits=None, *, hint: str | None = PYTHON_HINT) -> Estimate:
    """Refuse ``cost`` when it exceeds ``limits``: one line with the numbers and the remedy.

    Parameters
    ----------
    cost : Estimate
    limits : Limits, dict or list of "name=value", optional
    hint : str or None
        How to raise a limit, with ``{name}`` and ``{value}`` placeholders (None: the
        caller cannot raise limits, and the message does not offer it).

    Raises
    ------
    InputError
    """
    limits = parse_limits(limits)
    what = f"horizon {cost.horizon}, connectivity {cost.connectivity}"
    if cost.sets > limits.sets:
        build = cost.sets * SECONDS_PER_TEMPLATE_SET
        raise InputError(
            f"the path template of {what} has ~{cost.sets:,} sets (about {build:,.0f} s and "
            f"{format_bytes(cost.sets * BYTES_PER_TEMPLATE_SET_BUILD)} to build), more than the limit "
            f"sets={limits.sets:,}; lower horizon or connectivity{_or_raise(hint, 'sets', _round_up(cost.sets))}")
    if cost.runs > limits.runs:
        raise InputError(
            f"the sweep has {cost.runs:,} runs ({cost.scenarios} scenario(s) x {cost.methods} methods x "
            f"{cost.seeds:,} seeds), more than the limit runs={limits.runs:,}; use fewer seeds or methods"
            f"{_or_raise(hint, 'runs', _round_up(cost.runs))}")
    if cost.peak_memory > limits.memory:
        part = _largest(cost.memory)
        raise InputError(
            f"the sweep needs ~{format_bytes(cost.peak_memory)} of memory ({part}: "
            f"{format_bytes(cost.memory[part])}), more than the limit memory={format_bytes(limits.memory)}; "
            f"use smaller settings{_or_raise(hint, 'memory', _round_up_bytes(cost.peak_memory))}")
    if cost.core_hours > limits.core_hours:
        part = _largest(cost.core_seconds)
        raise InputError(
            f"the sweep needs ~{_hours(cost.core_hours)} of compute ({part}: {_hours(cost.core_seconds[part] / 3600)}; "
            f"{cost.runs:,} runs, {cost.sets:,} path sets per decision), more than the limit "
            f"core_hours={limits.core_hours:g}; use smaller settings"
            f"{_or_raise(hint, 'core_hours', _round_up(cost.core_hours))}")
    return cost


def _largest(parts: dict) -> str:
    return max(parts, key=parts.get)


def _round_up(value: float) -> str:
    """A round number above ``value`` (two significant digits)."""
    if value <= 0:
        return "1"
    exponent = 10 ** max(int(math.floor(math.log10(value))) - 1, 0)
    rounded = math.ceil(value / exponent) * exponent
    if value < 10 and not float(value).is_integer():
        return f"{math.ceil(value * 10) / 10:g}"
    return f"{int(rounded)}"


def _round_up_bytes(n: int) -> str:
    return f"{math.ceil(n / 2**30)}GiB"


def check_grid(grid_size, n_scenarios: int = 1, limits=None, *, hint: str | None = PYTHON_HINT) -> int:
    """Refuse a grid whose per-cell arrays alone exceed the memory limit.

    Runs before any :class:`~hazardval.model.scenario.Scenario` is made (a scenario
    allocates its lethality and prior maps at once).
    """
    n = check_int("grid_size", grid_size, low=3)
    limits = parse_limits(limits)
    need = PROCESS_BYTES + n * n * (BYTES_PER_GRID_CELL + n_scenarios * BYTES_PER_SCENARIO_CELL)
    if need > limits.memory:
        raise InputError(
            f"grid_size={n} needs ~{format_bytes(need)} of per-cell arrays ({n * n:,} cells), more than the limit "
            f"memory={format_bytes(limits.memory)}; use a smaller grid{_or_raise(hint, 'memory', _round_up_bytes(need))}")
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
