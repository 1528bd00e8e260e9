"""Analysis: the paper's tables, the frontier, the theory figures and the case study.

- :mod:`~hazardval.analysis.tables`: aggregates with bootstrap CIs, the paper's numbers and the
  comparison, degeneracy, the Pareto frontier, the claims and the settings table;
- :mod:`~hazardval.analysis.theory`: the theory figures (Prelec curves, candidate paths, switching);
- :mod:`~hazardval.analysis.casestudy`: the case-study search.
"""

from . import casestudy, theory
from .tables import (
    CLAIM_DEFAULTS,
    COLUMN_TITLES,
    DEGENERACY_DEFAULTS,
    PAPER_COLUMNS,
    PAPER_SETTINGS,
    PAPER_TABLES,
    REGIME_DEFAULTS,
    SCENARIO_DIMS,
    STAGE_NAMES,
    aggregate,
    behavioral_regimes,
    claims_markdown,
    compare_with_paper,
    dataset_summary,
    degenerate,
    display_name,
    family,
    format_comparison,
    format_table,
    frontier_frequency,
    frontier_membership,
    nondominated,
    paper_claims,
    pooled,
    pooled_points,
    scenario_means,
    settings_markdown,
    settings_table,
)

__all__ = ["casestudy", "theory", 'CLAIM_DEFAULTS', 'COLUMN_TITLES', 'DEGENERACY_DEFAULTS', 'PAPER_COLUMNS', 'PAPER_SETTINGS', 'PAPER_TABLES', 'REGIME_DEFAULTS', 'SCENARIO_DIMS', 'STAGE_NAMES', 'aggregate', 'behavioral_regimes', 'claims_markdown', 'compare_with_paper', 'dataset_summary', 'degenerate', 'display_name', 'family', 'format_comparison', 'format_table', 'frontier_frequency', 'frontier_membership', 'nondominated', 'paper_claims', 'pooled', 'pooled_points', 'scenario_means', 'settings_markdown', 'settings_table']
