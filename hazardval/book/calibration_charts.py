"""Charts of the calibration chapter: the search, which reading moves which cell, the chance knife edge.

Every chart takes the datasets or tables that :mod:`hazardval.experiments.calibration` and
:mod:`hazardval.analysis.fit` produce; no model code lives here. They fit their column as
the other charts do (:func:`hazardval.book.charts.fit_single` and
:func:`~hazardval.book.charts.fit_grid`), with their legends below the plots.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .charts import fit_grid, fit_single

_WIDTH = 480
_SHORT = {"entropy_reduction": "entropy", "hazard_risk": "hazard risk", "total_risk": "total risk",
          "losses": "losses", "hazard_losses": "hazard loss", "malfunction_losses": "malf. loss"}


def _row_name(label):
    from ..analysis import display_name

    return display_name(label)


def search_progress(calibration):
    """Each evaluated setting's Table 2 error in the order of evaluation, and the best so far."""
    import altair as alt

    errors = calibration["mean_relative_error"].values
    data = pd.DataFrame({"trial": calibration["trial"].values, "error": errors,
                         "best so far": np.minimum.accumulate(errors)})
    base = alt.Chart(data).encode(x=alt.X("trial:Q", title="setting evaluated (order of the search)"))
    points = base.mark_circle(size=14, opacity=0.45, color="#4c78a8").encode(
        y=alt.Y("error:Q", title="Table 2 mean |relative error|", scale=alt.Scale(zero=False)),
        tooltip=["trial:Q", alt.Tooltip("error:Q", format=".3f")])
    best = base.mark_line(color="#e45756", strokeWidth=2).encode(y="best so far:Q")
    return fit_single((points + best).properties(title="The search (red: best so far)"), width=_WIDTH, height=220,
                      overhead=100, min_width=150)


def reading_effects_chart(effects):
    """Change of each Table 2 cell's error when one setting is changed from the calibrated one.

    A heatmap (setting changed x cell, blue: closer to the paper) above a bar chart of the
    change of the table's mean error.
    """
    import altair as alt

    base_error = effects["relative_error"].sel(variant="as is")
    delta = (effects["relative_error"] - base_error).drop_sel(variant="as is")
    frame = delta.to_dataframe(name="change").reset_index()
    frame["cell"] = [f"{_row_name(r)}: {_SHORT[c]}" for r, c in zip(frame["row"], frame["column"])]
    order = (effects["mean_relative_error"] - effects["mean_relative_error"].sel(variant="as is")).drop_sel(
        variant="as is").to_series().sort_values()
    limit = float(np.nanmax(np.abs(frame["change"]))) or 1.0
    heat = alt.Chart(frame).mark_rect().encode(
        x=alt.X("cell:N", title=None, sort=None, axis=alt.Axis(labelAngle=-90, labelLimit=160)),
        y=alt.Y("variant:N", title="setting changed", sort=list(order.index), axis=alt.Axis(labelLimit=130)),
        color=alt.Color("change:Q", title="Δ error",
                        scale=alt.Scale(scheme="redblue", domain=[limit, -limit]),
                        legend=alt.Legend(orient="bottom", gradientLength=110)),
        tooltip=["variant:N", "cell:N", alt.Tooltip("change:Q", format="+.3f")],
    ).properties(title=["Which setting moves which Table 2 cell", "(blue: closer to the paper)"])
    bars = alt.Chart(order.rename("change").reset_index()).mark_bar().encode(
        x=alt.X("change:Q", title="Δ mean |relative error| of Table 2"),
        y=alt.Y("variant:N", title="setting changed", sort=list(order.index), axis=alt.Axis(labelLimit=130)),
        color=alt.condition(alt.datum.change < 0, alt.value("#4c78a8"), alt.value("#e45756")),
        tooltip=["variant:N", alt.Tooltip("change:Q", format="+.4f")],
    ).properties(title=["Effect on the table's mean error", "(blue: closer)"])
    return fit_grid([heat, bars], panel=_WIDTH, height=14 * len(order), columns=(1,), overhead=240,
                    min_width=60).resolve_scale(color="independent")


def delta_sensitivity_chart(sweeps: dict, paper_row):
    """Chance-constrained Shannon's entropy and hazard risk against delta, per profile, with the paper's point.

    Parameters
    ----------
    sweeps : dict
        ``{profile: chance_delta_sweep dataset}``.
    paper_row : sequence
        The paper's Table 2 row of ``chance_constrained(delta=0.35)``.
    """
    import altair as alt

    rows = []
    for profile, dataset in sweeps.items():
        for label, delta in zip(dataset["objective"].values, dataset["delta"].values):
            one = dataset.sel(objective=label)
            for metric in ("entropy_reduction", "hazard_risk"):
                rows.append({"profile": profile, "delta": float(delta), "metric": _SHORT[metric],
                             "mean": float(one[metric].mean())})
    data = pd.DataFrame(rows)
    paper = pd.DataFrame({"delta": [0.35, 0.35], "metric": ["entropy", "hazard risk"],
                          "mean": [paper_row[0], paper_row[1]]})
    charts = []
    for metric in ("entropy", "hazard risk"):
        lines = alt.Chart(data[data["metric"] == metric]).mark_line(point=alt.OverlayMarkDef(size=12)).encode(
            x=alt.X("delta:Q", title="δ (chance-constraint bound)"),
            y=alt.Y("mean:Q", title=f"mean {metric}"),
            color=alt.Color("profile:N", title="profile", legend=alt.Legend(orient="bottom")),
            tooltip=["profile:N", alt.Tooltip("delta:Q", format=".2f"), alt.Tooltip("mean:Q", format=".2f")])
        mark = alt.Chart(paper[paper["metric"] == metric]).mark_point(
            shape="diamond", size=140, filled=True, color="black").encode(
            x="delta:Q", y="mean:Q", tooltip=[alt.Tooltip("mean:Q", title="paper", format=".2f")])
        rule = alt.Chart(pd.DataFrame({"delta": [0.35]})).mark_rule(strokeDash=[4, 4], color="grey").encode(x="delta:Q")
        charts.append((rule + lines + mark).properties(title=[metric, "black diamond: the paper at δ = 0.35"]))
    return fit_grid(charts, panel=360, height=180, columns=(2, 1), overhead=100, min_width=120)
