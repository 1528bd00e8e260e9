"""A straightforward vectorised NumPy implementation of the same model.

It enumerates every action sequence at every decision and recomputes every cell's gain
from the belief, with no template, pruning or caching. It is the baseline the
benchmark measures the numba kernels against, and the tests check that both agree.
"""

from __future__ import annotations

import itertools

import numpy as np

from .errors import InputError
from .model.kernels import STREAM_HAZARD, STREAM_MALFUNCTION, STREAM_OBSERVATION, counter_uniform
from .model.planner import TIE_TOLERANCE, action_offsets
from .model.scenario import READINGS
from .model.world import make_world


def _entropy(q):
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -q * np.log(q) - (1 - q) * np.log(1 - q)
    return np.where((q <= 0) | (q >= 1), 0.0, h)


def _prelec(p, alpha, beta):
    if alpha == 1.0 and beta == 1.0:
        return p
    with np.errstate(divide="ignore"):
        w = np.exp(-beta * (-np.log(np.clip(p, 1e-300, 1.0))) ** alpha)
    return np.where(p <= 0, 0.0, np.where(p >= 1, 1.0, w))


def _entropy_of(q, behavioral, alpha, beta):
    if not behavioral or (alpha == 1.0 and beta == 1.0):
        return _entropy(q)
    wh, ws = _prelec(q, alpha, beta), _prelec(1 - q, alpha, beta)
    return _entropy(wh / (wh + ws))


def gains(belief, p_tp, p_fp, behavioral=False, alpha=1.0, beta=1.0):
    """Per-cell expected entropy reduction, vectorised."""
    p1 = belief * p_tp + (1 - belief) * p_fp
    with np.errstate(divide="ignore", invalid="ignore"):
        q1 = np.where(p1 > 0, belief * p_tp / p1, belief)
        q0 = np.where(p1 < 1, belief * (1 - p_tp) / (1 - p1), belief)
    return _entropy_of(belief, behavioral, alpha, beta) - (
        p1 * _entropy_of(q1, behavioral, alpha, beta) + (1 - p1) * _entropy_of(q0, behavioral, alpha, beta)
    )


def objective_values(objective, information, risk):
    name, p = objective.family, dict(objective.params)
    if name == "shannon":
        return information
    if name == "risk_penalized":
        return information - p["eta"] * risk
    if name == "chance_constrained":
        return np.where(risk <= p["delta"], information, -np.inf)
    if name == "behavioral":
        return information - p["eta"] * _prelec(risk, p["alpha"], p["beta"])
    raise InputError(f"objective must be one the reference implements; got {name!r}")


class Paths:
    """Every action sequence of one horizon, as cumulative offsets (lexicographic order)."""

    def __init__(self, horizon, connectivity):
        moves = action_offsets(connectivity)
        sequences = np.array(list(itertools.product(range(moves.shape[0]), repeat=horizon)))
        self.actions = sequences
        self.offsets = np.cumsum(moves[sequences], axis=1)  # (P, H, 2)
        self.horizon = horizon

    def choose(self, start, n, gain, survival, objective):
        r = start // n + self.offsets[..., 0]
        c = start % n + self.offsets[..., 1]
        valid = np.all((r >= 0) & (r < n) & (c >= 0) & (c < n), axis=1)
        cells = np.where(valid[:, None], r * n + c, 0)
        # A step enters a new cell when it differs from the start and every earlier step.
        earlier = np.tril(np.ones((self.horizon, self.horizon), dtype=bool), -1)
        repeat = np.any((cells[:, :, None] == cells[:, None, :]) & earlier[None], axis=2)
        new = (cells != start) & ~repeat
        information = np.sum(np.where(new, gain[cells], 0.0), axis=1)
        risk = 1.0 - np.prod(np.where(new, survival[cells], 1.0), axis=1)
        values = np.where(valid, objective_values(objective, information, risk), -np.inf)
        best = np.flatnonzero(values >= values.max() - TIE_TOLERANCE)[0]
        return cells[best], new[best], information[best], risk[best]


def simulate(scenario, objective, seed, paths=None):
    """Metrics of one run (the order of :data:`hazardval.model.execution.METRICS`), SPEC readings only."""
    changed = [name for name, (default, _) in READINGS.items() if getattr(scenario, name) != default]
    if changed:
        raise InputError(f"{changed[0]} must be at its SPEC default for the NumPy reference (it implements the "
                             "SPEC's readings only; tests/naive.py implements all of them)")
    n, H = scenario.grid_size, scenario.horizon
    world = make_world(scenario, seed)
    paths = paths or Paths(H, scenario.connectivity)
    hazards = world.hazards.ravel()
    lethality = world.lethality.ravel()
    prior = scenario.prior_map.ravel()
    belief = prior.copy()
    key = scenario.execution_key(seed)
    behavioral, alpha, beta = objective.gain_kind
    base = scenario.base_cell
    metrics = np.zeros(10)
    position = base
    for d in range(scenario.deployments):
        gain = gains(belief, scenario.p_tp, scenario.p_fp, behavioral, alpha, beta)
        cells, new, _, risk = paths.choose(position, n, gain, 1.0 - belief * lethality, objective)
        metrics[1] += risk
        metrics[2] += 1.0 - (1.0 - risk) * (1.0 - scenario.malfunction) ** H
        metrics[9] += new.sum()
        metrics[6] += not new.any()
        lost = False
        for k in range(H):
            cell = cells[k]
            broke = counter_uniform(key, d, k, STREAM_MALFUNCTION) < scenario.malfunction
            struck = new[k] and hazards[cell] and counter_uniform(key, d, k, STREAM_HAZARD) < lethality[cell]
            if broke or struck:
                metrics[3] += 1
                metrics[4] += struck
                metrics[5] += broke
                lost = True
                break
            if new[k]:
                y = counter_uniform(key, d, k, STREAM_OBSERVATION) < (scenario.p_tp if hazards[cell] else scenario.p_fp)
                like1, like0 = (scenario.p_tp, scenario.p_fp) if y else (1 - scenario.p_tp, 1 - scenario.p_fp)
                b = belief[cell]
                belief[cell] = b * like1 / (b * like1 + (1 - b) * like0)
                metrics[8] += 1
            metrics[7] = max(metrics[7], abs(cell // n - base // n) + abs(cell % n - base % n))
        position = base if lost else cells[-1]
    metrics[0] = _entropy(prior).sum() - _entropy(belief).sum()
    return metrics
