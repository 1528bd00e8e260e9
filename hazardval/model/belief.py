"""Sensing and belief layer: the noisy binary sensor and the exact Bayes update."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..errors import InputError
from .kernels import posterior
from .validation import check_probability_array
from .validation import check_sensor as _check_sensor


@njit(cache=True)
def _update(belief, observation, p_tp, p_fp, out):
    for i in range(belief.size):
        out[i] = posterior(belief[i], observation[i], p_tp, p_fp)


def bayes_update(belief, observation, p_tp=0.9, p_fp=0.05):
    """Posterior hazard marginals after one binary observation per cell (eq. belief_update).

    Parameters
    ----------
    belief : array_like of float
        Prior marginals ``b(c) = P(Z_c = 1)``, each in [0, 1].
    observation : array_like of bool
        Observations ``Y_c`` (same shape as ``belief``).
    p_tp, p_fp : float
        ``P(Y=1 | Z=1)`` and ``P(Y=1 | Z=0)``, with ``p_fp < p_tp``.

    Returns
    -------
    ndarray
        ``b' = b p(y|1) / (b p(y|1) + (1 - b) p(y|0))`` cell by cell.
    """
    p_tp, p_fp = _check_sensor(p_tp, p_fp)
    belief = check_probability_array("belief", belief)
    observation = np.asarray(observation)
    if observation.shape != belief.shape or observation.dtype.kind not in "biu":
        raise InputError(f"observation must be a bool array of shape {belief.shape}; got {observation.dtype} {observation.shape}")
    out = np.empty(belief.size)
    _update(belief.ravel(), observation.astype(np.bool_).ravel(), p_tp, p_fp, out)
    return out.reshape(belief.shape)


def observation_probability(belief, p_tp=0.9, p_fp=0.05):
    """Predictive ``P(Y_c = 1) = b p_tp + (1 - b) p_fp`` per cell."""
    p_tp, p_fp = _check_sensor(p_tp, p_fp)
    belief = check_probability_array("belief", belief)
    return belief * p_tp + (1.0 - belief) * p_fp
