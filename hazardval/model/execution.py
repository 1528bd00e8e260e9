"""Execution layer: failure-truncated deployments and the per-run metrics.

A run is ``deployments`` deployments. Each plans from the robot's position with the
exact planner, then executes the chosen path step by step. At every step a malfunction
happens with probability ``malfunction``; on the first entry of a cell in this path, a
hazard cell destroys the robot with probability ``l(c)``. Both may strike at once (one
loss, counted under both causes). A failure stops the deployment: the cell where it
happened yields no observation and the next deployment starts from the base with a new
robot; the belief is kept. After a completed path the next deployment starts at its end.

Common random numbers: the three uniforms of a step (malfunction, hazard, observation)
depend only on ``(scenario, seed, deployment, step)``, so every objective meets the same
world and the same luck.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit, types

from ..errors import InputError
from . import kernels as K
from .kernels import F1, I1, I2, RB1, RF1, decode_rank, frozen, walk_positions
from .objectives import SCORE_TYPE, Objective, parse_objective
from .planner import (
    PATH_SETS_TYPE,
    BOUND_OBJECTIVE_TYPE,
    PlanScratch,
    choose_set,
    scenario_template,
    bind_objective,
    walk,
)
from .scenario import Scenario, check_scenario
from .validation import check_belief_grid, check_cell, check_int
from .world import World, make_world

# name: (units, description), in the order of the metrics array.
_METRIC_TABLE = {
    "entropy_reduction": ("nats", "decrease of the total Shannon hazard-belief entropy over all cells during the run"),
    "hazard_risk": ("expected hazard failures", "sum over deployments of the chosen path's R_fail"),
    "total_risk": ("expected failures", "sum over deployments of 1 - (1 - R_fail)(1 - malfunction)^H"),
    "losses": ("robots", "robots lost (a loss with both causes counts once)"),
    "hazard_losses": ("robots", "robots lost to a hazard"),
    "malfunction_losses": ("robots", "robots lost to a malfunction"),
    "noops": ("deployments", "deployments whose chosen path enters no cell (the robot stays put)"),
    "max_distance": ("cells (Manhattan)", "largest Manhattan distance from the base of a cell the robot occupied and survived"),
    "observations": ("observations", "cell observations collected (each unique entered cell of a path, until failure)"),
    "planned_observations": ("observations", "cell observations the chosen paths would have collected without failures"),
}
METRICS = tuple(_METRIC_TABLE)
METRIC_UNITS = {name: units for name, (units, _) in _METRIC_TABLE.items()}
METRIC_DESCRIPTIONS = {name: description for name, (_, description) in _METRIC_TABLE.items()}
# Positions in the kernel's metrics array.
(_ENTROPY, _HAZARD_RISK, _TOTAL_RISK, _LOSSES, _HAZARD_LOSSES, _MALFUNCTION_LOSSES, _NOOPS, _DISTANCE,
 _OBSERVATIONS, _PLANNED) = range(len(METRICS))

# Trace failure causes.
CAUSE_NONE, CAUSE_HAZARD, CAUSE_MALFUNCTION, CAUSE_BOTH = 0, 1, 2, 3
CAUSES = ("none", "hazard", "malfunction", "both")


#: The world a run meets: latent hazards, lethality and the prior belief (flat).
WorldArrays = namedtuple("WorldArrays", "hazards lethality prior")
WORLD_TYPE = types.NamedTuple((RB1, RF1, RF1), WorldArrays)
#: The scalar settings of a run: the scenario's numbers and readings as the kernels read them.
RunSettings = namedtuple("RunSettings", (
    "n base p_tp p_fp malfunction deployments horizon key "
    "start_in_path infeasible_stays restart_at_base strikes_every_visit failure_observed malfunction_per_cell "
    "keep_trace keep_belief"))
SETTINGS_TYPE = types.NamedTuple(
    (types.int64, types.int64, types.float64, types.float64, types.float64, types.int64, types.int64, types.uint64)
    + (types.boolean,) * 8, RunSettings)
#: The belief and the two per-cell tables the planner reads, updated in place on each observation.
BeliefState = namedtuple("BeliefState", "belief survival gains")
BELIEF_TYPE = types.NamedUniTuple(F1, 3, BeliefState)
#: Per-deployment trace arrays (one row when no trace is kept).
Trace = namedtuple("Trace", "cells steps cause obs info risk start belief")
TRACE_TYPE = types.NamedTuple((I2, I1, I1, I2, F1, F1, I1, types.float64[:, ::1]), Trace)


def run_settings(scenario: Scenario, seed: int, *, keep_trace=False, keep_belief=False) -> RunSettings:
    """The :class:`RunSettings` of one run of ``scenario`` with ``seed``."""
    s = scenario
    return RunSettings(
        int(s.grid_size), int(s.base_cell), float(s.p_tp), float(s.p_fp), float(s.malfunction), int(s.deployments),
        int(s.horizon), s.execution_key(seed), bool(s.start_in_path), s.infeasible == "stay", s.restart == "base",
        s.hazard_strikes == "every_visit", bool(s.failure_observed), s.malfunction_per == "cell",
        bool(keep_trace), bool(keep_belief))


@njit(cache=True)
def _observe(cell, k, deployment, world, settings, state, valued):
    """Draw the observation of ``cell`` and update the belief state; returns y."""
    rate = settings.p_tp if world.hazards[cell] else settings.p_fp
    stream = K.STREAM_OBSERVATION if k >= 0 else K.STREAM_START_OBSERVATION
    y = K.counter_uniform(settings.key, deployment, max(k, 0), stream) < rate
    state.belief[cell] = K.posterior(state.belief[cell], y, settings.p_tp, settings.p_fp)
    state.survival[cell] = 1.0 - state.belief[cell] * world.lethality[cell]
    state.gains[cell] = K.expected_gain(state.belief[cell], settings.p_tp, settings.p_fp, valued.behavioral,
                                        valued.alpha, valued.beta)
    return y


@njit(cache=True)
def _execute_path(cells, position, deployment, world, settings, state, valued, entered, observations):
    """Execute one planned path (``cells`` after each step) with the deployment's draws.

    Updates the belief state of observed cells in place and writes ``observations`` per
    step (1, 0, or -1 for none). Returns ``(steps completed, cause, cells observed,
    farthest Manhattan distance from the base reached alive)``.
    """
    key = settings.key
    n = settings.n
    base = settings.base
    n_seen = 0
    farthest = 0
    for k in range(cells.size):
        observations[k] = -1
    if settings.start_in_path:
        # The start is in the path's visited set: the robot can be struck where it stands,
        # and it observes the start again.
        entered[0] = position
        n_seen = 1
        if world.hazards[position] and K.counter_uniform(key, deployment, 0, K.STREAM_START_HAZARD) < world.lethality[position]:
            if settings.failure_observed:
                _observe(position, -1, deployment, world, settings, state, valued)
                return 0, CAUSE_HAZARD, 1, farthest
            return 0, CAUSE_HAZARD, 0, farthest
        _observe(position, -1, deployment, world, settings, state, valued)
    for k in range(cells.size):
        cell = cells[k]
        new = cell != position
        for i in range(n_seen):
            if entered[i] == cell:
                new = False
        broke = False
        if new or not settings.malfunction_per_cell:
            broke = K.counter_uniform(key, deployment, k, K.STREAM_MALFUNCTION) < settings.malfunction
        exposed = new or settings.strikes_every_visit
        struck = exposed and world.hazards[cell] and K.counter_uniform(key, deployment, k, K.STREAM_HAZARD) < world.lethality[cell]
        if broke or struck:
            cause = CAUSE_BOTH if (broke and struck) else (CAUSE_HAZARD if struck else CAUSE_MALFUNCTION)
            if settings.failure_observed and new:
                observations[k] = 1 if _observe(cell, k, deployment, world, settings, state, valued) else 0
                return k, cause, n_seen + 1, farthest
            return k, cause, n_seen, farthest
        if new:
            entered[n_seen] = cell
            n_seen += 1
            observations[k] = 1 if _observe(cell, k, deployment, world, settings, state, valued) else 0
        distance = abs(cell // n - base // n) + abs(cell % n - base % n)
        if distance > farthest:
            farthest = distance
    return cells.size, CAUSE_NONE, n_seen, farthest


@njit(cache=True)
def _initial_state(world, settings, valued):
    belief = world.prior.copy()
    n_cells = belief.size
    survival = np.empty(n_cells)
    gains = np.empty(n_cells)
    for c in range(n_cells):
        survival[c] = 1.0 - belief[c] * world.lethality[c]
    # Gains depend on the belief value only; priors are mostly one value, so reuse the
    # gain of the first cell or of the previous cell when the value repeats.
    for c in range(n_cells):
        if c > 0 and belief[c] == belief[0]:
            gains[c] = gains[0]
        elif c > 0 and belief[c] == belief[c - 1]:
            gains[c] = gains[c - 1]
        else:
            gains[c] = K.expected_gain(belief[c], settings.p_tp, settings.p_fp, valued.behavioral, valued.alpha,
                                       valued.beta)
    return BeliefState(belief, survival, gains)


@njit(types.int64(SCORE_TYPE, WORLD_TYPE, SETTINGS_TYPE, PATH_SETS_TYPE, I2, BOUND_OBJECTIVE_TYPE, F1, TRACE_TYPE,
                  BELIEF_TYPE, types.int64, types.int64, types.int64), cache=True)
def _deploy(score, world, settings, sets, moves, valued, metrics, trace, state, position, first, last):
    """Deployments ``first .. last - 1`` of a run, from ``position``: updates ``state``, adds to
    ``metrics``, fills the trace rows; returns the position the next deployment starts from."""
    n = settings.n
    horizon = settings.horizon
    n_sets = sets.parent.size
    scratch = PlanScratch(np.empty(n_sets), np.empty(n_sets), np.empty(n_sets))
    digits = np.empty(horizon, dtype=np.int64)
    entered = np.empty(horizon + 1, dtype=np.int64)
    malfunction_survival = (1.0 - settings.malfunction) ** horizon
    head = 1 if settings.start_in_path else 0
    for d in range(first, last):
        row = d if settings.keep_trace else 0
        if settings.keep_belief:
            trace.belief[d, :] = state.belief
        trace.start[row] = position
        path = trace.cells[row]
        node = choose_set(sets, state.gains, state.survival, n, position, settings.start_in_path, score, valued, scratch)
        if node >= 0:
            risk = 1.0 - scratch.alive[node]
            info = scratch.info[node]
            decode_rank(sets.rank[node], moves.shape[0], digits)
            walk_positions(position, digits, n, moves, path)
            size = sets.size[node]
        else:  # no feasible path: the robot stays (its start still in V when start_in_path)
            risk = 1.0 - state.survival[position] if settings.start_in_path else 0.0
            info = state.gains[position] if settings.start_in_path else 0.0
            for k in range(horizon):
                path[k] = position
            size = 0
        skip = node < 0 and not settings.infeasible_stays
        if not skip:
            survive_malfunction = malfunction_survival
            if settings.malfunction_per_cell:  # one malfunction draw per entered cell
                survive_malfunction = (1.0 - settings.malfunction) ** size
            metrics[_HAZARD_RISK] += risk
            metrics[_TOTAL_RISK] += 1.0 - (1.0 - risk) * survive_malfunction
            metrics[_PLANNED] += size + head
        trace.info[row] = info if not skip else 0.0
        trace.risk[row] = risk if not skip else 0.0
        if size == 0:
            metrics[_NOOPS] += 1.0
        if skip:
            trace.steps[row] = 0
            trace.cause[row] = CAUSE_NONE
            for k in range(horizon):
                trace.obs[row, k] = -1
            continue
        steps, cause, observed, farthest = _execute_path(path, position, d, world, settings, state, valued, entered,
                                                         trace.obs[row])
        trace.steps[row] = steps
        trace.cause[row] = cause
        lost = cause != CAUSE_NONE
        if lost:
            metrics[_LOSSES] += 1.0
            metrics[_HAZARD_LOSSES] += cause == CAUSE_HAZARD or cause == CAUSE_BOTH
            metrics[_MALFUNCTION_LOSSES] += cause == CAUSE_MALFUNCTION or cause == CAUSE_BOTH
        metrics[_OBSERVATIONS] += observed
        metrics[_DISTANCE] = max(metrics[_DISTANCE], farthest)
        position = settings.base if lost or settings.restart_at_base else path[horizon - 1]
    return position


@njit(types.void(WORLD_TYPE, BELIEF_TYPE, F1), cache=True)
def _final_entropy(world, state, metrics):
    """The run's entropy reduction, once its last deployment is done."""
    entropy = 0.0
    for c in range(world.prior.size):
        entropy += K.binary_entropy(world.prior[c]) - K.binary_entropy(state.belief[c])
    metrics[_ENTROPY] = entropy


@njit(F1(SCORE_TYPE, WORLD_TYPE, SETTINGS_TYPE, PATH_SETS_TYPE, I2, BOUND_OBJECTIVE_TYPE, F1, TRACE_TYPE), cache=True)
def _run(score, world, settings, sets, moves, valued, metrics, trace):
    """One run of ``settings.deployments`` deployments; fills ``metrics`` and returns the final belief."""
    state = _initial_state(world, settings, valued)
    for m in range(metrics.size):
        metrics[m] = 0.0
    _deploy(score, world, settings, sets, moves, valued, metrics, trace, state, settings.base, 0, settings.deployments)
    _final_entropy(world, state, metrics)
    return state.belief


# An explicit signature: the score is a first-class function (one compiled, cached kernel for
# every objective), not one specialisation per objective that numba cannot cache.
@njit(types.void(SCORE_TYPE, types.Array(types.boolean, 2, "C", readonly=True), RF1, RF1, SETTINGS_TYPE,
                 types.uint64[::1], PATH_SETS_TYPE, I2, BOUND_OBJECTIVE_TYPE, types.float64[:, ::1]), cache=True)
def _run_seeds(score, hazards, lethality, prior, settings, keys, sets, moves, valued, out):
    """Runs of many seeds in one call: ``hazards[i]`` and ``keys[i]`` are seed ``i``'s world and
    execution key, ``out[i]`` receives its metrics (what :func:`_run` gives run by run, with
    no Python call per run)."""
    horizon = settings.horizon
    trace = Trace(np.empty((1, horizon), dtype=np.int64), np.empty(1, dtype=np.int64), np.empty(1, dtype=np.int64),
                  np.empty((1, horizon), dtype=np.int64), np.empty(1), np.empty(1), np.empty(1, dtype=np.int64),
                  np.empty((1, prior.size)))
    for i in range(keys.size):
        one = RunSettings(settings.n, settings.base, settings.p_tp, settings.p_fp, settings.malfunction,
                          settings.deployments, settings.horizon, keys[i], settings.start_in_path,
                          settings.infeasible_stays, settings.restart_at_base, settings.strikes_every_visit,
                          settings.failure_observed, settings.malfunction_per_cell, False, False)
        _run(score, WorldArrays(hazards[i], lethality, prior), one, sets, moves, valued, out[i], trace)


@dataclass(frozen=True)
class RunResult:
    """The outcome of one run.

    Attributes
    ----------
    metrics : dict
        Every metric of :data:`METRICS` (see :data:`METRIC_DESCRIPTIONS`).
    final_belief : (n, n) ndarray
    trace : xarray.Dataset or None
        Per-deployment trace when requested.
    world : World
    """

    metrics: dict
    final_belief: np.ndarray
    trace: object
    world: World


#: Work of one kernel call, in path-set evaluations (about 12 ns each): long runs are cut into
#: blocks of deployments, and many short runs into batches of seeds, of at most this much, so
#: that Python regains control (and a Ctrl-C is raised) every quarter of a second or so.
KERNEL_WORK = 20_000_000
#: The work of a deployment besides scoring the path sets, in set evaluations (~0.5 us).
DEPLOYMENT_WORK = 40


class _Runner:
    """Prepared arrays of one (scenario, objective): runs seeds with no per-call set-up."""

    def __init__(self, scenario: Scenario, chosen: Objective):
        self.scenario = scenario
        self.objective = chosen
        self.template = scenario_template(scenario)
        self.prior = frozen(scenario.prior_map.ravel())
        self.valued = bind_objective(chosen, scenario)
        #: Deployments per kernel call (:data:`KERNEL_WORK`).
        self.block = max(1, KERNEL_WORK // (self.template.n_sets + DEPLOYMENT_WORK))

    def runs_per_call(self) -> int:
        """Runs of many seeds one kernel call takes (0: a run needs several calls)."""
        return self.block // self.scenario.deployments

    def _run_in_blocks(self, arrays, settings, metrics, trace):
        """One run as :func:`_run` makes it, :attr:`block` deployments per kernel call."""
        score, sets, moves = self.objective.definition.score, self.template.sets, self.template.moves
        state = _initial_state(arrays, settings, self.valued)
        metrics[:] = 0.0
        position = settings.base
        for first in range(0, settings.deployments, self.block):
            last = min(first + self.block, settings.deployments)
            position = _deploy(score, arrays, settings, sets, moves, self.valued, metrics, trace, state, position,
                               first, last)
        _final_entropy(arrays, state, metrics)
        return state.belief

    def run(self, world: World, seed: int, *, keep_trace=False, keep_belief=False):
        s = self.scenario
        D, H, N = s.deployments, s.horizon, s.n_cells
        rows = D if keep_trace else 1
        metrics = np.empty(len(METRICS))
        trace = Trace(
            cells=np.empty((rows, H), dtype=np.int64),
            steps=np.empty(rows, dtype=np.int64),
            cause=np.empty(rows, dtype=np.int64),
            obs=np.empty((rows, H), dtype=np.int64),
            info=np.empty(rows),
            risk=np.empty(rows),
            start=np.empty(rows, dtype=np.int64),
            belief=np.empty((D if keep_belief else 1, N)),
        )
        arrays = WorldArrays(frozen(world.hazards.ravel()), frozen(world.lethality.ravel(), np.float64), self.prior)
        settings = run_settings(s, seed, keep_trace=keep_trace, keep_belief=keep_belief)
        if self.runs_per_call() == 0:
            return metrics, self._run_in_blocks(arrays, settings, metrics, trace), trace
        belief = _run(self.objective.definition.score, arrays, settings, self.template.sets, self.template.moves, self.valued,
                      metrics, trace)
        return metrics, belief, trace


def simulate(scenario: Scenario, objective, seed: int, *, trace: bool = False, limits=None) -> RunResult:
    """Run one failure-truncated run of ``scenario.deployments`` deployments.

    Parameters
    ----------
    scenario : Scenario
    objective : str or Objective
        E.g. ``"shannon"``, ``"behavioral(alpha=0.8,eta=2)"``, ``make_objective("risk_penalized", eta=2)``.
    seed : int
        Non-negative; picks the world and the execution draws (common to all methods).
    trace : bool, default False
        Also return the per-deployment trace as an :class:`xarray.Dataset`.
    limits : dict, optional
        Raised limits of what the run may cost, e.g. ``{"deployments": 2e8}``
        (:class:`hazardval.model.limits.Limits`, checked before any work; default: its defaults).

    Returns
    -------
    RunResult
    """
    scenario = check_scenario(scenario, limits)
    chosen = parse_objective(objective)
    seed = check_int("seed", seed, low=0)
    world = make_world(scenario, seed, limits=limits)
    metrics, belief, raw = _Runner(scenario, chosen).run(world, seed, keep_trace=trace, keep_belief=trace)
    n = scenario.grid_size
    return RunResult(
        metrics={name: float(v) for name, v in zip(METRICS, metrics)},
        final_belief=belief.reshape(n, n),
        trace=_trace_dataset(scenario, chosen, seed, world, raw) if trace else None,
        world=world,
    )


def simulate_seeds(scenario: Scenario, objective, seeds, worlds=None, *, limits=None) -> np.ndarray:
    """Metrics of many seeds for one method: a ``(len(seeds), len(METRICS))`` array.

    ``worlds`` (one per seed) may be passed to share world generation across methods;
    ``limits`` are those of :func:`simulate`.
    """
    scenario = check_scenario(scenario, limits)
    chosen = parse_objective(objective)
    seeds = [check_int("seed", s, low=0) for s in seeds]
    if not seeds:
        raise InputError("seeds must not be empty")
    if worlds is not None:
        worlds = list(worlds)
        if len(worlds) != len(seeds):
            raise InputError(f"worlds must hold one World per seed ({len(seeds)}); got {len(worlds)}")
        shape = (scenario.grid_size, scenario.grid_size)
        for world in worlds:
            if not isinstance(world, World) or world.hazards.shape != shape:
                raise InputError(f"worlds must be hazardval Worlds of this scenario's {shape[0]}x{shape[1]} grid")
    runner = _Runner(scenario, chosen)
    if worlds is None:
        worlds = [make_world(scenario, seed, limits=limits) for seed in seeds]
    hazards = frozen(np.stack([world.hazards.ravel() for world in worlds]))
    lethality = worlds[0].lethality.ravel()
    batch = runner.runs_per_call()
    if batch == 0 or any(not np.array_equal(world.lethality.ravel(), lethality) for world in worlds[1:]):
        return np.stack([runner.run(world, seed)[0] for world, seed in zip(worlds, seeds)])
    keys = np.array([scenario.execution_key(seed) for seed in seeds], dtype=np.uint64)
    out = np.empty((len(seeds), len(METRICS)))
    settings, lethality = run_settings(scenario, seeds[0]), frozen(lethality, np.float64)
    for i in range(0, len(seeds), batch):  # each seed's run is the same whatever the batch
        _run_seeds(chosen.definition.score, hazards[i:i + batch], lethality, runner.prior, settings, keys[i:i + batch],
                   runner.template.sets, runner.template.moves, runner.valued, out[i:i + batch])
    return out


def execute_path(scenario: Scenario, world: World, belief, start, actions, seed: int, deployment: int):
    """Execute one action sequence with the draws of ``(scenario, seed, deployment)``.

    The same common random numbers the simulator uses, so two objectives' paths from
    one belief and start can be compared under the same luck (the case study).

    Returns
    -------
    dict
        ``steps`` completed, failure ``cause`` (none, hazard, malfunction, both),
        ``observations`` (list of ``(cell, y)``), ``planned`` (unique cells the path
        would enter), ``observed`` (how many it did), ``belief`` (posterior after it).
    """
    scenario = check_scenario(scenario)
    n = scenario.grid_size
    if not isinstance(world, World) or world.hazards.shape != (n, n):
        raise InputError(f"world must be a hazardval World of this scenario's {n}x{n} grid")
    belief = check_belief_grid(belief)
    if belief.shape != (n, n):
        raise InputError(f"belief must have the scenario's shape ({n}, {n}); got {belief.shape}")
    seed = check_int("seed", seed, low=0)
    deployment = check_int("deployment", deployment, low=0)
    start = check_cell("start", start, n)
    positions, entered = walk(start, actions, n, scenario.connectivity, scenario.allow_stay)
    lethality = np.ascontiguousarray(world.lethality.ravel(), dtype=np.float64)
    flat = belief.ravel().copy()
    state = BeliefState(flat, 1.0 - flat * lethality, np.zeros(n * n))
    arrays = WorldArrays(frozen(world.hazards.ravel()), frozen(lethality), frozen(flat.copy()))
    shannon = bind_objective("shannon")  # the gains it updates are not read here
    observations = np.empty(len(positions), dtype=np.int64)
    steps, cause, observed, _ = _execute_path(
        np.array(positions, dtype=np.int64), start, deployment, arrays, run_settings(scenario, seed), state, shannon,
        np.empty(len(positions) + 1, dtype=np.int64), observations)
    return {
        "steps": int(steps),
        "cause": CAUSES[cause],
        "observations": [(positions[k], int(observations[k])) for k in range(len(positions)) if observations[k] >= 0],
        "planned": len(entered) + (1 if scenario.start_in_path else 0),
        "observed": int(observed),
        "belief": flat.reshape(n, n),
    }


def _trace_dataset(scenario, chosen, seed, world, raw):
    import xarray as xr

    n = scenario.grid_size
    D, H = scenario.deployments, scenario.horizon
    return xr.Dataset(
        {
            "start": (("deployment",), raw.start, {"description": "flat index of the start cell"}),
            "planned_cells": (("deployment", "step"), raw.cells, {"description": "flat index of the cell after each planned step"}),
            "executed_steps": (("deployment",), raw.steps, {"description": "steps completed before failure (H when none)"}),
            "failure_cause": (("deployment",), np.array(CAUSES)[raw.cause], {"description": "none, hazard, malfunction or both"}),
            "observation": (("deployment", "step"), raw.obs, {"description": "observation at the step: 1, 0, or -1 for none"}),
            "planned_information": (("deployment",), raw.info, {"units": "nats"}),
            "planned_risk": (("deployment",), raw.risk, {"description": "R_fail of the chosen path"}),
            "belief": (("deployment", "row", "col"), raw.belief.reshape(D, n, n), {"description": "belief at the start of the deployment"}),
            "hazards": (("row", "col"), world.hazards),
            "lethality": (("row", "col"), world.lethality),
        },
        coords={"deployment": np.arange(D), "step": np.arange(1, H + 1), "row": np.arange(n), "col": np.arange(n)},
        attrs={"objective": chosen.label, "seed": seed, "grid_size": n, "base": list(scenario.base)},
    )
