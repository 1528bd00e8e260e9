"""Execution layer: failure-truncated deployments and the per-run metrics.

A run is ``deployments`` deployments. Each plans from the robot's position with the
exact planner, then executes the chosen path step by step. At every step a malfunction
happens with probability ``malfunction``; on the first entry of a cell in this path, a
hazard cell destroys the robot with probability ``l(c)``. Both may strike at once (one
loss, counted under both causes). A failure stops the deployment: the cell where it
happened yields no observation and the next deployment starts from the base with a new
robot; the belief is kept. After a completed path the next deployment starts at its end.

Common random numbers: the three uniforms of a step (malfunction, hazard, observation)
depend only on ``(scenario, seed, deployment, step)``, so every method meets the same
world and the same luck.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, types

from ..errors import HazardvalError
from . import kernels as K
from .validation import check_belief_grid, check_cell, check_int
from .objectives import SCORE_TYPE, Method, parse_method
from .planner import _F, _I, _I2, _plan, action_offsets, path_template, penalty_table
from .scenario import Scenario, check_scenario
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


@njit(cache=True)
def _execute_path(cells, position, deployment, hazards, lethality, n, base, key, malfunction, p_tp, p_fp,
                  belief, survival, gains, behavioral, alpha, beta, entered, observations):
    """Execute one planned path (``cells`` after each step) with the deployment's draws.

    Updates ``belief``, ``survival`` and ``gains`` of observed cells in place and writes
    ``observations`` per step (1, 0, or -1 for none). Returns ``(steps completed, cause,
    cells observed, farthest Manhattan distance from the base reached alive)``.
    """
    n_seen = 0
    farthest = 0
    for k in range(cells.size):
        observations[k] = -1
    for k in range(cells.size):
        cell = cells[k]
        new = cell != position
        for i in range(n_seen):
            if entered[i] == cell:
                new = False
        broke = K.counter_uniform(key, deployment, k, K.STREAM_MALFUNCTION) < malfunction
        struck = new and hazards[cell] and K.counter_uniform(key, deployment, k, K.STREAM_HAZARD) < lethality[cell]
        if broke or struck:
            cause = CAUSE_BOTH if (broke and struck) else (CAUSE_HAZARD if struck else CAUSE_MALFUNCTION)
            return k, cause, n_seen, farthest
        if new:
            entered[n_seen] = cell
            n_seen += 1
            rate = p_tp if hazards[cell] else p_fp
            y = K.counter_uniform(key, deployment, k, K.STREAM_OBSERVATION) < rate
            observations[k] = 1 if y else 0
            belief[cell] = K.posterior(belief[cell], y, p_tp, p_fp)
            survival[cell] = 1.0 - belief[cell] * lethality[cell]
            gains[cell] = K.expected_gain(belief[cell], p_tp, p_fp, behavioral, alpha, beta)
        distance = abs(cell // n - base // n) + abs(cell % n - base % n)
        if distance > farthest:
            farthest = distance
    return cells.size, CAUSE_NONE, n_seen, farthest


_RUN_SIGNATURE = _F(
    types.boolean[::1], _F, _F, types.int64, types.int64, types.float64, types.float64, types.float64,
    types.int64, types.int64, types.uint64,
    _I2, _I, _I2, _I, _I, types.boolean, types.float64, types.float64, SCORE_TYPE, _F, _F,
    _F, _I2, _I, _I, _I2, _F, _F, _I, types.float64[:, ::1], types.boolean,
)


@njit(_RUN_SIGNATURE, cache=True)
def _run(hazards, lethality, prior, n, base, p_tp, p_fp, malfunction, deployments, horizon, key,
         moves, parent, offset, rank, size, behavioral, alpha, beta, score, params, penalty,
         metrics, trace_cells, trace_steps, trace_cause, trace_obs, trace_info, trace_risk, trace_start,
         trace_belief, keep_belief):
    n_cells = n * n
    n_actions = moves.shape[0]
    belief = prior.copy()
    survival = np.empty(n_cells)
    gains = np.empty(n_cells)
    for c in range(n_cells):
        survival[c] = 1.0 - belief[c] * lethality[c]
    # Gains depend on the belief value only; priors are mostly one value, so reuse the
    # gain of the first cell or of the previous cell when the value repeats.
    for c in range(n_cells):
        if c > 0 and belief[c] == belief[0]:
            gains[c] = gains[0]
        elif c > 0 and belief[c] == belief[c - 1]:
            gains[c] = gains[c - 1]
        else:
            gains[c] = K.expected_gain(belief[c], p_tp, p_fp, behavioral, alpha, beta)
    n_sets = parent.size
    info = np.empty(n_sets)
    alive = np.empty(n_sets)
    value = np.empty(n_sets)
    digits = np.empty(horizon, dtype=np.int64)
    entered = np.empty(horizon, dtype=np.int64)
    malfunction_survival = (1.0 - malfunction) ** horizon
    for m in range(metrics.size):
        metrics[m] = 0.0
    position = base
    for d in range(deployments):
        if keep_belief:
            trace_belief[d, :] = belief
        trace_start[d] = position
        start_r = position // n
        start_c = position % n
        node = _plan(gains, survival, n, start_r, start_c, parent, offset, rank, score, params, penalty,
                     info, alive, value)
        risk = 1.0 - alive[node]
        metrics[_HAZARD_RISK] += risk
        metrics[_TOTAL_RISK] += 1.0 - (1.0 - risk) * malfunction_survival
        trace_info[d] = info[node]
        trace_risk[d] = risk
        code = rank[node]
        for k in range(horizon - 1, -1, -1):
            digits[k] = code % n_actions
            code //= n_actions
        # The cell after each planned step; the set's size is the planned observations.
        r = start_r
        c = start_c
        for k in range(horizon):
            r += moves[digits[k], 0]
            c += moves[digits[k], 1]
            trace_cells[d, k] = r * n + c
        metrics[_PLANNED] += size[node]
        if size[node] == 0:
            metrics[_NOOPS] += 1.0
        # Execute step by step.
        steps, cause, observed, farthest = _execute_path(
            trace_cells[d], position, d, hazards, lethality, n, base, key, malfunction, p_tp, p_fp,
            belief, survival, gains, behavioral, alpha, beta, entered, trace_obs[d])
        trace_steps[d] = steps
        trace_cause[d] = cause
        lost = cause != CAUSE_NONE
        if lost:
            metrics[_LOSSES] += 1.0
            metrics[_HAZARD_LOSSES] += cause == CAUSE_HAZARD or cause == CAUSE_BOTH
            metrics[_MALFUNCTION_LOSSES] += cause == CAUSE_MALFUNCTION or cause == CAUSE_BOTH
        metrics[_OBSERVATIONS] += observed
        metrics[_DISTANCE] = max(metrics[_DISTANCE], farthest)
        position = base if lost else trace_cells[d, horizon - 1]
    entropy = 0.0
    for c in range(n_cells):
        entropy += K.binary_entropy(prior[c]) - K.binary_entropy(belief[c])
    metrics[_ENTROPY] = entropy
    return belief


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


class _Runner:
    """Prepared arrays of one (scenario, method): runs seeds with no per-call set-up."""

    def __init__(self, scenario: Scenario, chosen: Method):
        self.scenario = scenario
        self.method = chosen
        self.template = path_template(scenario.horizon, scenario.connectivity)
        self.moves = action_offsets(scenario.connectivity)
        self.prior = scenario.prior_map.ravel()
        self.behavioral, self.alpha, self.beta = chosen.gain_kind
        self.params = chosen.param_array
        self.penalty = penalty_table(chosen)

    def run(self, world: World, seed: int, *, keep_belief=False):
        s = self.scenario
        D, H, N = s.deployments, s.horizon, s.n_cells
        metrics = np.empty(len(METRICS))
        trace = dict(
            cells=np.empty((D, H), dtype=np.int64),
            steps=np.empty(D, dtype=np.int64),
            cause=np.empty(D, dtype=np.int64),
            obs=np.empty((D, H), dtype=np.int64),
            info=np.empty(D),
            risk=np.empty(D),
            start=np.empty(D, dtype=np.int64),
            belief=np.empty((D if keep_belief else 1, N)),
        )
        belief = _run(
            world.hazards.ravel(), world.lethality.ravel(), self.prior, s.grid_size, s.base_cell,
            s.p_tp, s.p_fp, s.malfunction, D, H, s.execution_key(seed),
            self.moves, self.template.parent, self.template.offset, self.template.rank, self.template.size,
            self.behavioral, self.alpha, self.beta, self.method.spec.score, self.params, self.penalty,
            metrics, trace["cells"], trace["steps"], trace["cause"], trace["obs"], trace["info"],
            trace["risk"], trace["start"], trace["belief"], keep_belief,
        )
        return metrics, belief, trace


def simulate(scenario: Scenario, objective, seed: int, *, trace: bool = False) -> RunResult:
    """Run one failure-truncated run of ``scenario.deployments`` deployments.

    Parameters
    ----------
    scenario : Scenario
    objective : str or Method
        E.g. ``"shannon"``, ``"behavioral(alpha=0.8,eta=2)"``, ``method("risk_penalized", eta=2)``.
    seed : int
        Non-negative; picks the world and the execution draws (common to all methods).
    trace : bool, default False
        Also return the per-deployment trace as an :class:`xarray.Dataset`.

    Returns
    -------
    RunResult
    """
    scenario = check_scenario(scenario)
    chosen = parse_method(objective)
    seed = check_int("seed", seed, low=0)
    world = make_world(scenario, seed)
    metrics, belief, raw = _Runner(scenario, chosen).run(world, seed, keep_belief=trace)
    n = scenario.grid_size
    return RunResult(
        metrics={name: float(v) for name, v in zip(METRICS, metrics)},
        final_belief=belief.reshape(n, n),
        trace=_trace_dataset(scenario, chosen, seed, world, raw) if trace else None,
        world=world,
    )


def simulate_seeds(scenario: Scenario, objective, seeds, worlds=None) -> np.ndarray:
    """Metrics of many seeds for one method: a ``(len(seeds), len(METRICS))`` array.

    ``worlds`` (one per seed) may be passed to share world generation across methods.
    """
    scenario = check_scenario(scenario)
    chosen = parse_method(objective)
    seeds = [check_int("seed", s, low=0) for s in seeds]
    if not seeds:
        raise HazardvalError("seeds must not be empty")
    if worlds is not None:
        worlds = list(worlds)
        if len(worlds) != len(seeds):
            raise HazardvalError(f"worlds must hold one World per seed ({len(seeds)}); got {len(worlds)}")
        shape = (scenario.grid_size, scenario.grid_size)
        for world in worlds:
            if not isinstance(world, World) or world.hazards.shape != shape:
                raise HazardvalError(f"worlds must be hazardval Worlds of this scenario's {shape[0]}x{shape[1]} grid")
    runner = _Runner(scenario, chosen)
    out = np.empty((len(seeds), len(METRICS)))
    for i, seed in enumerate(seeds):
        world = worlds[i] if worlds is not None else make_world(scenario, seed)
        out[i] = runner.run(world, seed)[0]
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
    from .planner import walk

    scenario = check_scenario(scenario)
    n = scenario.grid_size
    if not isinstance(world, World) or world.hazards.shape != (n, n):
        raise HazardvalError(f"world must be a hazardval World of this scenario's {n}x{n} grid")
    belief = check_belief_grid(belief)
    if belief.shape != (n, n):
        raise HazardvalError(f"belief must have the scenario's shape ({n}, {n}); got {belief.shape}")
    seed = check_int("seed", seed, low=0)
    deployment = check_int("deployment", deployment, low=0)
    start = check_cell("start", start, n)
    positions, entered = walk(start, actions, n, scenario.connectivity)
    belief = belief.ravel().copy()
    lethality = world.lethality.ravel()
    survival = 1.0 - belief * lethality
    gains = np.zeros(n * n)
    observations = np.empty(len(positions), dtype=np.int64)
    steps, cause, observed, _ = _execute_path(
        np.array(positions, dtype=np.int64), start, deployment, world.hazards.ravel(), lethality, n, scenario.base_cell,
        scenario.execution_key(seed), scenario.malfunction, scenario.p_tp, scenario.p_fp,
        belief, survival, gains, False, 1.0, 1.0, np.empty(len(positions), dtype=np.int64), observations)
    return {
        "steps": int(steps),
        "cause": CAUSES[cause],
        "observations": [(positions[k], int(observations[k])) for k in range(len(positions)) if observations[k] >= 0],
        "planned": len(entered),
        "observed": int(observed),
        "belief": belief.reshape(n, n),
    }


def _trace_dataset(scenario, chosen, seed, world, raw):
    import xarray as xr

    n = scenario.grid_size
    D, H = scenario.deployments, scenario.horizon
    return xr.Dataset(
        {
            "start": (("deployment",), raw["start"], {"description": "flat index of the start cell"}),
            "planned_cells": (("deployment", "step"), raw["cells"], {"description": "flat index of the cell after each planned step"}),
            "executed_steps": (("deployment",), raw["steps"], {"description": "steps completed before failure (H when none)"}),
            "failure_cause": (("deployment",), np.array(CAUSES)[raw["cause"]], {"description": "none, hazard, malfunction or both"}),
            "observation": (("deployment", "step"), raw["obs"], {"description": "observation at the step: 1, 0, or -1 for none"}),
            "planned_information": (("deployment",), raw["info"], {"units": "nats"}),
            "planned_risk": (("deployment",), raw["risk"], {"description": "R_fail of the chosen path"}),
            "belief": (("deployment", "row", "col"), raw["belief"].reshape(D, n, n), {"description": "belief at the start of the deployment"}),
            "hazards": (("row", "col"), world.hazards),
            "lethality": (("row", "col"), world.lethality),
        },
        coords={"deployment": np.arange(D), "step": np.arange(1, H + 1), "row": np.arange(n), "col": np.arange(n)},
        attrs={"method": chosen.label, "seed": seed, "grid_size": n, "base": list(scenario.base)},
    )
