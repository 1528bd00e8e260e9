"""The paper's numbering: its figures, tables and equations by number, caption and LaTeX label.

The book shows each of the paper's Figures 1-6 and Tables 1-3 under the paper's number and
caption, and cites them as the paper does ("Fig. 5(a)", "Table 2", "Eq. (11)"), never by
LaTeX label. The captions below are the paper's (``paper.tex``), with its inline math
written as MyST ``$...$``; the tests compare them with the manuscript.

A chapter added later (for example a calibration notebook) cites the same registry, so
its numbers stay the paper's.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ..errors import InputError


@dataclass(frozen=True)
class PaperItem:
    """One figure or table of the paper.

    Attributes
    ----------
    kind : {"Fig.", "Table"}
        How the text cites it.
    number : int
        The paper's number.
    label : str
        The paper's LaTeX label (``fig:stage1_results``), for traceability only.
    caption : str
        The paper's caption (MyST inline math); for a figure with panels, the part that
        precedes the first panel.
    panels : dict
        Panel letter -> the paper's sentence for that panel (without the ``(a)`` prefix).
    panel_labels : dict
        Panel letter -> the panel's own LaTeX label, where the paper gives one.
    """

    kind: str
    number: int
    label: str
    caption: str
    panels: dict = field(default_factory=dict)
    panel_labels: dict = field(default_factory=dict)

    def name(self, panels: str | None = None) -> str:
        """How the text cites it: ``Fig. 5(a)``, ``Fig. 1(a, c)``, ``Table 2``."""
        if not panels:
            return f"{self.kind} {self.number}"
        letters = [p.strip() for p in panels.split(",")]
        for letter in letters:
            if letter not in self.panels:
                raise InputError(f"panel must be one of {', '.join(self.panels) or 'none'} for "
                                     f"{self.kind} {self.number}; got {letter!r}")
        return f"{self.kind} {self.number}({', '.join(letters)})"

    def full_caption(self, panels: str | None = None) -> str:
        """The paper's caption: the common part and, with ``panels``, only those panels' sentences."""
        chosen = [p.strip() for p in panels.split(",")] if panels else list(self.panels)
        parts = [self.caption] + [f"({p}) {self.panels[p]}" for p in chosen]
        return " ".join(part for part in parts if part)


FIGURES = {
    1: PaperItem(
        "Fig.", 1, "fig:concept", "Hazardous exploration as a valuation problem.",
        {"a": "Candidate paths trade off expected information and physical risk under failure-truncated "
              "execution.",
         "b": "The belief update, sensor model, risk model, candidate paths, and planner are fixed; only the "
              "valuation layer changes.",
         "c": "Different valuation objectives can rank the same candidate paths differently."}),
    2: PaperItem(
        "Fig.", 2, "fig:prelec_weighting",
        "Prelec weighting of scalar path risk for different $\\alpha$ values with $\\beta=1$. The physical risk "
        "probability is unchanged; $\\alpha$ changes only the objective-layer valuation of that risk."),
    3: PaperItem(
        "Fig.", 3, "fig:theory_geometry", "Theoretical geometry of valuation-induced path selection.",
        {"a": "Preference regions in the $(\\alpha,\\eta)$ plane, where positive values select the "
              "high-information/high-risk path and negative values select the lower-risk path.",
         "b": "The nonmonotone switching boundary $\\eta^*(\\alpha)$.",
         "c": "For fixed $\\alpha$, varying $\\eta$ selects supported points of the transformed information-risk "
              "tradeoff set."},
        {"a": "fig:preference_map", "b": "fig:eta_star", "c": "fig:pareto_geometry"}),
    4: PaperItem(
        "Fig.", 4, "fig:valuation_case_study",
        "All panels share the same world, initial belief, start state, sensor model, risk model, candidate "
        "paths, and planner. Shannon information planning selects a high-information, high-risk path that fails "
        "early, collecting $1/8$ planned observations, while the proposed Behavioral valuation selects a "
        "lower-risk path that completes execution and collects $8/8$ observations."),
    5: PaperItem(
        "Fig.", 5, "fig:stage1_results", "Stage 1 valuation effects.",
        {"a": "Changing only the valuation objective moves policies from high-information/high-risk Shannon "
              "behavior toward intermediate and conservative risk-aware regimes.",
         "b": "The $(\\alpha,\\eta)$ sweep organizes Behavioral valuation into aggressive, intermediate, "
              "conservative, and suppressed-exploration regimes."},
        {"a": "fig:stage1_pareto", "b": "fig:alpha_eta_efficiency"}),
    6: PaperItem(
        "Fig.", 6, "fig:stage2_nondominated",
        "Stage 2 scenario-level frontier frequency across hazard structures, densities, and lethality values. "
        "Risk-augmented Behavioral settings repeatedly appear on the filtered nondegenerate frontier, while "
        "risk-penalized Shannon remains a strong baseline."),
}

TABLES = {
    1: PaperItem("Table", 1, "tab:experimental_stages", "Summary of experimental stages."),
    2: PaperItem("Table", 2, "tab:stage1", "Stage 1 aggregate results."),
    3: PaperItem("Table", 3, "tab:stage2",
                 "Stage 2 robustness aggregate results across hazard structures, densities, and lethality values."),
}

#: The paper's numbered equations: LaTeX label -> number (its Prelec weighting is unnumbered;
#: Eq. (1), the path set, and Eq. (20), the scalarised objective, have no label).
EQUATIONS = {
    "path_set": 1, "belief_update": 2, "binary_entropy": 3, "total_hazard_entropy": 4, "shannon_ig": 5,
    "exposure_risk": 6, "failure_risk": 7, "generic_planning_problem": 8, "binary_weighted_probs": 9,
    "behavioral_ig": 10, "risk_aug_behavioral": 11, "shannon_baseline": 12, "risk_penalized_shannon": 13,
    "chance_shannon": 14, "delta_b": 15, "delta_w": 16, "eta_star": 17, "alpha_star": 18,
    "transformed_tradeoff_set": 19, "scalarised_objective": 20,
}


def figure_item(number: int) -> PaperItem:
    """The paper's figure ``number`` (1-6)."""
    if number not in FIGURES:
        raise InputError(f"figure number must be one of {', '.join(map(str, FIGURES))}; got {number!r}")
    return FIGURES[number]


def table_item(number: int) -> PaperItem:
    """The paper's table ``number`` (1-3)."""
    if number not in TABLES:
        raise InputError(f"table number must be one of {', '.join(map(str, TABLES))}; got {number!r}")
    return TABLES[number]


def _label_names() -> dict:
    names = {}
    for item in (*FIGURES.values(), *TABLES.values()):
        names[item.label.split(":", 1)[1]] = item.name()
        for letter, label in item.panel_labels.items():
            names[label.split(":", 1)[1]] = item.name(letter)
    return names


_CITATION = re.compile(r"\b(?:fig|tab|table|eq)\.?\s+`?([a-z][a-z0-9_]*)`?(\s*\(([a-c](?:,\s*[a-c])*)\))?",
                       flags=re.IGNORECASE)


def cite(text: str) -> str:
    """Replace citations by the paper's LaTeX labels with the paper's numbers.

    ``"sec. 7.1, fig. stage1_pareto"`` becomes ``"sec. 7.1, Fig. 5(a)"``, ``"fig.
    theory_geometry (b)"`` becomes ``"Fig. 3(b)"`` and ``"eq. eta_star"`` ``"Eq. (17)"``.
    Unknown labels are left as they are.

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    names = _label_names()

    def replace(match):
        label, panels = match.group(1), match.group(3)
        if match.group(0).lower().startswith("eq") and label in EQUATIONS:
            return f"Eq. ({EQUATIONS[label]})"
        if label not in names:
            return match.group(0)
        base = names[label]
        if panels and "(" not in base:
            return f"{base}({', '.join(p.strip() for p in panels.split(','))})"
        return base + (match.group(2) if panels and "(" in base else "")

    return _CITATION.sub(replace, text)
