"""Information and risk layer: entropies, Prelec weighting, information gains, path risks.

Every function takes NumPy arrays, validates them, and dispatches to the scalar kernels
in :mod:`hazardval.model.kernels` (the same kernels the planner and simulator use).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..errors import InputError
from . import kernels as K
from .validation import check_probability_array, check_real
from .validation import check_sensor as _check_sensor


def check_prelec(alpha, beta):
    alpha = check_real("alpha", alpha, low=0.0, low_open=True)
    beta = check_real("beta", beta, low=0.0, low_open=True)
    return alpha, beta


@njit(cache=True)
def _map_entropy(q, behavioral, alpha, beta, out):
    for i in range(q.size):
        out[i] = K.cell_entropy(q[i], behavioral, alpha, beta)


@njit(cache=True)
def _map_prelec(p, alpha, beta, out):
    for i in range(p.size):
        out[i] = K.prelec(p[i], alpha, beta)


@njit(cache=True)
def cell_gains(belief, p_tp, p_fp, behavioral, alpha, beta, out):
    """Per-cell expected information gain into ``out`` (the planner's gain table)."""
    for i in range(belief.size):
        out[i] = K.expected_gain(belief[i], p_tp, p_fp, behavioral, alpha, beta)


def _apply(kernel, name, q, *args):
    q = check_probability_array(name, q)
    out = np.empty(q.size)
    kernel(np.ascontiguousarray(q).ravel(), *args, out)
    return out.reshape(q.shape) if q.ndim else float(out[0])


def shannon_entropy(q):
    """Binary Shannon entropy ``H_S(q) = -q log q - (1-q) log(1-q)`` in nats (eq. binary_entropy)."""
    return _apply(_map_entropy, "q", q, False, 1.0, 1.0)


def prelec_weight(p, alpha, beta=1.0):
    """Prelec weighting ``w_{alpha,beta}(p) = exp(-beta (-log p)^alpha)`` (sec. 4.1).

    ``w(0) = 0``, ``w(1) = 1``; at ``alpha = beta = 1`` it is the identity exactly.
    ``alpha < 1`` overweights small probabilities; the fixed point at ``beta = 1`` is ``1/e``.
    """
    alpha, beta = check_prelec(alpha, beta)
    return _apply(_map_prelec, "p", p, alpha, beta)


def behavioral_entropy(q, alpha, beta=1.0):
    """Binary Behavioral entropy ``H_{B,alpha}(q)`` of the Prelec-weighted probabilities (eq. binary_weighted_probs)."""
    alpha, beta = check_prelec(alpha, beta)
    return _apply(_map_entropy, "q", q, True, alpha, beta)


def shannon_information_gain(belief, p_tp=0.9, p_fp=0.05):
    """Expected Shannon entropy reduction of each cell from one observation (eq. shannon_ig per cell)."""
    p_tp, p_fp = _check_sensor(p_tp, p_fp)
    return _apply(cell_gains, "belief", belief, p_tp, p_fp, False, 1.0, 1.0)


def behavioral_information_gain(belief, alpha, beta=1.0, p_tp=0.9, p_fp=0.05):
    """Expected Behavioral entropy reduction of each cell from one observation (eq. behavioral_ig per cell)."""
    alpha, beta = check_prelec(alpha, beta)
    p_tp, p_fp = _check_sensor(p_tp, p_fp)
    return _apply(cell_gains, "belief", belief, p_tp, p_fp, True, alpha, beta)


def _cells(cells, size):
    cells = np.unique(np.asarray(cells, dtype=np.int64).ravel())
    if cells.size and (cells.min() < 0 or cells.max() >= size):
        raise InputError(f"cells must be flat cell indices in [0, {size}); got {cells.tolist()}")
    return cells


def path_information(gains, cells):
    """Information of a path: the sum of per-cell gains over its unique entered cells."""
    gains = np.asarray(gains, dtype=np.float64).ravel()
    return float(gains[_cells(cells, gains.size)].sum())


def _belief_and_lethality(belief, lethality):
    belief = check_probability_array("belief", belief)
    lethality = broadcast_lethality(lethality, belief.shape)
    return belief.ravel(), lethality.ravel()


def broadcast_lethality(lethality, shape) -> np.ndarray:
    """``lethality`` as an array of ``shape``: a scalar, or an array of exactly that shape."""
    lethality = check_probability_array("lethality", lethality)
    if lethality.ndim == 0:
        return np.full(shape, float(lethality))
    if lethality.shape != tuple(shape):
        raise InputError(f"lethality must be a scalar or an array of shape {tuple(shape)}; got shape {lethality.shape}")
    return lethality


def exposure_risk(belief, lethality, cells):
    """Additive expected exposure ``R_exp = sum_c b(c) l(c)`` over unique entered cells (eq. exposure_risk)."""
    belief, lethality = _belief_and_lethality(belief, lethality)
    cells = _cells(cells, belief.size)
    return float(np.sum(belief[cells] * lethality[cells]))


def failure_risk(belief, lethality, cells):
    """Path failure probability ``R_fail = 1 - prod_c (1 - b(c) l(c))`` over unique entered cells (eq. failure_risk)."""
    belief, lethality = _belief_and_lethality(belief, lethality)
    cells = _cells(cells, belief.size)
    return float(1.0 - np.prod(1.0 - belief[cells] * lethality[cells]))
