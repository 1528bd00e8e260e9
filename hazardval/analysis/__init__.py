"""Analysis: the paper's tables, the frontier, the claims, the theory figures and the case study.

One concern per module, imported in this order (each reads only those above it):

- :mod:`~hazardval.analysis.statistics`: means with stratified bootstrap intervals,
  scenario and pooled means, the readers of a sweep the other modules share;
- :mod:`~hazardval.analysis.comparison`: our means beside the paper's tables;
- :mod:`~hazardval.analysis.pareto`: the Pareto and degeneracy rules on plain arrays;
- :mod:`~hazardval.analysis.frontier`: degenerate policies, the filtered non-degenerate
  Pareto frontier, pooled points and the Behavioral regimes;
- :mod:`~hazardval.analysis.claims`: the paper's claims, one function per claim
  (registry :data:`CLAIMS`) returning a :class:`Claim` record;
- :mod:`~hazardval.analysis.report`: the settings table (a template fed from the
  recorded :class:`~hazardval.Scenario`) and the dataset summary;
- :mod:`~hazardval.analysis.theory`: the theory figures (Prelec curves, candidate paths, switching);
- :mod:`~hazardval.analysis.casestudy`: the case-study search;
- :mod:`~hazardval.analysis.paths`: every candidate path of one decision as a table.

The paper's numbers are :mod:`hazardval.paper`, below this layer; what runs sweeps to analyse
them (calibration, fit, robustness, the negative controls' sweeps) is :mod:`hazardval.study`, above it.

Every public name of the first five is importable from here (``hazardval.analysis.X``).
"""

from ..experiments.schema import SCENARIO_DIMS
from . import casestudy, claims, comparison, frontier, pareto, paths, report, statistics, theory
# The claims about mechanisms and regimes register into claims.CLAIMS after claims.py's own: importing
# any module of this package runs this first, so the registry always holds every claim.
from . import mechanism_claims  # noqa: F401
from .claims import (
    BOOTSTRAP_DEFAULTS,
    CLAIM_COLUMNS,
    CLAIM_DEFAULTS,
    CLAIMS,
    CONTROLS,
    Check,
    Claim,
    ClaimData,
    Control,
    Criterion,
    claim_data,
    claim_thresholds,
    claims_frame,
    claims_markdown,
    evaluate_claims,
    implementation_checks,
)
from .comparison import compare_with_paper, departures_from_paper
from .frontier import (
    DEGENERACY_DEFAULTS,
    REGIME_DEFAULTS,
    SHANNON_LABELS,
    behavioral_regimes,
    degeneracy_thresholds,
    degenerate,
    family,
    frontier_frequency,
    frontier_membership,
    noop_fraction,
    pooled_points,
    regime_fractions,
    shannon_reference,
)
from .report import SETTINGS_TEMPLATE, dataset_summary, settings_markdown, settings_table
from .statistics import (
    aggregate,
    format_table,
    n_scenarios,
    objective_labels,
    pooled,
    recorded_parameters,
    recorded_scenario,
    run_values,
    scenario_means,
)

__all__ = [
    # modules
    "casestudy", "claims", "comparison", "frontier", "pareto", "paths", "report", "statistics", "theory",
    # statistics
    "SCENARIO_DIMS", "aggregate", "format_table", "n_scenarios", "objective_labels", "pooled",
    "recorded_parameters", "recorded_scenario", "run_values", "scenario_means",
    # comparison
    "compare_with_paper", "departures_from_paper",
    # frontier
    "DEGENERACY_DEFAULTS", "REGIME_DEFAULTS", "SHANNON_LABELS", "behavioral_regimes", "degeneracy_thresholds",
    "degenerate", "family", "frontier_frequency", "frontier_membership", "noop_fraction",
    "pooled_points", "regime_fractions", "shannon_reference",
    # claims
    "BOOTSTRAP_DEFAULTS", "CLAIM_COLUMNS", "CLAIM_DEFAULTS", "CLAIMS", "CONTROLS", "Check", "Claim", "ClaimData",
    "Control", "Criterion", "claim_data", "claim_thresholds", "claims_frame", "claims_markdown", "evaluate_claims",
    "implementation_checks",
    # report
    "SETTINGS_TEMPLATE", "dataset_summary", "settings_markdown", "settings_table",
]
