"""Planner layer: the exact finite-horizon planner over the full path set.

A path is any sequence of ``H`` actions from {stay, N, S, E, W} (plus the diagonals
with ``connectivity=8``) that stays on the grid. Information and risk depend only on
the set of unique cells the path enters (the start cell excluded), so the planner
works on the *distinct entered-cell sets* instead of the ``A ** H`` sequences:

1. A template, built once per ``(horizon, connectivity)`` and cached, lists every
   distinct set reachable on an unbounded grid as a tree: each set is its parent set
   plus one cell offset. It is built by a depth-first search over partial paths that
   merges partial paths in the same state (entered set, position, depth), the dynamic
   programme over partial paths. Each set keeps the lexicographically first full action
   sequence that realises it.
2. At a decision, one pass over the tree accumulates information and survival
   probability (one addition and one multiplication per set), dropping sets that leave
   the grid; a second pass scores only sets whose information can still beat the best
   value found, since every objective satisfies ``J <= information``.

Ties: among paths whose value is within ``1e-12`` of the maximum, the planner returns
the first in lexicographic order of action sequences (action order: stay, N, S, E, W,
NE, NW, SE, SW), exactly what a brute-force scan of ``itertools.product`` does.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numba import njit, types
from numba.typed import Dict

from ..errors import HazardvalError
from .kernels import splitmix64
from .validation import (
    check_belief_grid,
    check_cell,
    check_connectivity,
    check_int,
    check_sensor,
)
from .objectives import SCORE_TYPE

TIE_TOLERANCE = 1e-12
_KEY = types.UniTuple(types.uint64, 2)

ACTION_NAMES = ("stay", "N", "S", "E", "W", "NE", "NW", "SE", "SW")
_ACTION_OFFSETS = np.array(
    [(0, 0), (-1, 0), (1, 0), (0, 1), (0, -1), (-1, 1), (-1, -1), (1, 1), (1, -1)], dtype=np.int64
)


def action_offsets(connectivity: int) -> np.ndarray:
    """``(A, 2)`` array of (d_row, d_col) per action: stay first, then the moves."""
    return _ACTION_OFFSETS[: 1 + check_connectivity(connectivity)].copy()


@dataclass(frozen=True)
class Template:
    """The distinct entered-cell sets of all paths of one horizon, as a tree.

    Node 0 is the empty set (all stays). For node ``i > 0``: ``parent[i] < i`` is the
    set without its last cell, ``offset[i]`` that cell relative to the start,
    ``rank[i]`` the lexicographic rank of the first action sequence realising the set
    (its digits in base ``A`` are the actions), ``end[i]`` where that sequence ends,
    ``size[i]`` the number of cells.
    """

    horizon: int
    connectivity: int
    parent: np.ndarray
    offset: np.ndarray
    rank: np.ndarray
    end: np.ndarray
    size: np.ndarray

    @property
    def n_sets(self) -> int:
        return self.parent.size

    def end_cell(self, node: int, start: int, grid_size: int) -> int:
        """Flat index where node ``node``'s action sequence from ``start`` ends."""
        row, col = divmod(start, grid_size)
        return int((row + self.end[node, 0]) * grid_size + col + self.end[node, 1])

    def actions(self, node: int) -> np.ndarray:
        """The action indices of node ``node``'s action sequence."""
        return decode_rank(int(self.rank[node]), self.horizon, 1 + self.connectivity)


def decode_rank(rank: int, horizon: int, n_actions: int) -> np.ndarray:
    digits = np.empty(horizon, dtype=np.int64)
    for k in range(horizon - 1, -1, -1):
        rank, digits[k] = divmod(rank, n_actions)
    return digits


@njit(cache=True)
def _build_template(horizon, moves):
    n_actions = moves.shape[0]
    span = 2 * horizon + 1
    n_offsets = span * span
    zobrist = np.empty((2, n_offsets), dtype=np.uint64)
    for i in range(n_offsets):
        zobrist[0, i] = splitmix64(np.uint64(2 * i + 1))
        zobrist[1, i] = splitmix64(np.uint64(2 * i + 2) ^ np.uint64(0x5851F42D4C957F2D))
    origin = horizon * span + horizon

    seen = Dict.empty(key_type=_KEY, value_type=types.int64)
    sets = Dict.empty(key_type=_KEY, value_type=types.int64)
    # Per found set: rank, end offset, size, last offset and parent key.
    cap = 1024
    ranks = np.empty(cap, dtype=np.int64)
    ends = np.empty(cap, dtype=np.int64)
    sizes = np.empty(cap, dtype=np.int64)
    lasts = np.empty(cap, dtype=np.int64)
    parent_keys = np.empty((cap, 2), dtype=np.uint64)
    n_sets = 0

    # Depth-first stack; level k holds the state after k actions.
    pos = np.empty(horizon + 1, dtype=np.int64)
    h0 = np.empty(horizon + 1, dtype=np.uint64)
    h1 = np.empty(horizon + 1, dtype=np.uint64)
    ph0 = np.empty(horizon + 1, dtype=np.uint64)  # key of the set before its last cell
    ph1 = np.empty(horizon + 1, dtype=np.uint64)
    last = np.empty(horizon + 1, dtype=np.int64)
    count = np.empty(horizon + 1, dtype=np.int64)
    rank = np.empty(horizon + 1, dtype=np.int64)
    next_action = np.zeros(horizon + 1, dtype=np.int64)
    cells = np.empty(horizon, dtype=np.int64)  # the entered cells, in order

    pos[0] = origin
    h0[0] = 0
    h1[0] = 0
    ph0[0] = 0
    ph1[0] = 0
    last[0] = -1
    count[0] = 0
    rank[0] = 0
    depth = 0
    while depth >= 0:
        if depth == horizon:
            key = (h0[depth], h1[depth])
            if key not in sets:
                if n_sets == cap:
                    cap *= 2
                    ranks = _grow(ranks, cap)
                    ends = _grow(ends, cap)
                    sizes = _grow(sizes, cap)
                    lasts = _grow(lasts, cap)
                    grown = np.empty((cap, 2), dtype=np.uint64)
                    grown[:n_sets] = parent_keys[:n_sets]
                    parent_keys = grown
                sets[key] = n_sets
                ranks[n_sets] = rank[depth]
                ends[n_sets] = pos[depth]
                sizes[n_sets] = count[depth]
                lasts[n_sets] = last[depth]
                parent_keys[n_sets, 0] = ph0[depth]
                parent_keys[n_sets, 1] = ph1[depth]
                n_sets += 1
            depth -= 1
            continue
        a = next_action[depth]
        if a == n_actions:
            next_action[depth] = 0
            depth -= 1
            continue
        next_action[depth] = a + 1
        r = pos[depth] // span + moves[a, 0]
        c = pos[depth] % span + moves[a, 1]
        cell = r * span + c
        child = depth + 1
        pos[child] = cell
        rank[child] = rank[depth] * n_actions + a
        new = cell != origin
        if new:
            for i in range(count[depth]):
                if cells[i] == cell:
                    new = False
                    break
        if new:
            cells[count[depth]] = cell
            count[child] = count[depth] + 1
            h0[child] = h0[depth] ^ zobrist[0, cell]
            h1[child] = h1[depth] ^ zobrist[1, cell]
            ph0[child] = h0[depth]
            ph1[child] = h1[depth]
            last[child] = cell
        else:
            count[child] = count[depth]
            h0[child] = h0[depth]
            h1[child] = h1[depth]
            ph0[child] = ph0[depth]
            ph1[child] = ph1[depth]
            last[child] = last[depth]
        # Merge partial paths in the same state: the first (lexicographically
        # smallest) one already explored every completion.
        state = (h0[child] ^ splitmix64(np.uint64(cell * (horizon + 1) + child)), h1[child] + np.uint64(cell * (horizon + 1) + child))
        if state in seen:
            continue
        seen[state] = 1
        depth = child

    parents = np.full(n_sets, -1, dtype=np.int64)
    for i in range(n_sets):
        if sizes[i] > 0:
            parents[i] = sets[(parent_keys[i, 0], parent_keys[i, 1])]
    return parents, ranks[:n_sets], ends[:n_sets], sizes[:n_sets], lasts[:n_sets], span


@njit(cache=True)
def _grow(array, cap):
    out = np.empty(cap, dtype=array.dtype)
    out[: array.size] = array
    return out


@functools.lru_cache(maxsize=16)
def path_template(horizon: int, connectivity: int = 4) -> Template:
    """The cached :class:`Template` of ``(horizon, connectivity)``."""
    horizon = check_int("horizon", horizon, low=1, high=12)
    moves = action_offsets(connectivity)
    parents, ranks, ends, sizes, lasts, span = _build_template(horizon, moves)
    # Order by set size so that every parent precedes its children; ties by rank.
    order = np.lexsort((ranks, sizes))
    new_index = np.empty_like(order)
    new_index[order] = np.arange(order.size)
    parent = np.where(parents[order] >= 0, new_index[np.maximum(parents[order], 0)], -1)

    def to_offset(flat):
        return np.stack([flat // span - horizon, flat % span - horizon], axis=1)

    offset = to_offset(np.where(lasts[order] >= 0, lasts[order], horizon * span + horizon))
    return Template(
        horizon=horizon,
        connectivity=connectivity,
        parent=parent.astype(np.int64),
        offset=offset.astype(np.int64),
        rank=ranks[order].astype(np.int64),
        end=to_offset(ends[order]).astype(np.int64),
        size=sizes[order].astype(np.int64),
    )


PENALTY_BINS = 1024  # a power of two, so that int(R * bins) / bins <= R exactly


_F = types.float64[::1]
_I = types.int64[::1]
_I2 = types.int64[:, ::1]


@njit(_F(SCORE_TYPE, _F, types.int64), cache=True)
def _penalty_table(score, params, bins):
    """``penalty[j] = -score(0, j / bins)``: the risk penalty on a grid of risks.

    Objectives are ``J = I - penalty(R)`` with ``penalty`` non-decreasing, so
    ``I - penalty[floor(R * bins)]`` is an exact upper bound of ``J`` that costs no
    transcendental call.
    """
    table = np.empty(bins + 1)
    for j in range(bins + 1):
        table[j] = -score(0.0, j / bins, params)
    return table


@functools.lru_cache(maxsize=256)
def penalty_table(chosen_method) -> np.ndarray:
    """The method's :func:`_penalty_table`, after checking the objective's contract.

    The planner's pruning is exact only for ``J = I - penalty(R)`` with ``penalty >= 0``
    non-decreasing; an objective that breaks this is refused here, before any planning.
    Cached per method: the table is shared, do not modify it.
    """
    score, params = chosen_method.spec.score, chosen_method.param_array
    table = _penalty_table(score, params, PENALTY_BINS)
    finite = table[np.isfinite(table)]
    separable = all(
        score(info, risk, params) == info - table[j] or not np.isfinite(table[j])
        for info in (0.5, 3.0) for j, risk in ((0, 0.0), (PENALTY_BINS // 2, 0.5), (PENALTY_BINS, 1.0))
    )
    if (np.any(np.isnan(table)) or np.any(table == -np.inf) or np.any(finite < 0)
            or np.any(table != np.maximum.accumulate(table)) or not separable):
        raise HazardvalError(f"objective {chosen_method.objective} must have the form information - penalty(risk) "
                         "with a penalty >= 0 that does not decrease with the risk")
    return table


@njit(types.int64(_F, _F, types.int64, types.int64, types.int64, _I, _I2, _I, SCORE_TYPE, _F, _F, _F, _F, _F),
      cache=True)
def _plan(gains, survival, n, start_r, start_c, parent, offset, rank, score, params, penalty,
          info, alive, value):
    """Index of the chosen set. ``survival[c] = 1 - b(c) l(c)``; ``alive`` holds the
    probability of surviving the set's cells (-1 marks sets off the grid); ``penalty``
    is :func:`_penalty_table`."""
    bins = penalty.size - 1
    n_sets = parent.size
    info[0] = 0.0
    alive[0] = 1.0
    best_info = 0.0
    best_info_node = 0
    for i in range(1, n_sets):
        p = parent[i]
        r = start_r + offset[i, 0]
        c = start_c + offset[i, 1]
        if alive[p] < 0.0 or r < 0 or r >= n or c < 0 or c >= n:
            alive[i] = -1.0
            continue
        cell = r * n + c
        info[i] = info[p] + gains[cell]
        alive[i] = alive[p] * survival[cell]
        if info[i] > best_info:
            best_info = info[i]
            best_info_node = i
    # Seed the bound with the empty path and the most informative path.
    best = score(0.0, 0.0, params)
    value[0] = best
    candidate = score(info[best_info_node], 1.0 - alive[best_info_node], params)
    if candidate > best:
        best = candidate
    for i in range(1, n_sets):
        value[i] = -np.inf
        if alive[i] < 0.0 or info[i] < best - TIE_TOLERANCE:
            continue  # off the grid, or J <= information cannot reach a tie with the best
        risk = 1.0 - alive[i]
        if info[i] - penalty[min(int(risk * bins), bins)] < best - TIE_TOLERANCE:
            continue  # the tabulated penalty bound already rules it out
        v = score(info[i], risk, params)
        value[i] = v
        if v > best:
            best = v
    chosen = -1
    for i in range(n_sets):
        if value[i] >= best - TIE_TOLERANCE and (chosen < 0 or rank[i] < rank[chosen]):
            chosen = i
    return chosen


@dataclass(frozen=True)
class Plan:
    """The planner's choice.

    Attributes
    ----------
    actions : tuple of str
        The ``H`` action names.
    cells : tuple of int
        Flat indices of the unique entered cells, in order of entry (start excluded).
    end : int
        Flat index of the cell where the path ends.
    information : float
        Path information (Shannon or Behavioral, as the objective uses).
    failure_risk : float
        ``R_fail`` of the path.
    value : float
        Objective value ``J``.
    """

    actions: tuple
    cells: tuple
    end: int
    information: float
    failure_risk: float
    value: float


def walk(start, actions, grid_size, connectivity=4):
    """Cells visited by an action sequence: returns (positions, unique entered cells).

    Raises ``ValueError`` if the path leaves the grid.
    """
    moves = action_offsets(connectivity)
    names = {name: i for i, name in enumerate(ACTION_NAMES[: moves.shape[0]])}
    r, c = divmod(int(start), grid_size)
    positions, entered = [], []
    for action in actions:
        if isinstance(action, str) and action in names:
            a = names[action]
        elif isinstance(action, (int, np.integer)) and not isinstance(action, bool) and 0 <= action < len(names):
            a = int(action)
        else:
            raise HazardvalError(f"actions must be names in {list(names)} or indices 0..{len(names) - 1}; got {action!r}")
        r, c = r + moves[a, 0], c + moves[a, 1]
        if not (0 <= r < grid_size and 0 <= c < grid_size):
            raise HazardvalError(f"actions must keep the path on the grid; {list(actions)} leaves it")
        cell = int(r * grid_size + c)
        positions.append(cell)
        if cell != start and cell not in entered:
            entered.append(cell)
    return positions, entered


def _check_decision(belief, lethality, start, p_tp, p_fp):
    """Validated inputs of one decision: (belief, lethality map, flat start, p_tp, p_fp)."""
    from .information import broadcast_lethality

    belief = check_belief_grid(belief)
    lethality = broadcast_lethality(lethality, belief.shape)
    start = check_cell("start", start, belief.shape[0])
    p_tp, p_fp = check_sensor(p_tp, p_fp)
    return belief, lethality, start, p_tp, p_fp


def plan(belief, lethality, start, objective, *, horizon=5, connectivity=4, p_tp=0.9, p_fp=0.05):
    """Exact maximiser of the objective over every path of ``horizon`` actions (eq. generic_planning_problem).

    Parameters
    ----------
    belief : (n, n) array_like
        Current hazard marginals.
    lethality : float or (n, n) array_like
        Per-cell lethality.
    start : int or (row, col)
        Start cell.
    objective : str or Method
        A method label (``"behavioral(alpha=0.8,eta=2)"``) or a :class:`Method`.
    horizon : int, default 5
    connectivity : {4, 8}, default 4
    p_tp, p_fp : float
        Sensor rates (the information gains depend on them).

    Returns
    -------
    Plan
    """
    from .information import cell_gains
    from .objectives import parse_method

    chosen_method = parse_method(objective)
    belief, lethality, start, p_tp, p_fp = _check_decision(belief, lethality, start, p_tp, p_fp)
    n = belief.shape[0]
    template = path_template(horizon, connectivity)
    behavioral, alpha, beta = chosen_method.gain_kind
    gains = np.empty(n * n)
    cell_gains(np.ascontiguousarray(belief).ravel(), p_tp, p_fp, behavioral, alpha, beta, gains)
    survival = 1.0 - belief.ravel() * lethality.ravel()
    info = np.empty(template.n_sets)
    alive = np.empty(template.n_sets)
    value = np.empty(template.n_sets)
    node = _plan(gains, survival, n, start // n, start % n, template.parent, template.offset, template.rank,
                 chosen_method.spec.score, chosen_method.param_array, penalty_table(chosen_method),
                 info, alive, value)
    actions = template.actions(node)
    _, cells = walk(start, actions, n, connectivity)
    return Plan(
        actions=tuple(ACTION_NAMES[a] for a in actions),
        cells=tuple(cells),
        end=template.end_cell(node, start, n),
        information=float(info[node]),
        failure_risk=float(1.0 - alive[node]),
        value=float(value[node]),
    )


def information_column(alpha, beta=1.0) -> str:
    """Column name of the Behavioral information of ``(alpha, beta)``: ``I_B_alpha0p8``.

    No dots, so it is also a valid Vega-Lite field name.
    """
    from .information import check_prelec

    alpha, beta = check_prelec(alpha, beta)
    name = f"I_B_alpha{alpha:g}" + ("" if beta == 1.0 else f"_beta{beta:g}")
    return name.replace(".", "p").replace("-", "m")


def candidate_paths(belief, lethality, start, *, horizon=5, connectivity=4, p_tp=0.9, p_fp=0.05,
                    alpha=None, beta=1.0, behavioral=()):
    """Every distinct candidate path from ``start`` with its information and risk.

    One row per distinct set of entered cells (the planner's path set: paths entering
    the same cells have the same information and risk), represented by its first
    action sequence in lexicographic order.

    Parameters
    ----------
    belief, lethality, start, horizon, connectivity, p_tp, p_fp
        As in :func:`plan`.
    alpha, beta : float, optional
        Also compute Behavioral information ``I_B`` with Prelec ``w_{alpha,beta}``.
    behavioral : iterable of (alpha, beta), optional
        Also compute ``I_B`` for each pair, in columns named :func:`information_column`.

    Returns
    -------
    pandas.DataFrame
        Columns ``actions`` (comma-joined names), ``sequence_rank`` (lexicographic rank of
        the action sequence: the planner's tie rule prefers the smallest), ``cells``
        (tuple of flat indices), ``n_cells``, ``end``, ``shannon_information``,
        ``behavioral_information`` (when ``alpha`` is given), one column per
        ``behavioral`` pair, ``failure_risk`` (eq. failure_risk) and ``exposure_risk``
        (eq. exposure_risk).
    """
    import pandas as pd

    from .information import cell_gains, check_prelec

    belief, lethality, start, p_tp, p_fp = _check_decision(belief, lethality, start, p_tp, p_fp)
    lethality = lethality.ravel()
    n = belief.shape[0]
    template = path_template(horizon, connectivity)
    flat = np.ascontiguousarray(belief).ravel()
    gain_tables = {"shannon_information": (False, 1.0, 1.0)}
    if alpha is not None:
        alpha, beta = check_prelec(alpha, beta)
        gain_tables["behavioral_information"] = (True, alpha, beta)
    for pair_alpha, pair_beta in behavioral:
        gain_tables[information_column(pair_alpha, pair_beta)] = (True, *check_prelec(pair_alpha, pair_beta))
    gains = {}
    for name, kind in gain_tables.items():
        gains[name] = np.empty(n * n)
        cell_gains(flat, p_tp, p_fp, *kind, gains[name])
    hazard = flat * lethality
    rows = []
    sets = {0: ()}
    for i in range(1, template.n_sets):
        parent = sets.get(int(template.parent[i]))
        r, c = start // n + template.offset[i, 0], start % n + template.offset[i, 1]
        if parent is None or not (0 <= r < n and 0 <= c < n):
            continue
        sets[i] = parent + (int(r * n + c),)
    for i, cells in sets.items():
        idx = np.array(cells, dtype=np.int64)
        row = {
            "actions": ",".join(ACTION_NAMES[a] for a in template.actions(i)),
            "sequence_rank": int(template.rank[i]),
            "cells": cells,
            "n_cells": len(cells),
            "end": template.end_cell(i, start, n),
        }
        for name in gain_tables:
            row[name] = float(gains[name][idx].sum())
        row["failure_risk"] = float(1.0 - np.prod(1.0 - hazard[idx]))
        row["exposure_risk"] = float(hazard[idx].sum())
        rows.append(row)
    return pd.DataFrame(rows)
