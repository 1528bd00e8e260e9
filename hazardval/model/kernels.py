"""Shared numba kernels: counter-based random numbers and the per-cell model.

Everything here is scalar and ``@njit``; the public, validating wrappers live in
``world``, ``belief`` and ``information``. Random numbers are counter based
(splitmix64 of an explicit key and counters), so a draw depends only on what it is
for, never on the order in which runs are scheduled.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numba import config, njit, types

if config.DISABLE_JIT:
    # As plain Python (NUMBA_DISABLE_JIT=1) the uint64 arithmetic of splitmix64 runs on NumPy
    # scalars, which warn on the wrap-around that the hash relies on; compiled, it is silent.
    warnings.filterwarnings("ignore", message="overflow encountered in scalar", category=RuntimeWarning,
                            module=__name__)

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_TWO_POW_53_INV = 1.0 / 9007199254740992.0

# Streams of the execution draws at one (deployment, step).
STREAM_MALFUNCTION = 0
STREAM_HAZARD = 1
STREAM_OBSERVATION = 2
# Draws at the start cell, when the path's visited set holds its start (step 0).
STREAM_START_HAZARD = 3
STREAM_START_OBSERVATION = 4


@njit(cache=True, inline="always")
def splitmix64(x):
    """The splitmix64 finaliser: a bijective, well-mixed map of a uint64."""
    z = x + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def counter_uniform(key, a, b, c):
    """Uniform in [0, 1) that depends only on ``(key, a, b, c)``."""
    z = splitmix64(np.uint64(key) ^ splitmix64(np.uint64(a)))
    z = splitmix64(z ^ splitmix64(np.uint64(b) + np.uint64(0x632BE59BD9B4E019)))
    z = splitmix64(z ^ splitmix64(np.uint64(c) + np.uint64(0x8CB92BA72F3D8DD7)))
    return float(z >> np.uint64(11)) * _TWO_POW_53_INV


@njit(cache=True)
def binary_entropy(q):
    """Shannon entropy of a Bernoulli(q) in nats, with 0 log 0 = 0 (eq. binary_entropy)."""
    if q <= 0.0 or q >= 1.0:
        return 0.0
    return -q * math.log(q) - (1.0 - q) * math.log(1.0 - q)


@njit(cache=True)
def prelec(p, alpha, beta):
    """Prelec weight exp(-beta (-log p)^alpha), w(0)=0, w(1)=1, the identity at alpha=beta=1."""
    if alpha == 1.0 and beta == 1.0:
        return p
    if p <= 0.0:
        return 0.0
    if p >= 1.0:
        return 1.0
    return math.exp(-beta * (-math.log(p)) ** alpha)


@njit(cache=True)
def behavioral_entropy(q, alpha, beta):
    """Binary Behavioral entropy H_B of a Bernoulli(q) (eq. binary_weighted_probs)."""
    if alpha == 1.0 and beta == 1.0:
        # The weighted probabilities are q itself; take Shannon's path so that
        # alpha = 1 reproduces Shannon bit for bit.
        return binary_entropy(q)
    w_hazard = prelec(q, alpha, beta)
    w_safe = prelec(1.0 - q, alpha, beta)
    total = w_hazard + w_safe
    if total <= 0.0:
        return 0.0
    return binary_entropy(w_hazard / total)


@njit(cache=True)
def cell_entropy(q, behavioral, alpha, beta):
    if behavioral:
        return behavioral_entropy(q, alpha, beta)
    return binary_entropy(q)


@njit(cache=True)
def posterior(q, y, p_tp, p_fp):
    """Exact Bayes update of a Bernoulli hazard marginal after observation y (eq. belief_update)."""
    if y:
        num = q * p_tp
        den = num + (1.0 - q) * p_fp
    else:
        num = q * (1.0 - p_tp)
        den = num + (1.0 - q) * (1.0 - p_fp)
    if den <= 0.0:
        return q
    return num / den


@njit(cache=True)
def expected_gain(q, p_tp, p_fp, behavioral, alpha, beta):
    """Expected entropy reduction of one cell from one observation (eqs. shannon_ig, behavioral_ig)."""
    p_positive = q * p_tp + (1.0 - q) * p_fp
    prior_entropy = cell_entropy(q, behavioral, alpha, beta)
    expected = 0.0
    if p_positive > 0.0:
        expected += p_positive * cell_entropy(posterior(q, True, p_tp, p_fp), behavioral, alpha, beta)
    if p_positive < 1.0:
        expected += (1.0 - p_positive) * cell_entropy(posterior(q, False, p_tp, p_fp), behavioral, alpha, beta)
    return prior_entropy - expected


# Array types of the compiled signatures (C-contiguous); the R* ones are read-only inputs.
F1 = types.float64[::1]
I1 = types.int64[::1]
I2 = types.int64[:, ::1]
B1 = types.boolean[::1]
RF1 = types.Array(types.float64, 1, "C", readonly=True)
RI1 = types.Array(types.int64, 1, "C", readonly=True)
RI2 = types.Array(types.int64, 2, "C", readonly=True)
RB1 = types.Array(types.boolean, 1, "C", readonly=True)


def frozen(array, dtype=None):
    """A read-only C-contiguous view (or copy, when the dtype or layout must change) of ``array``.

    The kernels' input bundles are typed read-only, so every array in them goes through this.
    """
    view = np.ascontiguousarray(array, dtype=dtype).view()
    view.setflags(write=False)
    return view


@njit(cache=True)
def decode_rank(rank, n_actions, digits):
    """Write the action indices of the sequence of lexicographic rank ``rank`` into ``digits``.

    The rank of a sequence ``(a_0, ..., a_{H-1})`` over an alphabet of ``n_actions``
    actions is ``sum a_k n_actions^(H-1-k)``: the planner's tie rule prefers the smallest.
    """
    for k in range(digits.size - 1, -1, -1):
        digits[k] = rank % n_actions
        rank //= n_actions


@njit(cache=True)
def walk_positions(start, digits, n, moves, positions):
    """Flat cells after each action of ``digits`` from ``start`` into ``positions``.

    Returns False (and stops) when the walk leaves the ``n x n`` grid.
    """
    r = start // n
    c = start % n
    for k in range(digits.size):
        r += moves[digits[k], 0]
        c += moves[digits[k], 1]
        if r < 0 or r >= n or c < 0 or c >= n:
            return False
        positions[k] = r * n + c
    return True
