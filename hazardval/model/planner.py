"""Planner layer: the exact finite-horizon planner over the full path set.

A path is any sequence of ``H`` actions from {stay, N, S, E, W} (plus the diagonals
with ``connectivity=8``; without ``stay`` when ``allow_stay=False``; with no move back
into a visited cell when ``self_avoiding=True``) that stays on the grid. Information and
risk depend only on the set of unique cells the path enters (plus its start when
``start_in_path``: a constant of the decision), so the planner works on the *distinct
entered-cell sets* instead of the ``A ** H`` sequences:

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
NE, NW, SE, SW, without the actions the scenario does not allow), exactly what a
brute-force scan of ``itertools.product`` does. :func:`sequence_rank` is that order's rank.
"""

from __future__ import annotations

import functools
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit, types
from numba.typed import Dict

from ..errors import InputError
from .kernels import F1, RF1, RI1, RI2, decode_rank, splitmix64, walk_positions
from .objectives import SCORE_TYPE, bind_parameters, parse_objective
from .validation import check_belief_grid, check_cell, check_connectivity, check_int, check_sensor

TIE_TOLERANCE = 1e-12
_KEY = types.UniTuple(types.uint64, 2)

ACTION_NAMES = ("stay", "N", "S", "E", "W", "NE", "NW", "SE", "SW")
_ACTION_OFFSETS = np.array(
    [(0, 0), (-1, 0), (1, 0), (0, 1), (0, -1), (-1, 1), (-1, -1), (1, 1), (1, -1)], dtype=np.int64
)


def action_names(connectivity: int = 4, allow_stay: bool = True) -> tuple:
    """The action alphabet, in the tie rule's order: stay (if allowed), N, S, E, W, then the diagonals."""
    names = ACTION_NAMES[: 1 + check_connectivity(connectivity)]
    return names if allow_stay else names[1:]


def action_offsets(connectivity: int = 4, allow_stay: bool = True) -> np.ndarray:
    """``(A, 2)`` array of (d_row, d_col) per action of :func:`action_names`."""
    offsets = _ACTION_OFFSETS[: 1 + check_connectivity(connectivity)]
    return (offsets if allow_stay else offsets[1:]).copy()


def sequence_rank(actions, connectivity: int = 4, allow_stay: bool = True) -> int:
    """Lexicographic rank of an action sequence over :func:`action_names` (the tie rule's order).

    ``actions`` are names (``"N"``) or comma-joined names (``"stay,N,E"``).
    """
    if isinstance(actions, str):
        actions = actions.split(",") if actions else []
    alphabet = action_names(connectivity, allow_stay)
    rank = 0
    for action in actions:
        if action not in alphabet:
            raise InputError(f"actions must be names in {list(alphabet)}; got {action!r}")
        rank = rank * len(alphabet) + alphabet.index(action)
    return rank


#: The arrays of a :class:`Template` the kernels read.
PathSets = namedtuple("PathSets", "parent offset rank size")
PATH_SETS_TYPE = types.NamedTuple((RI1, RI2, RI1, RI1), PathSets)
#: Per-set work arrays of one decision: information, survival probability, value.
PlanScratch = namedtuple("PlanScratch", "info alive value")
SCRATCH_TYPE = types.NamedUniTuple(F1, 3, PlanScratch)
#: An objective bound for the kernels: its parameter array and tabulated penalty, and the
#: per-cell gain it values (Behavioral with Prelec ``alpha``, ``beta``, or Shannon).
BoundObjective = namedtuple("BoundObjective", "params penalty behavioral alpha beta")
BOUND_OBJECTIVE_TYPE = types.NamedTuple((F1, RF1, types.boolean, types.float64, types.float64), BoundObjective)


@dataclass(frozen=True)
class Template:
    """The distinct entered-cell sets of all paths of one horizon, as a tree.

    Node 0 is the empty set (all stays). Sets that no full action sequence realises
    (possible without stays) are kept as inner nodes with ``rank = -1``. For node ``i > 0``: ``parent[i] < i`` is the set without its
    last cell, ``offset[i]`` that cell relative to the start, ``rank[i]`` the
    lexicographic rank of the first action sequence realising the set (its digits in base
    ``A`` index :func:`action_names`), ``end[i]`` where that sequence ends, ``size[i]`` the
    number of cells. The arrays are read-only (the template is cached and shared).
    """

    horizon: int
    connectivity: int
    allow_stay: bool
    self_avoiding: bool
    parent: np.ndarray
    offset: np.ndarray
    rank: np.ndarray
    end: np.ndarray
    size: np.ndarray

    @property
    def n_sets(self) -> int:
        return self.parent.size

    @property
    def names(self) -> tuple:
        return action_names(self.connectivity, self.allow_stay)

    @property
    def moves(self) -> np.ndarray:
        return action_offsets(self.connectivity, self.allow_stay)

    @property
    def sets(self) -> PathSets:
        return PathSets(self.parent, self.offset, self.rank, self.size)

    def end_cell(self, node: int, start: int, grid_size: int) -> int:
        """Flat index where node ``node``'s action sequence from ``start`` ends."""
        row, col = divmod(start, grid_size)
        return int((row + self.end[node, 0]) * grid_size + col + self.end[node, 1])

    def actions(self, node: int) -> np.ndarray:
        """The action indices of node ``node``'s action sequence."""
        digits = np.empty(self.horizon, dtype=np.int64)
        decode_rank(int(self.rank[node]), len(self.names), digits)
        return digits

    def realised(self, node: int) -> bool:
        """Whether some full action sequence realises node ``node`` (without stays, some sets only
        appear as prefixes of longer ones)."""
        return bool(self.rank[node] >= 0)


@njit(cache=True)
def _build_template(horizon, moves, self_avoiding):
    """Depth-first search over partial paths: every entered-cell set met on the way.

    A set is registered when a partial path first reaches it (so every set's parent, the
    set before its last cell, is registered too); its rank and end are those of the first
    full action sequence that realises it, or -1 when none does (possible without stays).
    Depth-first order is lexicographic order, so "first" is the tie rule's first.
    """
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
    # Per set: rank and end of its first full sequence, size, last offset and parent key.
    cap = 1024
    ranks = np.full(cap, -1, dtype=np.int64)
    ends = np.full(cap, origin, dtype=np.int64)
    sizes = np.empty(cap, dtype=np.int64)
    lasts = np.empty(cap, dtype=np.int64)
    parent_keys = np.empty((cap, 2), dtype=np.uint64)
    # The empty set (the root) is node 0.
    sets[(np.uint64(0), np.uint64(0))] = 0
    sizes[0] = 0
    lasts[0] = -1
    parent_keys[0, 0] = 0
    parent_keys[0, 1] = 0
    n_sets = 1

    # Depth-first stack; level k holds the state after k actions.
    pos = np.empty(horizon + 1, dtype=np.int64)
    h0 = np.empty(horizon + 1, dtype=np.uint64)
    h1 = np.empty(horizon + 1, dtype=np.uint64)
    count = np.empty(horizon + 1, dtype=np.int64)
    rank = np.empty(horizon + 1, dtype=np.int64)
    next_action = np.zeros(horizon + 1, dtype=np.int64)
    cells = np.empty(horizon, dtype=np.int64)  # the entered cells, in order

    pos[0] = origin
    h0[0] = 0
    h1[0] = 0
    count[0] = 0
    rank[0] = 0
    depth = 0
    while depth >= 0:
        if depth == horizon:
            node = sets[(h0[depth], h1[depth])]
            if ranks[node] < 0:
                ranks[node] = rank[depth]
                ends[node] = pos[depth]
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
        new = cell != origin
        if new:
            for i in range(count[depth]):
                if cells[i] == cell:
                    new = False
                    break
        if self_avoiding and not new and cell != pos[depth]:
            continue  # a move back into a visited cell (the start included)
        child = depth + 1
        pos[child] = cell
        rank[child] = rank[depth] * n_actions + a
        if new:
            cells[count[depth]] = cell
            count[child] = count[depth] + 1
            h0[child] = h0[depth] ^ zobrist[0, cell]
            h1[child] = h1[depth] ^ zobrist[1, cell]
            key = (h0[child], h1[child])
            if key not in sets:
                if n_sets == cap:
                    cap *= 2
                    ranks = _grow(ranks, cap, -1)
                    ends = _grow(ends, cap, origin)
                    sizes = _grow(sizes, cap, 0)
                    lasts = _grow(lasts, cap, 0)
                    grown = np.empty((cap, 2), dtype=np.uint64)
                    grown[:n_sets] = parent_keys[:n_sets]
                    parent_keys = grown
                sets[key] = n_sets
                sizes[n_sets] = count[child]
                lasts[n_sets] = cell
                parent_keys[n_sets, 0] = h0[depth]
                parent_keys[n_sets, 1] = h1[depth]
                n_sets += 1
        else:
            count[child] = count[depth]
            h0[child] = h0[depth]
            h1[child] = h1[depth]
        # Merge partial paths in the same state: the first (lexicographically
        # smallest) one already explored every completion.
        state = (h0[child] ^ splitmix64(np.uint64(cell * (horizon + 1) + child)), h1[child] + np.uint64(cell * (horizon + 1) + child))
        if state in seen:
            continue
        seen[state] = 1
        depth = child

    parents = np.full(n_sets, -1, dtype=np.int64)
    for i in range(1, n_sets):
        parents[i] = sets[(parent_keys[i, 0], parent_keys[i, 1])]
    return parents, ranks[:n_sets], ends[:n_sets], sizes[:n_sets], lasts[:n_sets], span


@njit(cache=True)
def _grow(array, cap, fill):
    out = np.full(cap, fill, dtype=array.dtype)
    out[: array.size] = array
    return out


@functools.lru_cache(maxsize=32)
def path_template(horizon: int, connectivity: int = 4, allow_stay: bool = True, self_avoiding: bool = False) -> Template:
    """The cached :class:`Template` of ``(horizon, connectivity, allow_stay, self_avoiding)``."""
    horizon = check_int("horizon", horizon, low=1, high=12)
    moves = action_offsets(connectivity, allow_stay)
    parents, ranks, ends, sizes, lasts, span = _build_template(horizon, moves, bool(self_avoiding))
    # Order by set size so that every parent precedes its children; ties by rank.
    order = np.lexsort((ranks, sizes))
    new_index = np.empty_like(order)
    new_index[order] = np.arange(order.size)
    parent = np.where(parents[order] >= 0, new_index[np.maximum(parents[order], 0)], -1)

    def to_offset(flat):
        return np.stack([flat // span - horizon, flat % span - horizon], axis=1)

    offset = to_offset(np.where(lasts[order] >= 0, lasts[order], horizon * span + horizon))
    arrays = {
        "parent": parent, "offset": offset, "rank": ranks[order], "end": to_offset(ends[order]), "size": sizes[order],
    }
    for name, array in arrays.items():
        array = np.ascontiguousarray(array, dtype=np.int64)
        array.setflags(write=False)
        arrays[name] = array
    return Template(horizon=horizon, connectivity=check_connectivity(connectivity), allow_stay=bool(allow_stay),
                    self_avoiding=bool(self_avoiding), **arrays)


def scenario_template(scenario) -> Template:
    """The :class:`Template` of a scenario's horizon, connectivity and action readings."""
    return path_template(scenario.horizon, scenario.connectivity, scenario.allow_stay, scenario.self_avoiding)


PENALTY_BINS = 1024  # a power of two, so that int(R * bins) / bins <= R exactly


@njit(F1(SCORE_TYPE, F1, types.int64), cache=True)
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
def _penalty(family, params: tuple) -> np.ndarray:
    # Keyed by the Objective record itself (identity), so a replaced objective never
    # meets the penalty table of the one it replaced.
    score, array = family.score, np.array(params, dtype=np.float64)
    table = _penalty_table(score, array, PENALTY_BINS)
    finite = table[np.isfinite(table)]
    separable = all(
        score(info, risk, array) == info - table[j] or not np.isfinite(table[j])
        for info in (0.5, 3.0) for j, risk in ((0, 0.0), (PENALTY_BINS // 2, 0.5), (PENALTY_BINS, 1.0))
    )
    if (np.any(np.isnan(table)) or np.any(table == -np.inf) or np.any(finite < 0)
            or np.any(table != np.maximum.accumulate(table)) or not separable):
        raise InputError(f"objective {family.name} must have the form information - penalty(risk) "
                             "with a penalty >= 0 that does not decrease with the risk")
    table.setflags(write=False)
    return table


def bind_objective(objective, scenario=None) -> BoundObjective:
    """The objective bound for the kernels, under a scenario's readings (default: the SPEC's).

    Checks the objective's contract (``J = I - penalty(R)``, penalty >= 0 non-decreasing)
    before any planning; the planner's pruning is exact only then.
    """
    chosen = parse_objective(objective)
    params = bind_parameters(chosen, scenario)
    behavioral, alpha, beta = chosen.gain_kind
    # params stays writable: the score's compiled signature takes a plain array (a fresh copy here).
    return BoundObjective(params, _penalty(chosen.definition, tuple(params.tolist())), bool(behavioral), float(alpha), float(beta))


def plan_scratch(template: Template) -> PlanScratch:
    """Work arrays for :func:`choose_set` on ``template``."""
    return PlanScratch(np.empty(template.n_sets), np.empty(template.n_sets), np.empty(template.n_sets))


@njit(types.int64(PATH_SETS_TYPE, F1, F1, types.int64, types.int64, types.boolean, SCORE_TYPE, BOUND_OBJECTIVE_TYPE,
                  SCRATCH_TYPE), cache=True)
def choose_set(sets, gains, survival, n, start, start_in_path, score, valued, scratch):
    """Index of the chosen set, or -1 when no path is feasible.

    ``survival[c] = 1 - b(c) l(c)``; ``scratch.alive`` receives the probability of
    surviving each set's cells (-1 marks sets off the grid or not realisable). With
    ``start_in_path`` every set also holds the start cell.
    """
    parent, offset, rank = sets.parent, sets.offset, sets.rank
    info, alive, value = scratch.info, scratch.alive, scratch.value
    penalty = valued.penalty
    params = valued.params
    bins = penalty.size - 1
    n_sets = parent.size
    start_r = start // n
    start_c = start % n
    info[0] = gains[start] if start_in_path else 0.0
    alive[0] = survival[start] if start_in_path else 1.0
    best_info = -np.inf
    best_info_node = -1
    if rank[0] >= 0:
        best_info = info[0]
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
        if rank[i] >= 0 and info[i] > best_info:
            best_info = info[i]
            best_info_node = i
    if best_info_node < 0:
        return -1
    # Seed the bound with the empty path and the most informative path.
    best = -np.inf
    if rank[0] >= 0:
        best = score(info[0], 1.0 - alive[0], params)
    value[0] = best
    candidate = score(info[best_info_node], 1.0 - alive[best_info_node], params)
    if candidate > best:
        best = candidate
    for i in range(1, n_sets):
        value[i] = -np.inf
        if rank[i] < 0 or alive[i] < 0.0 or info[i] < best - TIE_TOLERANCE:
            continue  # no path, off the grid, or J <= information cannot reach a tie with the best
        risk = 1.0 - alive[i]
        if info[i] - penalty[min(int(risk * bins), bins)] < best - TIE_TOLERANCE:
            continue  # the tabulated penalty bound already rules it out
        v = score(info[i], risk, params)
        value[i] = v
        if v > best:
            best = v
    if best == -np.inf:
        return -1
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
        The ``H`` action names (empty when no path is feasible).
    cells : tuple of int
        Flat indices of the path's visited set ``V`` in order of entry: the start first when
        ``start_in_path``, then the unique entered cells.
    end : int
        Flat index of the cell where the path ends.
    information : float
        Path information (Shannon or Behavioral, as the objective uses).
    failure_risk : float
        ``R_fail`` of the path.
    value : float
        Objective value ``J`` (``-inf`` when no path is feasible).
    feasible : bool
        Whether some path is feasible.
    """

    actions: tuple
    cells: tuple
    end: int
    information: float
    failure_risk: float
    value: float
    feasible: bool = True


def walk(start, actions, grid_size, connectivity=4, allow_stay=True):
    """Cells visited by an action sequence: returns (positions, unique entered cells).

    The entered cells exclude the start. Raises :class:`InputError` if the path leaves
    the grid or names an action the alphabet does not hold.
    """
    names = action_names(connectivity, allow_stay)
    digits = np.empty(len(actions), dtype=np.int64)
    for k, action in enumerate(actions):
        if isinstance(action, str) and action in names:
            digits[k] = names.index(action)
        elif isinstance(action, (int, np.integer)) and not isinstance(action, bool) and 0 <= action < len(names):
            digits[k] = int(action)
        else:
            raise InputError(f"actions must be names in {list(names)} or indices 0..{len(names) - 1}; got {action!r}")
    positions = np.empty(len(actions), dtype=np.int64)
    if not walk_positions(int(start), digits, int(grid_size), action_offsets(connectivity, allow_stay), positions):
        raise InputError(f"actions must keep the path on the grid; {list(actions)} leaves it")
    entered = []
    for cell in positions.tolist():
        if cell != start and cell not in entered:
            entered.append(cell)
    return positions.tolist(), entered


def check_decision(belief, lethality, start, p_tp, p_fp):
    """Validated inputs of one decision: (belief, lethality map, flat start, p_tp, p_fp)."""
    from .information import broadcast_lethality

    belief = check_belief_grid(belief)
    lethality = broadcast_lethality(lethality, belief.shape)
    start = check_cell("start", start, belief.shape[0])
    p_tp, p_fp = check_sensor(p_tp, p_fp)
    return belief, lethality, start, p_tp, p_fp


def plan(belief, lethality, start, objective, *, horizon=5, connectivity=4, p_tp=0.9, p_fp=0.05, scenario=None):
    """Exact maximiser of the objective over every path of ``horizon`` actions (eq. generic_planning_problem).

    Parameters
    ----------
    belief : (n, n) array_like
        Current hazard marginals.
    lethality : float or (n, n) array_like
        Per-cell lethality.
    start : int or (row, col)
        Start cell.
    objective : str or Objective
        A method label (``"behavioral(alpha=0.8,eta=2)"``) or a :class:`Objective`.
    horizon : int, default 5
    connectivity : {4, 8}, default 4
    p_tp, p_fp : float
        Sensor rates (the information gains depend on them).
    scenario : Scenario, optional
        Take the horizon, connectivity, sensor and every reading (``start_in_path``,
        ``allow_stay``, ``self_avoiding``, the chance readings) from this scenario; the four
        keywords above must then stay at their defaults.

    Returns
    -------
    Plan
    """
    from .information import cell_gains

    if scenario is not None:
        given = {"horizon": horizon, "connectivity": connectivity, "p_tp": p_tp, "p_fp": p_fp}
        changed = [k for k, v in given.items() if v != {"horizon": 5, "connectivity": 4, "p_tp": 0.9, "p_fp": 0.05}[k]]
        if changed:
            raise InputError(f"{changed[0]} must not be given with scenario (the scenario sets it)")
        horizon, connectivity, p_tp, p_fp = scenario.horizon, scenario.connectivity, scenario.p_tp, scenario.p_fp
        template, start_in_path = scenario_template(scenario), scenario.start_in_path
    else:
        template, start_in_path = path_template(horizon, connectivity), False
    valued = bind_objective(objective, scenario)
    belief, lethality, start, p_tp, p_fp = check_decision(belief, lethality, start, p_tp, p_fp)
    n = belief.shape[0]
    gains = np.empty(n * n)
    cell_gains(np.ascontiguousarray(belief).ravel(), p_tp, p_fp, valued.behavioral, valued.alpha, valued.beta, gains)
    survival = 1.0 - belief.ravel() * lethality.ravel()
    scratch = plan_scratch(template)
    node = choose_set(template.sets, gains, survival, n, start, start_in_path, parse_objective(objective).definition.score,
                      valued, scratch)
    head = (start,) if start_in_path else ()
    if node < 0:
        return Plan(actions=(), cells=head, end=start, information=float(gains[start]) if start_in_path else 0.0,
                    failure_risk=float(1.0 - survival[start]) if start_in_path else 0.0, value=-np.inf, feasible=False)
    actions = template.actions(node)
    _, cells = walk(start, actions, n, connectivity, template.allow_stay)
    return Plan(
        actions=tuple(template.names[a] for a in actions),
        cells=head + tuple(cells),
        end=template.end_cell(node, start, n),
        information=float(scratch.info[node]),
        failure_risk=float(1.0 - scratch.alive[node]),
        value=float(scratch.value[node]),
    )
