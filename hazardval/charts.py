"""Charts layer: altair charts of the theory, the case study and the sweeps.

Every function takes data (belief maps, candidate-path tables, sweep datasets or the
analysis tables) and returns an ``altair`` chart with tooltips; charts with parameters
a reader would want to slide (alpha, eta, delta) carry interactive selections. No
model code lives here: values come from :mod:`hazardval.information`,
:mod:`hazardval.planner` and :mod:`hazardval.analysis`.
"""

from __future__ import annotations

# --- theory and case study charts -------------------------------------------------


# --- Stage 1 / Stage 2 charts -----------------------------------------------------
