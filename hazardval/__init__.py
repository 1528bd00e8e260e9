"""hazardval: behavioral valuation for hazardous robotic exploration.

The reproducible companion to "When Information is Worth the Risk: Behavioral
Valuation for Hazardous Robotic Exploration". One module per layer of the paper:

- :mod:`hazardval.scenario` and :mod:`hazardval.world`: settings, hazard structures, worlds;
- :mod:`hazardval.belief`: the noisy binary sensor and the exact Bayes update;
- :mod:`hazardval.information`: entropies, Prelec weighting, information gains, risks;
- :mod:`hazardval.objectives`: the valuation layer (a registry of objectives);
- :mod:`hazardval.planner`: the exact finite-horizon planner;
- :mod:`hazardval.execution`: failure-truncated execution and the run metrics;
- :mod:`hazardval.stages` and :mod:`hazardval.experiments`: the Stage 1 / Stage 2 sweeps as datasets;
- :mod:`hazardval.analysis`: tables, the paper comparison, degeneracy and the frontier;
- :mod:`hazardval.theory` and :mod:`hazardval.casestudy`: the paper's theory figures and case study;
- :mod:`hazardval.charts`: altair charts; :mod:`hazardval.book` and :mod:`hazardval.reproduce`: the book.
"""

from .belief import bayes_update, observation_probability
from .execution import METRICS, RunResult, execute_path, simulate, simulate_seeds
from .information import (
    behavioral_entropy,
    behavioral_information_gain,
    exposure_risk,
    failure_risk,
    path_information,
    prelec_weight,
    shannon_entropy,
    shannon_information_gain,
)
from .objectives import OBJECTIVES, Method, evaluate, method, parse_method, register
from .planner import Plan, candidate_paths, path_template, plan, walk
from .scenario import STRUCTURES, Scenario
from .world import World, make_world

__version__ = "0.1.0"

__all__ = [
    "METRICS", "OBJECTIVES", "STRUCTURES", "Method", "Plan", "RunResult", "Scenario", "World",
    "bayes_update", "behavioral_entropy", "candidate_paths", "evaluate", "execute_path", "behavioral_information_gain", "exposure_risk",
    "failure_risk", "make_world", "method", "observation_probability", "parse_method",
    "path_information", "path_template", "plan", "prelec_weight", "register",
    "shannon_entropy", "shannon_information_gain", "simulate", "simulate_seeds", "walk",
]
