"""The paper's own sentences behind each reading of what it leaves unstated, for the book.

:data:`READING_NOTES` gives, for every setting the calibration varies (the readings of
:data:`hazardval.model.scenario.READINGS`, the prior and the structure shapes), the
paper's sentence it interprets, quoted as the paper prints it (or ``None``: the paper is
silent), and what that sentence leaves open, in our words. :func:`readings_table` puts them
beside the values of profiles and marks the inert combinations and the counterfactuals.
"""

from __future__ import annotations

import pandas as pd

#: What the table prints when the paper says nothing about a setting.
SILENT = "the paper is silent"

_PATH = ("“A candidate path is denoted by ζ = (x_t, x_{t+1}, …, x_{t+H}) ∈ Ω_H(x_t).” “Let V(ζ) ⊆ C denote the "
         "unique cells visited by ζ.” (sec. 3)")
_FAILURE = ("“At each visited cell, failure may occur due to the true hazard and lethality, or independently due to "
            "a mechanical malfunction. If failure occurs, execution stops, later cells on the planned path are not "
            "observed, and the next deployment restarts from the base.” (sec. 6.1)")
_CHANCE = ("“ζ* ∈ argmax_{ζ ∈ Ω_H(x_t)} I_S(ζ; b_t) s.t. R(ζ; b_t) ≤ δ.” (Eq. (14)) “The experiments use R_fail over "
           "unique visited cells as the hazard-risk term.” (sec. 3)")
_DYNAMICS = ("“… where f encodes the robot dynamics and grid constraints, and U is the action set.” (sec. 3)")
_STRUCTURES = ("the paper is silent on the shapes; it names the structures only: “Stage 1 is the core frontier "
               "study, evaluating the full (α, η) grid on clustered and frontier-risk hazard structures.” (sec. 6.2)")

#: setting -> (the paper's sentence, or None when it is silent; what it leaves open, in our words)
READING_NOTES = {
    "start_in_path": (_PATH, "whether V holds the start x_t (observed again, its b·l in the risk, a strike where "
                             "the robot stands) or only the cells the actions enter"),
    "infeasible": ("“… policies with near-zero entropy reduction, near-base behavior, or frequent infeasible/no-op "
                   "paths are marked degenerate.” (sec. 6.2)",
                   "what a deployment with no feasible path does: stay H steps and still face malfunction, or "
                   "nothing at all"),
    "chance_risk": (_CHANCE, "whether δ bounds the hazard risk R_fail, as written, or the deployment's total risk "
                             "with malfunction"),
    "chance_comparison": (_CHANCE, "≤ as written, or < (δ = 0.35 equals b₀·l = 0.5 · 0.7 exactly)"),
    "restart": (_FAILURE, "where a deployment starts after a completed path: its end, or the base"),
    "hazard_strikes": (_FAILURE, "whether a hazard strikes on the first entry of a cell in the path, or at every "
                                 "step the robot is in it"),
    "failure_observed": (_FAILURE, "whether the cell where the robot fails still yields its observation"),
    "malfunction_per": (_FAILURE, "malfunction at every step, or at every newly entered cell"),
    "allow_stay": (_DYNAMICS, "whether stay is an action"),
    "self_avoiding": (_DYNAMICS, "whether a path may move back into a cell it visited"),
    "hazard_count": (None, "exactly round(density · n²) hazards, or each cell a hazard with that expected count "
                           "(the paper gives the densities only, Table 1)"),
    "protected": (None, "which cells never hold a hazard: the base and its 4 neighbours, the base only, or none"),
    "prior_safe": (None, "whether the robot's prior knows the protected cells hold no hazard (prior 0 there) or "
                         "only the base"),
    "prior": ("“The robot maintains the Bayesian marginal belief as b_t(c) = Pr(Z_c = 1 | h_t), conditioned on the "
              "action-observation history h_t.” (sec. 3)",
              "the prior b₀: 0.5 (maximal uncertainty) or the hazard density"),
    "n_clusters": (_STRUCTURES, "our knob: how many blobs the clustered structure has"),
    "cluster_sigma": (_STRUCTURES, "our knob: the blobs' width in cells"),
    "frontier_radius": (_STRUCTURES, "our knob: the Manhattan distance of the frontier band from the base"),
    "frontier_width": (_STRUCTURES, "our knob: the frontier band's standard deviation in cells"),
}


def readings_table(profiles: dict) -> pd.DataFrame:
    """One row per varied setting: the paper's words, what they leave open, the values the
    calibration may take, each profile's value, and what the search does with it.

    Parameters
    ----------
    profiles : dict
        ``{profile name: {setting: value}}``; a setting a profile does not name is shown with
        our defaults' value.

    Returns
    -------
    pandas.DataFrame
        Indexed by setting. ``the paper's words`` quotes only the paper (or says
        :data:`SILENT`); ``left open (our words)`` is ours; ``searched`` says ``yes``,
        ``counterfactual (contradicts Eq. (14))``, or when the reading is inert.
    """
    from .calibration import COUNTERFACTUALS, inert_readings, is_range, search_space, defaults_setting
    from ..model.scenario import READINGS

    defaults = defaults_setting()
    space = search_space()
    rows = []
    for name, (sentence, open_question) in READING_NOTES.items():
        choices = space.get(name) or READINGS[name][1]
        values = f"{choices[1]:g} to {choices[2]:g}" if is_range(choices) else ", ".join(map(str, choices))
        if name in COUNTERFACTUALS:
            searched = "no: counterfactual (contradicts Eq. (14))"
        elif name in inert_readings(defaults):
            searched = f"where it can matter ({inert_readings(defaults)[name]} under our defaults)"
        else:
            searched = "yes (our knob)" if name in _SHAPE_NAMES else "yes"
        row = {"setting": name, "the paper's words": sentence or SILENT, "left open (our words)": open_question,
               "values": values, "searched": searched}
        for profile, setting in profiles.items():
            value = setting.get(name, defaults.get(name, READINGS.get(name, (None,))[0]))
            row[profile] = f"{value:.3g}" if isinstance(value, float) else str(value)
        rows.append(row)
    return pd.DataFrame(rows).set_index("setting")


#: The settings that are our own knobs rather than readings of a sentence of the paper.
_SHAPE_NAMES = ("n_clusters", "cluster_sigma", "frontier_radius", "frontier_width", "hazard_count")
