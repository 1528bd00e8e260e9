"""World layer: hazard structures and seeded hazard maps.

A world is a set of exactly ``round(density * n * n)`` hazard cells drawn without
replacement from a structure-specific weight map (or, with ``hazard_count='bernoulli'``,
each cell a hazard with a probability proportional to that weight), plus a per-cell
lethality map.
Draws use the counter-based generator keyed by :meth:`Scenario.world_key`, so a world
depends on the world parameters and the seed only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .kernels import counter_uniform
from .validation import check_int
from .scenario import Scenario, check_scenario, protected_cells


@dataclass(frozen=True)
class World:
    """A drawn world.

    Attributes
    ----------
    hazards : (n, n) bool array
        Latent hazard states ``Z_c``.
    lethality : (n, n) float array
        Per-cell lethality ``l(c)``.
    weights : (n, n) float array
        The structure's weight map the hazards were drawn from (0 where not allowed).
    base : tuple of int
        The base cell.
    """

    hazards: np.ndarray
    lethality: np.ndarray
    weights: np.ndarray
    base: tuple


def manhattan_distance(grid_size: int, base: tuple) -> np.ndarray:
    """(n, n) array of Manhattan distances from ``base``."""
    rows, cols = np.indices((grid_size, grid_size))
    return np.abs(rows - base[0]) + np.abs(cols - base[1])


def structure_weights(scenario: Scenario, seed: int) -> np.ndarray:
    """The structure's (unnormalised) weight map over admissible cells.

    ``clustered``: a sum of ``n_clusters`` Gaussian blobs with centres drawn uniformly
    over the cells; ``frontier``: a Gaussian band in Manhattan distance around
    ``frontier_radius``; ``uniform``: constant; ``gradient``: ``distance ** gradient_power``.
    Cells that may not hold a hazard (base and its 4-neighbours) get weight 0; every
    admissible cell gets a strictly positive weight (a tiny floor) so the hazard count
    is always exact.
    """
    seed = check_int("seed", seed, low=0)
    n = scenario.grid_size
    key = scenario.world_key(seed)
    distance = manhattan_distance(n, scenario.base).astype(np.float64)
    if scenario.structure == "clustered":
        rows, cols = np.indices((n, n))
        weights = np.zeros((n, n))
        for j in range(scenario.n_clusters):
            centre = int(counter_uniform(key, 1, j, 0) * n * n)
            cr, cc = divmod(centre, n)
            weights += np.exp(-((rows - cr) ** 2 + (cols - cc) ** 2) / (2.0 * scenario.cluster_sigma**2))
    elif scenario.structure == "frontier":
        radius = scenario.effective_frontier_radius
        weights = np.exp(-((distance - radius) ** 2) / (2.0 * scenario.frontier_width**2))
    elif scenario.structure == "uniform":
        weights = np.ones((n, n))
    else:  # gradient
        weights = distance**scenario.gradient_power
    weights = np.maximum(weights, 1e-12 * max(weights.max(), 1.0))
    for cell in protected_cells(n, scenario.base, scenario.protected):
        weights[cell] = 0.0
    return weights


def hazard_probabilities(weights: np.ndarray, expected: int) -> np.ndarray:
    """Per-cell hazard probabilities proportional to ``weights`` that sum to ``expected``.

    Probabilities are capped at 1 and the rest rescaled (water filling), so the expected
    hazard count equals the exact count of ``hazard_count='exact'``.
    """
    p = np.zeros_like(weights, dtype=np.float64)
    free = weights > 0
    remaining = float(expected)
    while remaining > 0 and free.any():
        p[free] = weights[free] * (remaining / weights[free].sum())
        over = free & (p >= 1.0)
        if not over.any():
            break
        p[over] = 1.0
        free &= ~over
        remaining = expected - float(p[~free & (weights > 0)].sum())
    return p


@njit(cache=True)
def _bernoulli_hazards(probabilities, key):
    chosen = np.zeros(probabilities.size, dtype=np.bool_)
    for c in range(probabilities.size):
        if probabilities[c] > 0.0:
            chosen[c] = counter_uniform(key, 3, c, 0) < probabilities[c]
    return chosen


@njit(cache=True)
def _weighted_sample_without_replacement(weights, count, key):
    # Efraimidis-Spirakis: keep the `count` largest keys log(u) / w.
    scores = np.full(weights.size, -np.inf)
    for c in range(weights.size):
        if weights[c] > 0.0:
            u = counter_uniform(key, 2, c, 0)
            scores[c] = np.log(max(u, 1e-300)) / weights[c]
    order = np.argsort(-scores, kind="mergesort")
    chosen = np.zeros(weights.size, dtype=np.bool_)
    for i in range(count):
        chosen[order[i]] = True
    return chosen


def make_world(scenario: Scenario, seed: int, *, limits=None) -> World:
    """Draw the world of ``(scenario, seed)``.

    Parameters
    ----------
    scenario : Scenario
    seed : int
        Non-negative seed; the same ``(scenario, seed)`` always gives the same world.
    limits : dict, optional
        Raised limits of what the scenario may cost (:class:`hazardval.model.limits.Limits`,
        checked before any array is made; default: its defaults).

    Returns
    -------
    World
    """
    weights = structure_weights(check_scenario(scenario, limits), seed)
    n = scenario.grid_size
    key = scenario.world_key(seed)
    if scenario.hazard_count == "exact":
        chosen = _weighted_sample_without_replacement(weights.ravel(), scenario.n_hazards, key)
    else:
        chosen = _bernoulli_hazards(hazard_probabilities(weights.ravel(), scenario.n_hazards), key)
    return World(
        hazards=chosen.reshape(n, n),
        lethality=scenario.lethality_map,
        weights=weights,
        base=scenario.base,
    )
