"""What one scenario may cost, checked before its work starts: the limits the command line and the API share.

:class:`Limits` holds the limits (each can be raised: ``limits={"clusters": 2e4}`` in Python,
``--limit clusters=20000`` on the command line). They are not a parameter of the
:class:`~hazardval.model.scenario.Scenario`: they travel beside it, as the ``limits`` of the
functions that build its arrays (:func:`hazardval.simulate`, :func:`hazardval.make_world`, a
sweep). :func:`check_scenario_limits` refuses, in one line naming the parameter, a scenario whose
per-cell maps would exceed the memory limit (before they exist), or whose path template, clusters
or deployments exceed theirs. The cost of a whole sweep is :mod:`hazardval.experiments.cost`,
which uses these.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field

from ..errors import InputError, shown
from .validation import check_int, parse_number

#: Distinct entered-cell sets of the planner's path template per horizon 1, 2, ...,
#: measured with ``hazardval.model.planner.path_template(h, c).n_sets`` (stays allowed,
#: revisits allowed; without stays or self-avoiding there are at most as many).
TEMPLATE_SETS = {
    4: (5, 17, 55, 187, 583, 1885, 5880, 18529, 57423, 178863, 550679, 1702097),
    8: (9, 53, 321, 1926, 11214, 64856, 371495, 2113927, 11965435),
}
SECONDS_PER_TEMPLATE_SET = 3e-6  # building the template, per set
BYTES_PER_TEMPLATE_SET_BUILD = 320  # peak while building it (hash maps of states and sets)
#: Bytes per cell a :class:`~hazardval.model.scenario.Scenario` allocates: its lethality and
#: prior maps, and their temporaries while it checks them.
BYTES_PER_SCENARIO_MAP_CELL = 3 * 8


def _physical_memory() -> int:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8 * 2**30


@dataclass(frozen=True)
class Limits:
    """What a sweep or a scenario may use; each can be raised (``--limit NAME=VALUE`` on the command line).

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
        raise InputError(f"memory limit must be a size such as 16GiB, 512MB or a number of bytes; got {shown(text)}") from None
    if not value >= 1 or not math.isfinite(value):
        raise InputError(f"memory limit must be a positive size of at least one byte; got {shown(text)}")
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
                raise InputError(f"limit must be NAME=VALUE with NAME among ({', '.join(Limits.NAMES)}); got {shown(item)}")
            if name.strip() in pairs:
                raise InputError(f"limit {shown(name.strip())} is given twice")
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
            raise InputError(f"{name} limit must be a positive {'integer' if integer else 'number'}; got {shown(text)}")
    return Limits(**values)


def format_bytes(n: float) -> str:
    """``n`` bytes as ``"3.60 GiB"`` (:func:`dask.utils.format_bytes`)."""
    from dask.utils import format_bytes as dask_format

    return dask_format(int(n))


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


def _round_up(value: float) -> str:
    """A round number above ``value`` (two significant digits)."""
    if value <= 0:
        return "1"
    if value < 10 and not float(value).is_integer():
        return f"{math.ceil(value * 10) / 10:g}"
    step = 10 ** max(int(math.floor(math.log10(value))) - 1, 0)
    return f"{math.ceil(value / step) * step}"


def refuse_above(limits, name: str, needed, message: str, change: str) -> None:
    """Raise :class:`LimitError` when ``needed`` exceeds the limit ``name`` of ``limits``:
    ``"<message>, more than the limit <name>=<limit>; <change>"`` and the value to raise it to."""
    limit = getattr(parse_limits(limits), name)
    if needed > limit:
        shown = format_bytes(limit) if name == "memory" else f"{limit:,}" if name != "core_hours" else f"{limit:g}"
        raise LimitError(f"{message}, more than the limit {name}={shown}; {change}", limit=name,
                         needed=f"{math.ceil(needed / 2**30)}GiB" if name == "memory" else _round_up(needed))


def sets_message(sets: int, horizon: int, connectivity: int) -> str:
    """What a template of ``sets`` path sets costs, as the refusals say it."""
    return (f"the path template of horizon {horizon}, connectivity {connectivity} has ~{sets:,} sets (about "
            f"{sets * SECONDS_PER_TEMPLATE_SET:,.0f} s and {format_bytes(sets * BYTES_PER_TEMPLATE_SET_BUILD)} to build)")


def clusters_message(clusters: int) -> str:
    """What ``n_clusters`` costs, as the refusals say it."""
    return f"n_clusters={clusters:,} Gaussian blobs per world (each a pass over every cell of every world)"


def check_scenario_limits(scenario, limits=None) -> None:
    """Refuse a scenario whose per-cell maps, path template, clusters or deployments per run exceed ``limits``.

    Parameters
    ----------
    scenario : Scenario
        Its parameters already checked one by one (it is made).
    limits : Limits, dict or list of "name=value", optional
        Raised limits (default: :class:`Limits`' defaults).

    Raises
    ------
    LimitError
        One line naming the parameter, the limit and how to raise it.
    """
    limits = parse_limits(limits)
    check_maps(scenario.grid_size, limits)
    sets = template_sets(scenario.horizon, scenario.connectivity)
    refuse_above(limits, "sets", sets, sets_message(sets, scenario.horizon, scenario.connectivity),
                 "lower horizon or connectivity")
    if scenario.structure == "clustered":
        refuse_above(limits, "clusters", scenario.n_clusters, clusters_message(scenario.n_clusters),
                     "use fewer clusters")
    refuse_above(limits, "deployments", scenario.deployments,
                 f"deployments={scenario.deployments:,} per run", "use fewer deployments")


def check_maps(grid_size, limits=None) -> int:
    """Refuse, before they are allocated, per-cell maps of a scenario that exceed the memory limit
    (:class:`LimitError`; its remedy names the ``limits=`` keyword)."""
    return check_cells(grid_size, limits, BYTES_PER_SCENARIO_MAP_CELL, "for the scenario's per-cell maps",
                       more=" and far more to run it")


def check_cells(grid_size, limits, per_cell, what, *, base=0, more="") -> int:
    """``grid_size`` checked, and refused when ``base + cells * per_cell`` bytes exceed the memory limit."""
    n = check_int("grid_size", grid_size, low=3)
    need, memory = base + n * n * per_cell, parse_limits(limits).memory
    if need > memory:
        raise LimitError(f"grid_size={n} needs ~{format_bytes(need)} {what} ({n * n:,} cells){more}, more than the "
                         f"limit memory={format_bytes(memory)}; use a smaller grid", limit="memory",
                         needed=f"{math.ceil(need / 2**30)}GiB")
    return n
