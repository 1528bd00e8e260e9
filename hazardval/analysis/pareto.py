"""The two rules every frontier of the book uses, on plain arrays.

* :func:`nondominated_mask`: the upper-left Pareto set (more information, less risk),
  used by the theory chapter's path tables, the sweeps' frontiers
  (:mod:`hazardval.analysis.frontier`) and the claims (:mod:`hazardval.analysis.claims`).
* :func:`degenerate_mask`: the paper's sec. 6.2 degeneracy rule on means.
"""

from __future__ import annotations

import numpy as np


def nondominated_mask(information, risk, ok=None):
    """True where no other ``ok`` point, along the last axis, dominates.

    Point ``j`` dominates point ``i`` when ``information[j] >= information[i]`` and
    ``risk[j] <= risk[i]`` with one of the two strict, so equal points never dominate
    each other (duplicates are all kept). Points that are not ``ok`` dominate nothing
    and are never on the set. Every leading axis is an independent set.

    Parameters
    ----------
    information, risk : array_like
        The same shape; the last axis holds the competing points.
    ok : array_like of bool, optional
        The eligible points (default: all).

    Returns
    -------
    numpy.ndarray of bool
    """
    information, risk = np.asarray(information, dtype=np.float64), np.asarray(risk, dtype=np.float64)
    ok = np.ones(information.shape, dtype=bool) if ok is None else np.asarray(ok, dtype=bool)
    dominated = np.zeros(information.shape, dtype=bool)
    # One competitor at a time: memory stays the size of the input (path tables hold thousands of rows).
    for j in range(information.shape[-1]):
        gain_j, risk_j = information[..., j:j + 1], risk[..., j:j + 1]
        dominated |= (ok[..., j:j + 1] & (gain_j >= information) & (risk_j <= risk)
                      & ((gain_j > information) | (risk_j < risk)))
    return ok & ~dominated


def degenerate_mask(entropy_reduction, max_distance, noop_fraction, thresholds):
    """The sec. 6.2 rule on means: near-zero exploration, near-base behaviour or mostly no-ops.

    ``thresholds`` holds ``min_entropy_reduction``, ``min_max_distance`` and
    ``max_noop_fraction`` (:func:`hazardval.analysis.frontier.degeneracy_thresholds`).
    Works on numpy arrays and xarray objects alike.
    """
    return ((entropy_reduction < thresholds["min_entropy_reduction"])
            | (max_distance < thresholds["min_max_distance"])
            | (noop_fraction > thresholds["max_noop_fraction"]))
