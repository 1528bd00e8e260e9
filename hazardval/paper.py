"""The paper's data: its reported numbers (Tables 2 and 3), its stated settings (Table 1), its names.

Nothing here is computed from our sweeps; :mod:`~hazardval.analysis.comparison` sets
our means beside these numbers and :mod:`~hazardval.analysis.claims` tests the paper's
qualitative claims.
"""

from __future__ import annotations

from .model.objectives import parse_objective

#: The paper's column order (Tables 2 and 3).
PAPER_COLUMNS = ("entropy_reduction", "hazard_risk", "total_risk", "losses", "hazard_losses", "malfunction_losses")

#: The paper's title of each column.
COLUMN_TITLES = {
    "entropy_reduction": "Entropy",
    "hazard_risk": "Hazard risk",
    "total_risk": "Total risk",
    "losses": "Losses",
    "hazard_losses": "Hazard loss",
    "malfunction_losses": "Malf. loss",
}

#: The paper's reported numbers (Tables 2 and 3), in :data:`PAPER_COLUMNS` order.
PAPER_TABLES = {
    "stage1": {
        "shannon": (41.72, 30.96, 33.00, 21.21, 14.62, 7.36),
        "risk_penalized(eta=2)": (38.90, 21.10, 25.37, 16.22, 8.00, 8.55),
        "behavioral(alpha=1,eta=2)": (38.89, 21.19, 25.44, 16.11, 7.97, 8.53),
        "behavioral(alpha=0.8,eta=2)": (18.46, 9.49, 16.39, 11.81, 3.15, 8.79),
        "chance_constrained(delta=0.35)": (8.18, 5.20, 13.07, 9.96, 1.27, 8.76),
    },
    "stage2": {
        "shannon": (44.15, 30.62, 32.74, 19.94, 12.87, 7.72),
        "risk_penalized(eta=2)": (41.66, 21.68, 25.82, 15.20, 7.20, 8.32),
        "behavioral(alpha=1,eta=2)": (42.10, 21.79, 25.91, 14.80, 7.25, 7.92),
        "behavioral(alpha=0.5,eta=1)": (31.81, 16.22, 21.60, 13.39, 4.83, 8.81),
    },
}

#: Per stage: its display name, the paper's table and that table's short name.
STAGE_NAMES = {"stage1": ("Stage 1", "Table 2", "S1"), "stage2": ("Stage 2", "Table 3", "S2")}

#: The settings the paper states (Table 1 and sec. 6.2), for the ``paper`` column of
#: :func:`~hazardval.analysis.settings_table`; the paper names only Stage 1's two hazard structures.
PAPER_SETTINGS = {
    "grid_size": 15,
    "p_tp": 0.90,
    "p_fp": 0.05,
    "malfunction": 0.05,
    "deployments": 40,
    "beta": 1.0,
    "stage1": {"structures": 2, "structure_names": ("clustered", "frontier"), "densities": (0.10,),
               "lethalities": (0.70,), "seeds": 100},
    "stage2": {"structures": 4, "structure_names": None, "densities": (0.05, 0.10, 0.20),
               "lethalities": (0.5, 0.7, 0.9), "seeds": 50},
}


def paper_row(stage: str, label: str) -> dict:
    """One row of the paper's Table 2 (``stage1``) or 3 (``stage2``): ``{column: value}``."""
    return dict(zip(PAPER_COLUMNS, PAPER_TABLES[stage][label]))


def display_name(label: str) -> str:
    """The paper's name of an objective, e.g. ``Beh. risk (α=0.8, η=2)``."""
    m = parse_objective(label)
    if m.family == "shannon":
        return "Shannon"
    if m.family == "risk_penalized":
        return f"Risk-pen. Shannon (η={m.get('eta'):g})"
    if m.family == "chance_constrained":
        return f"Chance Shannon (δ={m.get('delta'):g})"
    if m.family == "behavioral":
        if m.get("eta") == 0:
            return f"Beh. IG (α={m.get('alpha'):g})"
        extra = "" if m.get("beta") == 1 else f", β={m.get('beta'):g}"
        return f"Beh. risk (α={m.get('alpha'):g}, η={m.get('eta'):g}{extra})"
    # An objective registered beyond the paper's four: its canonical label.
    return m.label
