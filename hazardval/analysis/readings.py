"""The paper's sentences behind each reading of what it leaves unstated, for the book.

:data:`READING_NOTES` gives, for every searched setting (the readings of
:data:`hazardval.model.scenario.READINGS`, the prior and the structure shapes), the sentence
of the paper it interprets and what that sentence leaves open. :func:`readings_table`
puts them beside the values of two profiles.
"""

from __future__ import annotations

import pandas as pd

_PATH = ("A candidate path is denoted by Π = (x_t, x_{t+1}, …, x_{t+H}) … Let V(Π) ⊆ C denote the unique "
         "cells visited by Π. (sec. 3)")
_FAILURE = ("At each visited cell, failure may occur due to the true hazard and lethality, or independently due to "
            "a mechanical malfunction. If failure occurs, execution stops, later cells on the planned path are not "
            "observed, and the next deployment restarts from the base. (sec. 6.1)")
_CHANCE = ("Π* ∈ argmax I_S(Π; b_t) s.t. R(Π; b_t) ≤ δ (Eq. (14)); the experiments use R_fail over "
           "unique visited cells as the hazard-risk term. (sec. 4.4)")
_DYNAMICS = ("Π(x_t) = {(x_t, …, x_{t+H}) : x_{k+1} ∈ f(x_k, u_k), u_k ∈ U}, where f encodes the robot dynamics "
             "and grid constraints, and U is the action set. (sec. 3)")

#: setting -> (the paper's sentence, what it leaves open)
READING_NOTES = {
    "start_in_path": (_PATH, "whether V holds the start x_t (observed again, its b·l in the risk, a strike where "
                             "the robot stands) or only the cells the actions enter"),
    "infeasible": ("Policies with … frequent infeasible/no-op paths are marked degenerate. (sec. 6.2)",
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
    "hazard_count": ("Densities 0.10 (Stage 1) and 0.05, 0.10, 0.20 (Stage 2). (Table 1)",
                     "exactly round(density · n²) hazards, or each cell a hazard with that expected count"),
    "protected": ("(silent)", "which cells never hold a hazard: the base and its 4 neighbours, or the base only"),
    "prior": ("The robot maintains the Bayesian marginal belief b_t(c) = Pr(Z_c = 1 | h_t). (sec. 3)",
              "the prior b₀: 0.5 (maximal uncertainty) or the hazard density"),
    "n_clusters": ("Stage 1 … on clustered and frontier-risk hazard structures. (sec. 6.2)",
                   "how many blobs 'clustered' has (our default: a few, 3)"),
    "cluster_sigma": ("Stage 1 … on clustered and frontier-risk hazard structures. (sec. 6.2)",
                      "the blobs' width in cells (our default: 1.5)"),
    "frontier_radius": ("Stage 1 … on clustered and frontier-risk hazard structures. (sec. 6.2)",
                        "where the frontier band lies (our default: about half the grid size, n / 2)"),
    "frontier_width": ("Stage 1 … on clustered and frontier-risk hazard structures. (sec. 6.2)",
                       "how wide the frontier band is (our default: a standard deviation of 1 cell)"),
}


def readings_table(profiles: dict) -> pd.DataFrame:
    """One row per searched setting: the paper's sentence, what it leaves open, and each profile's value.

    Parameters
    ----------
    profiles : dict
        ``{profile name: {setting: value}}``; a setting a profile does not name is shown as
        the SPEC's value.
    """
    from ..experiments.calibration import spec_setting

    spec = spec_setting()
    rows = []
    for name, (sentence, open_question) in READING_NOTES.items():
        row = {"setting": name, "the paper": sentence, "left open": open_question}
        for profile, setting in profiles.items():
            value = setting.get(name, spec[name])
            row[profile] = f"{value:.3g}" if isinstance(value, float) else str(value)
        rows.append(row)
    return pd.DataFrame(rows).set_index("setting")
