"""Slow, obvious reference implementations of the model, written from the paper.

Independent of the package on purpose: the only thing imported from ``hazardval`` is
the counter-based uniform ``counter_uniform`` (the random draws are a convention, not
an algorithm under test). Everything else is plain Python over lists, following the
equations of sections 3-4 of the paper and the SPEC literally:

- entropies, Prelec weighting and the Bayes posterior cell by cell;
- path information *from the definition* (eqs. shannon_ig / behavioral_ig): enumerate
  all ``2**k`` joint outcomes of the ``k`` entered cells, update the whole map, and take
  the expected total entropy; this checks the per-cell additivity the package relies on;
- a brute-force planner over ``itertools.product`` of the actions with the SPEC tie rule;
- a naive episode loop producing the run metrics.

Every reading of :data:`hazardval.model.scenario.READINGS` (what the paper leaves
unstated) is implemented here the obvious way, from its one-sentence description, in the
``readings`` dict the planner and the episode take (missing keys: the SPEC's defaults,
:data:`DEFAULT_READINGS`, restated here on purpose).

NumPy is used for nothing but converting inputs to plain Python lists.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from hazardval.model.kernels import counter_uniform

TIE = 1e-12
ACTIONS = ("stay", "N", "S", "E", "W", "NE", "NW", "SE", "SW")
MOVES = ((0, 0), (-1, 0), (1, 0), (0, 1), (0, -1), (-1, 1), (-1, -1), (1, 1), (1, -1))
DEFAULT_READINGS = {
    "start_in_path": False, "infeasible": "stay", "chance_risk": "hazard", "chance_comparison": "<=",
    "restart": "end", "hazard_strikes": "first_entry", "failure_observed": False, "malfunction_per": "step",
    "allow_stay": True, "self_avoiding": False, "hazard_count": "exact", "protected": "base_and_neighbours",
    "prior_safe": "base",
}
METRICS = (
    "entropy_reduction",
    "hazard_risk",
    "total_risk",
    "losses",
    "hazard_losses",
    "malfunction_losses",
    "noops",
    "max_distance",
    "observations",
    "planned_observations",
)


# --------------------------------------------------------------------------- cells
def entropy(q):
    """Binary Shannon entropy in nats, 0 log 0 = 0 (eq. binary_entropy)."""
    q = float(q)
    total = 0.0
    for p in (q, 1.0 - q):
        if p > 0.0:
            total -= p * math.log(p)
    return total


def prelec(p, alpha, beta=1.0):
    """w(p) = exp(-beta (-log p)^alpha), w(0) = 0, w(1) = 1, identity at alpha = beta = 1."""
    p = float(p)
    if alpha == 1.0 and beta == 1.0:
        return p
    if p == 0.0:
        return 0.0
    if p == 1.0:
        return 1.0
    return math.exp(-beta * (-math.log(p)) ** alpha)


def weighted_probability(q, alpha, beta=1.0):
    """q~ = w(q) / (w(q) + w(1 - q)) (eq. binary_weighted_probs)."""
    hazard = prelec(q, alpha, beta)
    safe = prelec(1.0 - q, alpha, beta)
    return hazard / (hazard + safe)


def behavioral_entropy(q, alpha, beta=1.0):
    """H_B(q) = Shannon entropy of the weighted probabilities."""
    return entropy(weighted_probability(q, alpha, beta))


def entropy_function(alpha=None, beta=1.0):
    """The cell entropy used by an information measure: Shannon (alpha None) or Behavioral."""
    if alpha is None:
        return entropy
    return lambda q: behavioral_entropy(q, alpha, beta)


def likelihood(y, hazard, p_tp, p_fp):
    """P(Y = y | Z = hazard)."""
    p_one = p_tp if hazard else p_fp
    return p_one if y else 1.0 - p_one


def predictive(q, y, p_tp, p_fp):
    """P(Y = y) under the belief q."""
    return q * likelihood(y, True, p_tp, p_fp) + (1.0 - q) * likelihood(y, False, p_tp, p_fp)


def posterior(q, y, p_tp, p_fp):
    """Bayes: P(Z = 1 | Y = y). An impossible observation leaves q unchanged."""
    joint = q * likelihood(y, True, p_tp, p_fp)
    evidence = predictive(q, y, p_tp, p_fp)
    if evidence == 0.0:
        return q
    return joint / evidence


def cell_gain(q, p_tp, p_fp, alpha=None, beta=1.0):
    """Expected entropy reduction of one cell from one observation."""
    h = entropy_function(alpha, beta)
    expected = 0.0
    for y in (0, 1):
        p_y = predictive(q, y, p_tp, p_fp)
        if p_y > 0.0:
            expected += p_y * h(posterior(q, y, p_tp, p_fp))
    return h(q) - expected


def shannon_gain_closed_form(q, p_tp, p_fp):
    """Mutual information I(Z; Y) = H(Y) - H(Y | Z), a second closed form of the Shannon gain."""
    p_one = q * p_tp + (1.0 - q) * p_fp
    return entropy(p_one) - q * entropy(p_tp) - (1.0 - q) * entropy(p_fp)


# --------------------------------------------------------------------------- paths
def flat(array):
    return [float(v) for v in np.asarray(array, dtype=float).ravel()]


def unique_in_order(cells):
    out = []
    for c in cells:
        c = int(c)
        if c not in out:
            out.append(c)
    return out


def total_entropy(belief, alpha=None, beta=1.0):
    h = entropy_function(alpha, beta)
    return sum(h(q) for q in belief)


def path_information_joint(belief, cells, p_tp, p_fp, alpha=None, beta=1.0):
    """I(path) from the definition: total entropy now minus expected total entropy after
    the path's joint observation, enumerating all 2^k outcomes of the k unique cells."""
    belief = flat(belief)
    cells = unique_in_order(cells)
    before = total_entropy(belief, alpha, beta)
    expected_after = 0.0
    for outcome in itertools.product((0, 1), repeat=len(cells)):
        probability = 1.0
        updated = list(belief)
        for cell, y in zip(cells, outcome):
            probability *= predictive(belief[cell], y, p_tp, p_fp)
            updated[cell] = posterior(belief[cell], y, p_tp, p_fp)
        if probability > 0.0:
            expected_after += probability * total_entropy(updated, alpha, beta)
    return before - expected_after


def exposure_risk(belief, lethality, cells):
    """R_exp = sum over unique cells of b(c) l(c) (eq. exposure_risk)."""
    belief, lethality = flat(belief), _lethality_list(lethality, belief)
    return sum(belief[c] * lethality[c] for c in unique_in_order(cells))


def failure_risk(belief, lethality, cells):
    """R_fail = 1 - prod over unique cells of (1 - b(c) l(c)) (eq. failure_risk)."""
    belief, lethality = flat(belief), _lethality_list(lethality, belief)
    survive = 1.0
    for c in unique_in_order(cells):
        survive *= 1.0 - belief[c] * lethality[c]
    return 1.0 - survive


def _lethality_list(lethality, belief):
    size = len(flat(belief))
    if np.ndim(lethality) == 0:
        return [float(lethality)] * size
    return flat(lethality)


# --------------------------------------------------------------------------- objectives
def readings_of(readings=None):
    out = dict(DEFAULT_READINGS)
    out.update(readings or {})
    return out


def objective_value(name, params, shannon_info, behavioral_info, risk, readings=None, *, malfunction=0.05, horizon=5):
    """J of the four objectives (sec. 4.3 and the baselines of sec. 4.4) and of the worked example; KeyError for any other.

    The chance constraint reads ``readings``: on the hazard risk or the deployment's total
    risk ``1 - (1 - R)(1 - malfunction)^horizon``, with ``<=`` or ``<``.
    ``tests/test_objective_contract.py`` fails while a registered objective has no
    formula here.
    """
    if name == "chance_constrained":
        r = readings_of(readings)
        bounded = risk if r["chance_risk"] == "hazard" else 1.0 - (1.0 - risk) * (1.0 - malfunction) ** horizon
        ok = bounded < params["delta"] if r["chance_comparison"] == "<" else bounded <= params["delta"]
        return shannon_info if ok else -math.inf
    if name == "shannon":
        return shannon_info
    if name == "behavioral":
        return behavioral_info - params["eta"] * prelec(risk, params["alpha"], params.get("beta", 1.0))
    if name == "risk_penalized":
        return shannon_info - params["eta"] * risk
    if name == "quadratic_penalty":  # the worked example of hazardval/examples/quadratic_penalty.py
        return shannon_info - params["eta"] * risk ** 2
    raise KeyError(name)


def information_kind(name, params):
    """(alpha, beta) of the entropy an objective values: alpha None for Shannon."""
    if name == "behavioral":
        return params["alpha"], params.get("beta", 1.0)
    return None, 1.0


# --------------------------------------------------------------------------- planner
def walk(start, actions, n):
    """Positions after each action from the flat cell ``start``; None if the path leaves the grid."""
    r, c = divmod(int(start), n)
    positions = []
    for a in actions:
        r, c = r + MOVES[a][0], c + MOVES[a][1]
        if not (0 <= r < n and 0 <= c < n):
            return None
        positions.append(r * n + c)
    return positions


def entered_cells(start, positions):
    """Unique entered cells in entry order, the start excluded."""
    return [c for c in unique_in_order(positions) if c != start]


@dataclass
class BrutePlan:
    actions: tuple
    action_names: tuple
    positions: list
    cells: list
    end: int
    information: float
    failure_risk: float
    value: float
    n_candidates: int


def self_avoiding(start, positions):
    """No move into a cell visited before (the start included); a stay is not a move."""
    visited = [start]
    previous = start
    for p in positions:
        if p != previous and p in visited:
            return False
        visited.append(p)
        previous = p
    return True


def brute_force_plan(belief, lethality, start, name, params, horizon, connectivity=4,
                     p_tp=0.9, p_fp=0.05, tie=TIE, readings=None, malfunction=0.05, *, score=None, kind=None):
    """Score every action sequence of length ``horizon`` that stays on the grid; return
    the first (in itertools.product order) whose J is within ``tie`` of the maximum, or
    None when no sequence is feasible (every J is -inf, or no sequence exists).

    J is :func:`objective_value` of ``name``, or ``score(information, risk)`` when given
    (the registry-driven contract tests pass a registered objective's own score, so that
    an objective this module does not know is still searched by brute force); ``kind``
    is then the ``(alpha, beta)`` of its entropy (alpha None for Shannon).
    """
    r = readings_of(readings)
    belief = flat(belief)
    size = len(belief)
    n = math.isqrt(size)
    assert n * n == size
    lethality = _lethality_list(lethality, belief)
    if isinstance(start, (tuple, list)):
        start = start[0] * n + start[1]
    alpha, beta = information_kind(name, params) if kind is None else kind
    if score is None:
        def score(information, risk):
            return objective_value(name, params, information, information, risk, r, malfunction=malfunction,
                                   horizon=horizon)
    gains = [cell_gain(q, p_tp, p_fp, alpha, beta) for q in belief]
    alphabet = [a for a in range(1 + connectivity) if r["allow_stay"] or a != 0]
    candidates = []
    for actions in itertools.product(alphabet, repeat=horizon):
        positions = walk(start, actions, n)
        if positions is None:
            continue
        if r["self_avoiding"] and not self_avoiding(start, positions):
            continue
        cells = ([start] if r["start_in_path"] else []) + entered_cells(start, positions)
        information = sum(gains[c] for c in cells)
        survive = 1.0
        for c in cells:
            survive *= 1.0 - belief[c] * lethality[c]
        risk = 1.0 - survive
        value = score(information, risk)
        candidates.append((actions, positions, cells, information, risk, value))
    if not candidates or max(v[-1] for v in candidates) == -math.inf:
        return None
    best = max(v[-1] for v in candidates)
    for actions, positions, cells, information, risk, value in candidates:
        if value >= best - tie:
            return BrutePlan(
                actions=actions,
                action_names=tuple(ACTIONS[a] for a in actions),
                positions=positions,
                cells=cells,
                end=positions[-1],
                information=information,
                failure_risk=risk,
                value=value,
                n_candidates=len(candidates),
            )
    raise AssertionError("unreachable")


def distinct_entered_sets(horizon, connectivity=4):
    """Map: frozenset of entered offsets (unbounded grid) -> first action sequence realising it."""
    first = {}
    for actions in itertools.product(range(1 + connectivity), repeat=horizon):
        r = c = 0
        cells = set()
        for a in actions:
            r, c = r + MOVES[a][0], c + MOVES[a][1]
            if (r, c) != (0, 0):
                cells.add((r, c))
        first.setdefault(frozenset(cells), actions)
    return first


# --------------------------------------------------------------------------- episode
@dataclass
class NaiveRun:
    metrics: dict
    final_belief: list
    starts: list
    planned_cells: list
    executed_steps: list
    causes: list
    observations: list  # per deployment: list of 1/0/-1 per step
    planned_information: list
    planned_risk: list
    beliefs: list  # belief at the start of each deployment


def run_episode(hazards, lethality, prior, base, key, name, params, *, horizon, deployments,
                connectivity=4, p_tp=0.9, p_fp=0.05, malfunction=0.05, readings=None):
    """One failure-truncated run with plain loops, the brute-force planner and the
    counter-based uniforms ``counter_uniform(key, deployment, step, stream)``: streams 0
    malfunction, 1 hazard, 2 observation at each step; 3 hazard and 4 observation of the
    start (step 0) when the start is in the path."""
    r = readings_of(readings)
    hazards = [bool(v) for v in np.asarray(hazards).ravel()]
    belief = flat(prior)
    prior = list(belief)
    size = len(belief)
    n = math.isqrt(size)
    lethality = _lethality_list(lethality, belief)
    base = base[0] * n + base[1] if isinstance(base, (tuple, list)) else int(base)
    base_r, base_c = divmod(base, n)
    m = dict.fromkeys(METRICS, 0.0)
    out = NaiveRun(m, None, [], [], [], [], [], [], [], [])

    def observe(cell, step, stream):
        y = counter_uniform(key, d, step, stream) < (p_tp if hazards[cell] else p_fp)
        belief[cell] = posterior(belief[cell], y, p_tp, p_fp)
        m["observations"] += 1
        return int(y)

    position = base
    for d in range(deployments):
        out.beliefs.append(list(belief))
        out.starts.append(position)
        chosen = brute_force_plan(belief, lethality, position, name, params, horizon, connectivity, p_tp, p_fp,
                                  readings=r, malfunction=malfunction)
        if chosen is None:  # no feasible path: the robot stays put
            positions, entered = [position] * horizon, []
            visited = [position] if r["start_in_path"] else []
            risk = 1.0 - (1.0 - belief[position] * lethality[position]) if r["start_in_path"] else 0.0
            alpha, beta = information_kind(name, params)
            information = cell_gain(belief[position], p_tp, p_fp, alpha, beta) if r["start_in_path"] else 0.0
        else:
            positions, visited = chosen.positions, chosen.cells
            entered = [c for c in visited if not (r["start_in_path"] and c == position)]
            risk, information = chosen.failure_risk, chosen.information
        m["noops"] += not entered
        out.planned_cells.append(list(positions))
        if chosen is None and r["infeasible"] == "skip":  # nothing happens
            out.planned_information.append(0.0)
            out.planned_risk.append(0.0)
            out.executed_steps.append(0)
            out.causes.append("none")
            out.observations.append([-1] * horizon)
            continue
        out.planned_information.append(information)
        out.planned_risk.append(risk)
        m["hazard_risk"] += risk
        draws = len(entered) if r["malfunction_per"] == "cell" else horizon
        m["total_risk"] += 1.0 - (1.0 - risk) * (1.0 - malfunction) ** draws
        m["planned_observations"] += len(visited)
        seen = []
        steps, cause, obs = horizon, "none", []
        if r["start_in_path"]:
            seen.append(position)
            if hazards[position] and counter_uniform(key, d, 0, 3) < lethality[position]:
                steps, cause = 0, "hazard"
                if r["failure_observed"]:
                    observe(position, 0, 4)
            else:
                observe(position, 0, 4)
        if cause == "none":
            for k, cell in enumerate(positions):
                new = cell != position and cell not in seen
                broke = (new or r["malfunction_per"] == "step") and counter_uniform(key, d, k, 0) < malfunction
                exposed = new or r["hazard_strikes"] == "every_visit"
                struck = exposed and hazards[cell] and counter_uniform(key, d, k, 1) < lethality[cell]
                if broke or struck:
                    cause = "both" if broke and struck else ("hazard" if struck else "malfunction")
                    steps = k
                    if r["failure_observed"] and new:
                        obs.append(observe(cell, k, 2))
                    break
                if new:
                    seen.append(cell)
                    obs.append(observe(cell, k, 2))
                else:
                    obs.append(-1)
                row, col = divmod(cell, n)
                m["max_distance"] = max(m["max_distance"], abs(row - base_r) + abs(col - base_c))
        if cause != "none":
            m["losses"] += 1
            m["hazard_losses"] += cause in ("hazard", "both")
            m["malfunction_losses"] += cause in ("malfunction", "both")
        obs += [-1] * (horizon - len(obs))
        out.executed_steps.append(steps)
        out.causes.append(cause)
        out.observations.append(obs)
        position = base if cause != "none" or r["restart"] == "base" else positions[-1]
    m["entropy_reduction"] = sum(entropy(q) for q in prior) - sum(entropy(q) for q in belief)
    out.final_belief = belief
    return out
