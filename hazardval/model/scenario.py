"""The :class:`Scenario`: every model setting of the SPEC, each a keyword with its default."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, shown
from .limits import check_scenario_limits
from .validation import (
    check_choice,
    check_connectivity,
    check_int,
    check_map,
    check_probability,
    check_real,
    check_sensor,
)

STRUCTURES = ("clustered", "frontier", "uniform", "gradient")


@dataclass(frozen=True, eq=False)
class Scenario:
    """One experimental scenario: world, sensor, planner and execution settings.

    Every field is a default from the SPEC and can be overridden by keyword; the
    constructor validates all of them and raises a one-line ``InputError`` naming the
    bad parameter.

    Parameters
    ----------
    grid_size : int, default 15
        Side ``n`` of the square grid; cells are indexed row-major ``c = r * n + col``.
    base : tuple of int or None, default None
        Start (base) cell ``(row, col)``; ``None`` means the centre cell.
    structure : {'clustered', 'frontier', 'uniform', 'gradient'}, default 'clustered'
        Hazard structure the hazard cells are drawn from.
    density : float, default 0.10
        Fraction of cells holding a hazard; exactly ``round(density * n * n)`` hazards.
    lethality : float or (n, n) array, default 0.7
        Per-cell probability ``l(c)`` that entering a hazard cell destroys the robot.
    n_clusters : int, default 3
        Number of Gaussian blobs of the ``clustered`` structure.
    cluster_sigma : float, default 1.5
        Blob standard deviation, in cells.
    frontier_radius : float or None, default None
        Manhattan distance of the ``frontier`` band from the base; ``None`` means ``n / 2``.
    frontier_width : float, default 1.0
        Standard deviation of the ``frontier`` band, in cells.
    gradient_power : float, default 1.0
        ``gradient`` weight is ``distance ** gradient_power``.
    prior : float, (n, n) array or 'density', default 0.5
        Prior hazard belief ``b_0(c)``; the base cell's prior is always 0.
    p_tp, p_fp : float, default 0.9, 0.05
        Sensor true- and false-positive rates, ``p_fp < p_tp``.
    malfunction : float, default 0.05
        Probability of a malfunction at every step.
    horizon : int, default 5
        Planning horizon ``H`` (actions per deployment).
    deployments : int, default 40
        Deployments per run.
    connectivity : {4, 8}, default 4
        Moves besides ``stay``: the 4 or the 8 neighbours.

    The paper leaves the following readings unstated; each default is the SPEC's (the
    ``defaults`` profile) and :data:`READINGS` lists the alternatives.

    start_in_path : bool, default False
        Whether the path's visited set ``V`` holds its start ``x_t`` (the paper writes a path
        as ``(x_t, ..., x_{t+H})``): the start is then observed again, its ``b l`` enters the
        risk, and the robot can be struck where it stands.
    infeasible : {'stay', 'skip'}, default 'stay'
        A deployment with no feasible path: the robot stays for ``H`` steps and still faces
        malfunction (and its start cell, when ``start_in_path``), or nothing happens.
    chance_risk : {'hazard', 'total'}, default 'hazard'
        What the chance constraint bounds: the hazard risk ``R_fail`` (eq. chance_shannon as
        written) or the deployment's total risk ``1 - (1 - R_fail)(1 - malfunction)^H``.
    chance_comparison : {'<=', '<'}, default '<='
        The chance constraint's comparison.
    restart : {'end', 'base'}, default 'end'
        Where the next deployment starts after a completed path.
    hazard_strikes : {'first_entry', 'every_visit'}, default 'first_entry'
        A hazard cell can strike on the first entry of the cell in the path, or at every step
        the robot is in it (stays included).
    failure_observed : bool, default False
        Whether the cell in which the robot fails still yields its observation.
    malfunction_per : {'step', 'cell'}, default 'step'
        Malfunction risk at every step, or only at steps that enter a new cell.
    allow_stay : bool, default True
        Whether ``stay`` is an action.
    self_avoiding : bool, default False
        Whether a path may move into a cell it already visited (its start included).
    hazard_count : {'exact', 'bernoulli'}, default 'exact'
        Exactly ``round(density n^2)`` hazards, or each admissible cell a hazard with a
        probability proportional to the structure's weight (the expected count the same).
    protected : {'base_and_neighbours', 'base', 'none'}, default 'base_and_neighbours'
        The cells that never hold a hazard (``'none'``: every cell may, the base included).
    prior_safe : {'base', 'protected'}, default 'base'
        The cells the robot's prior knows hold no hazard (prior 0): the base only, or every
        protected cell.
    prior : float, (n, n) array or 'density', default 0.5
        ``'density'`` sets the prior to the hazard density.

    Scenarios are values: array fields are stored as read-only copies, and ``==`` and
    ``hash`` compare the canonical parameters (two scenarios that behave the same are equal).
    Making one allocates nothing per cell: a scalar lethality or prior becomes its map on
    first use. What a scenario may cost (its maps' memory, its path template, clusters and
    deployments) is not a parameter: the functions that do the work check it against their
    ``limits`` (:func:`hazardval.model.limits.check_scenario_limits`).
    """

    grid_size: int = 15
    base: tuple | None = None
    structure: str = "clustered"
    density: float = 0.10
    lethality: float | np.ndarray = 0.7
    n_clusters: int = 3
    cluster_sigma: float = 1.5
    frontier_radius: float | None = None
    frontier_width: float = 1.0
    gradient_power: float = 1.0
    prior: float | np.ndarray = 0.5
    p_tp: float = 0.9
    p_fp: float = 0.05
    malfunction: float = 0.05
    horizon: int = 5
    deployments: int = 40
    connectivity: int = 4
    start_in_path: bool = False
    infeasible: str = "stay"
    chance_risk: str = "hazard"
    chance_comparison: str = "<="
    restart: str = "end"
    hazard_strikes: str = "first_entry"
    failure_observed: bool = False
    malfunction_per: str = "step"
    allow_stay: bool = True
    self_avoiding: bool = False
    hazard_count: str = "exact"
    protected: str = "base_and_neighbours"
    prior_safe: str = "base"
    _lethality_map: np.ndarray = field(init=False, repr=False, compare=False)
    _prior_map: np.ndarray = field(init=False, repr=False, compare=False)
    _digests: dict = field(init=False, repr=False, compare=False)
    _default_base: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        n = check_int("grid_size", self.grid_size, low=3)
        base = (n // 2, n // 2) if self.base is None else self.base
        if (
            not isinstance(base, (tuple, list))
            or len(base) != 2
            or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in base)
            or not (0 <= base[0] < n and 0 <= base[1] < n)
        ):
            raise InputError(f"base must be a (row, col) pair of integers on the {n}x{n} grid; got {shown(self.base)}")
        object.__setattr__(self, "_default_base", self.base is None)
        object.__setattr__(self, "base", (int(base[0]), int(base[1])))
        check_choice("structure", self.structure, STRUCTURES)
        readings = {name: _check_reading(name, getattr(self, name)) for name in READINGS}
        density = check_probability("density", self.density)
        capacity = n * n - len(protected_cells(n, self.base, readings["protected"]))
        hazards = round(density * n * n)
        if hazards > capacity:
            raise InputError(
                f"density must leave room for the hazards: round(density * n * n) = {hazards} exceeds "
                f"the {capacity} cells allowed (the protected cells hold none); got {shown(self.density)}"
            )
        prior_value = density if isinstance(self.prior, str) and self.prior == "density" else self.prior
        if isinstance(prior_value, str):
            raise InputError(f"prior must be a probability, an (n, n) array of them, or 'density'; got {shown(self.prior)}")
        # A scalar map is kept as its value and becomes an array on first use (:attr:`lethality_map`,
        # :attr:`prior_map`), so that making a scenario allocates nothing per cell; an array is
        # checked and copied now.
        lethality = (check_probability("lethality", self.lethality) if np.ndim(self.lethality) == 0
                     else _read_only(check_map("lethality", self.lethality, n)))
        prior = (check_probability("prior", prior_value) if np.ndim(prior_value) == 0
                 else _read_only(_known_safe(check_map("prior", prior_value, n).copy(), self.base, readings)))
        object.__setattr__(self, "_lethality_map", lethality)
        object.__setattr__(self, "_prior_map", prior)
        p_tp, p_fp = check_sensor(self.p_tp, self.p_fp)
        # Store scalars in one normal form (1 and 1.0 are the same scenario); arrays as read-only copies.
        normal = {
            "grid_size": n,
            "density": density,
            "n_clusters": check_int("n_clusters", self.n_clusters, low=1),
            "cluster_sigma": check_real("cluster_sigma", self.cluster_sigma, low=0.0, low_open=True),
            "frontier_width": check_real("frontier_width", self.frontier_width, low=0.0, low_open=True),
            "gradient_power": check_real("gradient_power", self.gradient_power, low=0.0),
            "p_tp": p_tp,
            "p_fp": p_fp,
            "malfunction": check_probability("malfunction", self.malfunction),
            "horizon": check_int("horizon", self.horizon, low=1, high=12),
            "deployments": check_int("deployments", self.deployments, low=1),
            "connectivity": check_connectivity(self.connectivity),
            **readings,
        }
        if readings["chance_risk"] == "total" and readings["malfunction_per"] != "step":
            raise InputError("chance_risk='total' needs malfunction_per='step' (the total risk of a path "
                                 f"then depends on the horizon only); got malfunction_per={self.malfunction_per!r}")
        if self.frontier_radius is not None:
            normal["frontier_radius"] = check_real("frontier_radius", self.frontier_radius, low=0.0)
        for key in ("lethality", "prior"):
            value = getattr(self, key)
            if isinstance(value, str):
                continue
            # The caller's map, as a read-only copy (mutating theirs must not change this scenario).
            normal[key] = float(value) if np.ndim(value) == 0 else _read_only(value)
        for key, value in normal.items():
            object.__setattr__(self, key, value)
        canonical = self.canonical_parameters()
        # The random keys leave the readings out: scenarios that differ only in a reading meet
        # the same worlds and the same luck (common random numbers across readings).
        luck = {k: v for k, v in canonical.items() if k not in READINGS}
        world = {k: luck[k] for k in self._WORLD_FIELDS if k in luck}
        object.__setattr__(self, "_digests", {"world": _canonical(world), "execution": _canonical(luck),
                                              "identity": _canonical(canonical)})

    def __eq__(self, other):
        if not isinstance(other, Scenario):
            return NotImplemented
        return self._digests["identity"] == other._digests["identity"]

    def __hash__(self):
        return hash(self._digests["identity"])

    # Derived quantities -------------------------------------------------------------
    @property
    def n_cells(self) -> int:
        return self.grid_size * self.grid_size

    @property
    def base_cell(self) -> int:
        """Flat index of the base cell."""
        return self.base[0] * self.grid_size + self.base[1]

    @property
    def n_hazards(self) -> int:
        return round(self.density * self.n_cells)

    @property
    def lethality_map(self) -> np.ndarray:
        """``l(c)`` as a read-only (n, n) array."""
        if np.ndim(self._lethality_map) == 0:
            full = np.full((self.grid_size, self.grid_size), self._lethality_map)
            object.__setattr__(self, "_lethality_map", _read_only(full))
        return self._lethality_map

    @property
    def prior_map(self) -> np.ndarray:
        """``b_0(c)`` as a read-only (n, n) array, 0 at the base (and at the protected cells when
        ``prior_safe='protected'``)."""
        if np.ndim(self._prior_map) == 0:
            full = np.full((self.grid_size, self.grid_size), self._prior_map)
            object.__setattr__(self, "_prior_map", _read_only(_known_safe(full, self.base, self.readings)))
        return self._prior_map

    @property
    def readings(self) -> dict:
        """The values of the readings of :data:`READINGS`."""
        return {name: getattr(self, name) for name in READINGS}

    @property
    def effective_frontier_radius(self) -> float:
        return self.grid_size / 2 if self.frontier_radius is None else float(self.frontier_radius)

    def replace(self, **changes) -> "Scenario":
        """A copy with some parameters changed (validated again).

        A default base (``None``: the centre) stays the centre of the new grid.
        """
        if self._default_base and "base" not in changes:
            changes["base"] = None
        return dataclasses.replace(self, **changes)

    def canonical_parameters(self) -> dict:
        """The parameters in one normal form, which the random keys hash.

        Scenarios that behave the same hash the same: a constant map is its scalar, the
        frontier radius is resolved, numbers are floats or ints.
        """
        params = self.parameters()
        params["frontier_radius"] = self.effective_frontier_radius
        # Readings at their defaults are left out, so that adding a reading keeps every
        # earlier scenario's random keys (and so its results) unchanged.
        for name, (default, _) in READINGS.items():
            if params[name] == default:
                del params[name]
        for key, grid in (("lethality", self._lethality_map), ("prior", self._prior_map)):
            if np.ndim(grid) == 0:  # a scalar map not made yet: its value (off the known-safe cells, for the prior)
                params[key] = float(grid)
                continue
            cells = slice(None)
            if key == "prior":
                cells = np.ones((self.grid_size, self.grid_size), dtype=bool)
                cells[self.base] = False  # the base's prior is always 0
                if self.prior_safe == "protected":  # and so is the protected cells' under this reading
                    for cell in protected_cells(self.grid_size, self.base, self.protected):
                        cells[cell] = False
            values = grid[cells].ravel()
            params[key] = float(values[0]) if np.all(values == values[0]) else grid.tolist()
        return params

    def parameters(self) -> dict:
        """All parameters as JSON-friendly values (maps as nested lists)."""
        out = {}
        for f in dataclasses.fields(self):
            if not f.init:
                continue
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value = value.tolist()
            elif isinstance(value, tuple):
                value = list(value)
            elif isinstance(value, (np.floating, np.integer)):
                value = value.item()
            out[f.name] = value
        return out

    # Keys of the counter-based random numbers ---------------------------------------
    _WORLD_FIELDS = ("grid_size", "base", "structure", "density", "n_clusters", "cluster_sigma",
                     "frontier_radius", "frontier_width", "gradient_power")

    def world_key(self, seed: int) -> np.uint64:
        """Key of the world draws: depends on the world parameters and the seed only."""
        return _key(self._digests["world"], "world", seed)

    def execution_key(self, seed: int) -> np.uint64:
        """Key of the execution draws: depends on the scenario and the seed only (not the method)."""
        return _key(self._digests["execution"], "execution", seed)


def _canonical(params: dict) -> bytes:
    return json.dumps(params, sort_keys=True).encode()


def _key(digest: bytes, purpose: str, seed: int) -> np.uint64:
    text = digest + f"|{purpose}|{int(seed)}".encode()
    return np.uint64(int.from_bytes(hashlib.blake2b(text, digest_size=8).digest(), "little"))


def check_scenario(scenario, limits=None) -> Scenario:
    """``scenario`` when it is a :class:`Scenario` whose cost stays within ``limits``.

    Parameters
    ----------
    scenario : Scenario
    limits : Limits, dict or list of "name=value", optional
        Raised limits (:class:`hazardval.model.limits.Limits`, the command line's ``--limit``);
        default: its defaults.

    Raises
    ------
    InputError
        Not a Scenario, or (:class:`~hazardval.model.limits.LimitError`) its maps, path
        template, clusters or deployments exceed a limit: one line naming it and how to raise it.
    """
    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario must be a hazardval.Scenario; got {type(scenario).__name__}")
    check_scenario_limits(scenario, limits)
    return scenario


def _known_safe(prior: np.ndarray, base: tuple, readings: dict) -> np.ndarray:
    """``prior`` (changed in place) with 0 at the cells the robot knows hold no hazard: the base, and
    the protected cells when ``readings['prior_safe']`` is ``'protected'``."""
    prior[base] = 0.0
    if readings["prior_safe"] == "protected":
        for cell in protected_cells(prior.shape[0], base, readings["protected"]):
            prior[cell] = 0.0
    return prior


def protected_cells(grid_size: int, base: tuple, protected: str = "base_and_neighbours") -> list:
    """The cells that never hold a hazard: the base and its on-grid 4-neighbours, the base only, or none."""
    r, c = base
    if protected == "none":
        return []
    if protected == "base":
        return [(r, c)]
    cells = [(r, c), (r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)]
    return [(i, j) for i, j in cells if 0 <= i < grid_size and 0 <= j < grid_size]


#: The readings of what the paper leaves unstated: name -> (default, allowed values).
READINGS = {
    "start_in_path": (False, (False, True)),
    "infeasible": ("stay", ("stay", "skip")),
    "chance_risk": ("hazard", ("hazard", "total")),
    "chance_comparison": ("<=", ("<=", "<")),
    "restart": ("end", ("end", "base")),
    "hazard_strikes": ("first_entry", ("first_entry", "every_visit")),
    "failure_observed": (False, (False, True)),
    "malfunction_per": ("step", ("step", "cell")),
    "allow_stay": (True, (True, False)),
    "self_avoiding": (False, (False, True)),
    "hazard_count": ("exact", ("exact", "bernoulli")),
    "protected": ("base_and_neighbours", ("base_and_neighbours", "base", "none")),
    "prior_safe": ("base", ("base", "protected")),
}


def _check_reading(name, value):
    allowed = READINGS[name][1]
    if isinstance(allowed[0], bool):
        if not isinstance(value, (bool, np.bool_)):
            raise InputError(f"{name} must be True or False; got {shown(value)}")
        return bool(value)
    return check_choice(name, value, allowed)


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=np.float64, copy=True)
    array.setflags(write=False)
    return array
