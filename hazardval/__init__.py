"""hazardval: behavioral valuation for hazardous robotic exploration.

The reproducible companion to "When Information is Worth the Risk: Behavioral
Valuation for Hazardous Robotic Exploration". The subpackages follow the paper's layers:

- :mod:`hazardval.model`: the model, one module per layer: ``scenario`` and ``world``
  (settings, hazard structures), ``belief`` (sensor, Bayes update), ``information``
  (entropies, Prelec weighting, gains, risks), ``objectives`` (the valuation layer: a
  registry, one function per objective), ``planner`` (exact), ``execution``
  (failure-truncated runs), with the shared ``kernels`` and ``validation``;
- :mod:`hazardval.paper`: the paper's reported numbers and stated settings, as data;
- :mod:`hazardval.experiments`: the Stage 1 / Stage 2 sweeps (``stages``, ``sweep``) as datasets;
- :mod:`hazardval.analysis`: tables, the paper comparison, degeneracy, the frontier, the
  claims, the theory figures and the case study (it reads datasets);
- :mod:`hazardval.study`: calibration, fit, robustness and the negative controls' sweeps
  (it runs sweeps and analyses them);
- :mod:`hazardval.book`: charts, the offline book assets, the Sphinx extension, the build, ``reproduce``;
- :mod:`hazardval.reference` (a plain NumPy version of the model) and :mod:`hazardval.bench`.

The everyday API is flat: ``import hazardval as hv``; ``hv.Scenario``, ``hv.simulate``, ``hv.plan``.
"""

from .errors import BuildError, ClusterError, HazardvalError, InputError, OutputError
from .model.belief import bayes_update, observation_probability
from .model.execution import METRICS, RunResult, execute_path, simulate, simulate_seeds
from .model.information import (
    behavioral_entropy,
    behavioral_information_gain,
    exposure_risk,
    failure_risk,
    path_information,
    prelec_weight,
    shannon_entropy,
    shannon_information_gain,
)
from .model.objectives import OBJECTIVES, Objective, evaluate, make_objective, parse_objective, register
from .model.planner import Plan, path_template, plan, sequence_rank, walk
from .model.scenario import STRUCTURES, Scenario
from .model.world import World, make_world



def _version() -> str:
    """The version of the installed distribution: pyproject.toml's ``version``, the only place it is written."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hazardval")
    except PackageNotFoundError:  # a source checkout on sys.path, not installed: read pyproject.toml beside it
        import tomllib
        from pathlib import Path

        try:
            pyproject = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
            return pyproject["project"]["version"]
        except (OSError, ValueError, KeyError):
            return "0+unknown"


__version__ = _version()

# Re-exports from the heavier layers, imported on first use so that ``import hazardval``
# stays light (no pandas, xarray, dask or the analysis and book layers): name -> module.
_LAZY = {"candidate_paths": "hazardval.analysis.paths"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "BuildError", "ClusterError", "HazardvalError", "InputError", "METRICS", "OutputError", "OBJECTIVES", "STRUCTURES", "Objective", "Plan", "RunResult", "Scenario", "World",
    "bayes_update", "behavioral_entropy", "behavioral_information_gain", "candidate_paths", "evaluate",
    "execute_path", "exposure_risk", "failure_risk", "make_objective", "make_world", "observation_probability",
    "parse_objective", "path_information", "path_template", "plan", "prelec_weight", "register",
    "sequence_rank", "shannon_entropy", "shannon_information_gain", "simulate", "simulate_seeds", "walk",
]
