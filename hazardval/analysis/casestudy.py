"""Case-study layer: searches over real runs for illustrative decision points.

Two searches over the per-deployment traces of :func:`hazardval.simulate`:

- :func:`find_concept_decision`: a belief and start where several objectives choose
  different paths (the theory notebook's concept figure, paper fig. concept);
- :func:`find_case_study`: a decision point where, from the same world, belief and
  start, the Shannon plan fails early under the simulator's common random numbers while
  a Behavioral plan completes all its planned observations (paper fig.
  valuation_case_study). Both plans are executed with :func:`hazardval.execute_path`
  using that deployment's draws, so the comparison meets exactly the same luck.

Nothing is hard-coded: both functions scan the seeds and deployments they are given and
report what they found (or raise :class:`CaseStudyNotFound` saying what was searched).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from ..errors import HazardvalError, InputError
from ..model.validation import check_int, check_real, check_sequence
from ..model.execution import CAUSES, execute_path, simulate
from ..model.objectives import parse_objective
from ..model.planner import plan, walk
from ..model.scenario import Scenario, check_scenario

from ..model.world import World

__all__ = ["CaseStudy", "CaseStudyNotFound", "find_concept_decision", "find_case_study"]


class CaseStudyNotFound(HazardvalError, LookupError):
    """No decision point of the searched seeds and deployments meets the criteria."""


#: The failure causes of :func:`hazardval.execute_path` (every cause but ``"none"``).
FAILURE_CAUSES = tuple(cause for cause in CAUSES if cause != "none")


def _ints(name, values, *, low=None, high=None):
    """A non-empty list of integers, each checked by :func:`check_int`."""
    return check_sequence(name, values, check_int, kind="integers", low=low, high=high)


def _labels(name, values):
    """A non-empty list of objective labels or Objectives."""
    values = [values] if isinstance(values, str) else list(values)
    if not values:
        raise InputError(f"{name} must not be empty")
    return values


def check_deployments(scenario, deployments, name="deployments") -> list:
    """All of the scenario's deployments (None), the first ``N`` (a count), or the ones given (their indices)."""
    if deployments is None:
        return list(range(scenario.deployments))
    if isinstance(deployments, (int, np.integer)) and not isinstance(deployments, bool):
        return list(range(check_int(name, deployments, low=1, high=scenario.deployments)))
    return _ints(name, deployments, low=0, high=scenario.deployments - 1)


def _plan(scenario, belief, lethality, start, chosen):
    # The scenario's readings too (start in the path, stays, self-avoidance, chance readings), as the simulator plans.
    return plan(belief, lethality, start, chosen, scenario=scenario)


def _decisions(scenario, source, seed, deployments):
    """The decision points of one source run: ``(run, deployment, belief, start)``."""
    run = simulate(scenario, source, int(seed), trace=True)
    for d in deployments:
        yield run, d, run.trace["belief"].values[d], int(run.trace["start"].values[d])


def _most_distinct(scenario, objectives, source, seeds, deployments):
    """``(best decision, decisions searched)``: stops at the first where every objective differs."""
    best, searched = None, 0
    for seed in seeds:
        for run, d, belief, start in _decisions(scenario, source, seed, deployments):
            choices = {m.label: _plan(scenario, belief, run.world.lethality, start, m).cells for m in objectives}
            searched += 1
            distinct = len({frozenset(c) for c in choices.values()})
            if best is None or distinct > best["n_distinct"]:
                best = {"seed": int(seed), "deployment": int(d), "start": start, "belief": belief.copy(),
                        "world": run.world, "n_distinct": distinct, "choices": choices}
            if distinct == len(objectives):
                return best, searched
    return best, searched


def find_concept_decision(scenario: Scenario, objectives, seeds, *, source="shannon", deployments=None):
    """The decision point (belief, start) where ``objectives`` choose the most distinct paths.

    Scans the deployments of ``source`` runs for each seed; at each, plans every objective
    from the deployment's belief and start and counts distinct chosen cell sets. The
    first decision (in seed, then deployment order) with the most distinct choices wins.

    Parameters
    ----------
    scenario : Scenario
    objectives : sequence of str or Objective
    seeds : sequence of int
    source : str or Objective, default ``"shannon"``
        The objective whose runs provide the beliefs.
    deployments : int or sequence of int, optional
        Deployments to consider: the first ``N`` (a count) or their indices (default all).

    Returns
    -------
    dict
        ``seed``, ``deployment``, ``start`` (flat index), ``belief`` ((n, n) array),
        ``world`` (:class:`hazardval.World`), ``n_distinct``, ``choices`` (label -> cells),
        ``searched`` (decisions examined), ``source`` (label).
    """
    scenario = check_scenario(scenario)
    objectives = [parse_objective(m) for m in _labels("objectives", objectives)]
    source = parse_objective(source)
    seeds = _ints("seeds", seeds, low=0)
    deployments = check_deployments(scenario, deployments)
    best, searched = _most_distinct(scenario, objectives, source, seeds, deployments)
    if best is None:
        raise CaseStudyNotFound("find_concept_decision: no seeds or deployments to search")
    best["searched"] = searched
    best["source"] = source.label
    return best


def _search(scenario, shannon_objective, behavioral_objective, seeds, sources, deployments):
    """Plan and execute both objectives at every decision point of the source runs.

    For each seed and each source objective's run, and each deployment ``d``: both objectives
    plan from the run's belief and start at ``d``; both plans are executed with
    :func:`hazardval.execute_path` under the draws of ``(scenario, seed, d)``.

    Returns a pandas.DataFrame, one row per decision: ``seed``, ``source``, ``deployment``,
    ``start``, and per objective ``x`` in {``shannon``, ``behavioral``}: ``x_planned`` (cells
    the path would observe), ``x_observed``, ``x_steps``, ``x_cause``, ``x_information``,
    ``x_risk``; ``same_path`` (equal entered-cell sets); and, keyed by ``(seed, source label,
    deployment)``, each decision's ``(run, belief, start, plans, outcomes)`` (plans and
    outcomes by objective label).
    """
    import pandas as pd

    scenario = check_scenario(scenario)
    shannon_objective = parse_objective(shannon_objective)
    behavioral_objective = parse_objective(behavioral_objective)
    seeds = _ints("seeds", seeds, low=0)
    sources = [parse_objective({"shannon": shannon_objective, "behavioral": behavioral_objective}.get(s, s))
               for s in _labels("sources", sources)]
    deployments = check_deployments(scenario, deployments)
    rows, decisions = [], {}
    for seed in seeds:
        for source in sources:
            for run, d, belief, start in _decisions(scenario, source, seed, deployments):
                row = {"seed": int(seed), "source": source.label, "deployment": int(d), "start": start}
                cells, plans, outcomes = {}, {}, {}
                for key, chosen in (("shannon", shannon_objective), ("behavioral", behavioral_objective)):
                    p = _plan(scenario, belief, run.world.lethality, start, chosen)
                    outcome = execute_path(scenario, run.world, belief, start, p.actions, int(seed), int(d))
                    cells[key] = frozenset(p.cells)
                    plans[chosen.label], outcomes[chosen.label] = p, outcome
                    row.update({f"{key}_planned": outcome["planned"], f"{key}_observed": outcome["observed"],
                                f"{key}_steps": outcome["steps"], f"{key}_cause": outcome["cause"],
                                f"{key}_information": p.information, f"{key}_risk": p.failure_risk})
                row["same_path"] = cells["shannon"] == cells["behavioral"]
                rows.append(row)
                decisions[(int(seed), source.label, int(d))] = (run, belief, start, plans, outcomes)
    return pd.DataFrame(rows), decisions


@dataclass(frozen=True)
class CaseStudy:
    """One decision point where the two objectives' plans meet different fates.

    Attributes
    ----------
    scenario : Scenario
    seed, deployment : int
        The run and deployment whose belief, start and execution draws are used.
    source : str
        Label of the objective whose run provided the belief.
    start : int
        Flat index of the start cell.
    belief : (n, n) ndarray
        The belief at the start of the deployment.
    world : World
    plans : dict
        Objective label -> :class:`hazardval.Plan`.
    outcomes : dict
        Objective label -> :func:`hazardval.execute_path` result.
    objectives : tuple of str
        ``(shannon label, behavioral label)``.
    candidates : pandas.DataFrame
        Every decision meeting the criteria (best first).
    searched : int
        Number of decision points examined.
    """

    scenario: Scenario
    seed: int
    deployment: int
    source: str
    start: int
    belief: np.ndarray
    world: World
    plans: dict
    outcomes: dict
    objectives: tuple
    candidates: object = field(repr=False)
    searched: int = 0

    def _walks(self):
        """Objective label -> (positions after each step, unique entered cells) of its plan."""
        return {label: walk(self.start, self.plans[label].actions, self.scenario.grid_size, self.scenario.connectivity,
                            self.scenario.allow_stay)
                for label in self.objectives}

    def summary(self):
        """A small table: per objective, planned information and risk, k/n observations, failure."""
        import pandas as pd

        rows = []
        walks = self._walks()
        for label in self.objectives:
            p, o = self.plans[label], self.outcomes[label]
            failed_at = _failure_cell(walks[label][0], o)
            rows.append({"objective": label, "actions": ",".join(p.actions),
                         "planned information": p.information, "planned R_fail": p.failure_risk,
                         "observations": f"{o['observed']}/{o['planned']}", "steps": f"{o['steps']}/{len(p.actions)}",
                         "failure": o["cause"], "failure cell": failed_at})
        return pd.DataFrame(rows)

    def to_dataset(self):
        """The case study as an :class:`xarray.Dataset` (world, belief, both paths, outcomes)."""
        import xarray as xr

        n = self.scenario.grid_size
        H = self.scenario.horizon
        positions = np.full((2, H), -1, dtype=np.int64)
        entered = np.full((2, H), -1, dtype=np.int64)
        observation = np.full((2, H), -1, dtype=np.int64)
        info, risk, steps, observed, planned, failure_cell, cause, actions = [], [], [], [], [], [], [], []
        walks = self._walks()
        for i, label in enumerate(self.objectives):
            p, o = self.plans[label], self.outcomes[label]
            pos, cells = walks[label]
            positions[i, :len(pos)] = pos
            entered[i, :len(cells)] = cells
            seen = dict(o["observations"])
            for k, c in enumerate(pos):
                if k < o["steps"] and c in seen and c in cells and pos.index(c) == k:
                    observation[i, k] = seen[c]
            info.append(p.information)
            risk.append(p.failure_risk)
            steps.append(o["steps"])
            observed.append(o["observed"])
            planned.append(o["planned"])
            failure_cell.append(_failure_cell(pos, o))
            cause.append(o["cause"])
            actions.append(",".join(p.actions))
        dims = ("objective", "step")
        return xr.Dataset(
            {
                "hazards": (("row", "col"), self.world.hazards.astype(np.int8), {"description": "latent hazard Z_c"}),
                "lethality": (("row", "col"), self.world.lethality),
                "belief": (("row", "col"), self.belief, {"description": "hazard belief at the decision"}),
                "path_cells": (dims, positions, {"description": "flat cell after each planned step"}),
                "entered_cells": (dims, entered, {"description": "unique entered cells in order (-1 pad)"}),
                "observation": (dims, observation, {"description": "observation at the step: 1, 0, -1 none"}),
                "planned_information": (("objective",), np.array(info), {"units": "nats"}),
                "planned_risk": (("objective",), np.array(risk), {"description": "R_fail of the planned path"}),
                "executed_steps": (("objective",), np.array(steps)),
                "observed": (("objective",), np.array(observed)),
                "planned_observations": (("objective",), np.array(planned)),
                "failure_cell": (("objective",), np.array(failure_cell), {"description": "-1 when none"}),
                "failure_cause": (("objective",), np.array(cause, dtype=object).astype(str)),
                "actions": (("objective",), np.array(actions, dtype=object).astype(str)),
            },
            coords={"objective": list(self.objectives), "step": np.arange(1, H + 1), "row": np.arange(n),
                    "col": np.arange(n)},
            attrs={"seed": self.seed, "deployment": self.deployment, "source": self.source,
                   "start": self.start, "grid_size": n, "searched": self.searched,
                   "scenario": json.dumps(self.scenario.parameters())},
        )


def _failure_cell(positions, outcome):
    """Cell where the robot was lost (-1 when it completed the path); ``positions`` of :func:`hazardval.walk`."""
    if outcome["cause"] == "none":
        return -1
    return int(positions[outcome["steps"]])


def case_search_criteria(scenario, shannon_objective, behavioral_objective, seeds, *, sources=("shannon",),
                         deployments=None, max_shannon_fraction=0.25, min_shannon_observations=0,
                         shannon_causes=("hazard", "both"), min_behavioral_observations=None) -> tuple:
    """The arguments of :func:`find_case_study`, checked, in its order (``scenario`` to
    ``min_behavioral_observations``); ``sources`` parsed into objectives. The case-study page checks its
    parameters with it, before any run."""
    scenario = check_scenario(scenario)
    shannon_objective = parse_objective(shannon_objective)
    behavioral_objective = parse_objective(behavioral_objective)
    shannon_causes = _labels("shannon_causes", shannon_causes)
    for cause in shannon_causes:
        if cause not in FAILURE_CAUSES:
            raise InputError(f"shannon_causes must hold causes among {', '.join(FAILURE_CAUSES)}; got {cause!r}")
    if min_behavioral_observations is None:
        min_behavioral_observations = max(1, scenario.horizon - 1)
    named = {"shannon": shannon_objective, "behavioral": behavioral_objective}
    return (scenario, shannon_objective, behavioral_objective, _ints("seeds", seeds, low=0),
            [parse_objective(named.get(s, s)) for s in _labels("sources", sources)],
            check_deployments(scenario, deployments),
            check_real("max_shannon_fraction", max_shannon_fraction, low=0.0, high=1.0),
            check_int("min_shannon_observations", min_shannon_observations, low=0), shannon_causes,
            check_int("min_behavioral_observations", min_behavioral_observations, low=0))


def find_case_study(scenario: Scenario, shannon_objective, behavioral_objective, seeds, *, sources=("shannon",),
                    deployments=None, max_shannon_fraction=0.25, min_shannon_observations=0,
                    shannon_causes=("hazard", "both"), min_behavioral_observations=None):
    """Search real runs for a decision where Shannon fails early and Behavioral completes.

    A decision point (seed, source run, deployment) qualifies when, from its belief and
    start, under the deployment's common random numbers:

    - the Shannon plan fails (cause in ``shannon_causes``) having observed at most
      ``max_shannon_fraction`` of its planned cells and at least
      ``min_shannon_observations``;
    - the Behavioral plan completes every step and observes all its planned cells, at
      least ``min_behavioral_observations`` of them (default: ``horizon - 1``).

    Among qualifying decisions the best has, in order: the most Behavioral
    observations, the fewest Shannon observations, the largest Shannon planned risk; ties
    go to the first found (seed, source, deployment order).

    Parameters
    ----------
    scenario : Scenario
    shannon_objective, behavioral_objective : str or Objective
    seeds : sequence of int
    sources : sequence of str, default ``("shannon",)``
        Whose runs provide the beliefs: ``"shannon"``, ``"behavioral"`` or any label.
    deployments : sequence of int, optional
    max_shannon_fraction : float, default 0.25
    min_shannon_observations : int, default 0
        E.g. 1 for the paper's "1/8": Shannon observes one cell, then is lost.
    shannon_causes : sequence of str, default ``("hazard", "both")``
        Failure causes that count (add ``"malfunction"`` to accept malfunctions).
    min_behavioral_observations : int, optional

    Returns
    -------
    CaseStudy

    Raises
    ------
    CaseStudyNotFound
        No decision qualifies; the message says what was searched and how close it came.
    """
    (scenario, shannon_objective, behavioral_objective, seeds, sources, deployments, max_shannon_fraction,
     min_shannon_observations, shannon_causes, min_behavioral_observations) = case_search_criteria(
        scenario, shannon_objective, behavioral_objective, seeds, sources=sources, deployments=deployments,
        max_shannon_fraction=max_shannon_fraction, min_shannon_observations=min_shannon_observations,
        shannon_causes=shannon_causes, min_behavioral_observations=min_behavioral_observations)
    table, decisions = _search(scenario, shannon_objective, behavioral_objective, seeds, sources, deployments)
    if table.empty:
        raise CaseStudyNotFound("find_case_study: no seeds or deployments to search")
    shannon_fail = (table["shannon_cause"].isin(list(shannon_causes))
                    & (table["shannon_observed"] <= max_shannon_fraction * table["shannon_planned"])
                    & (table["shannon_observed"] >= min_shannon_observations))
    behavioral_ok = ((table["behavioral_cause"] == "none")
                     & (table["behavioral_observed"] == table["behavioral_planned"])
                     & (table["behavioral_observed"] >= min_behavioral_observations))
    found = table[shannon_fail & behavioral_ok & ~table["same_path"]]
    if found.empty:
        raise CaseStudyNotFound(
            f"find_case_study: no case found among {len(table)} decision points (seeds {seeds}, sources "
            f"{list(sources)}, horizon {scenario.horizon}): Shannon ({shannon_objective.label}) failed early "
            f"(cause in {list(shannon_causes)}, >= {min_shannon_observations} and <= {max_shannon_fraction:g} of "
            f"its planned observations) at "
            f"{int(shannon_fail.sum())}, Behavioral ({behavioral_objective.label}) completed >= "
            f"{min_behavioral_observations} observations at {int(behavioral_ok.sum())}, both at 0. "
            "Try more seeds, another horizon, or looser criteria.")
    found = found.assign(_order=np.arange(len(found))).sort_values(
        ["behavioral_observed", "shannon_observed", "shannon_risk", "_order"],
        ascending=[False, True, False, True], kind="stable").drop(columns="_order")
    best = found.iloc[0]
    seed, source, d = int(best["seed"]), str(best["source"]), int(best["deployment"])
    run, belief, start, plans, outcomes = decisions[(seed, source, d)]
    return CaseStudy(scenario=scenario, seed=seed, deployment=d, source=source, start=start, belief=belief.copy(),
                     world=run.world, plans=plans, outcomes=outcomes,
                     objectives=(shannon_objective.label, behavioral_objective.label),
                     candidates=found.reset_index(drop=True),
                     searched=len(table))
