"""Charts of the calibration chapter: the search, which reading moves which cell, the chance knife edge.

Every chart takes the datasets or tables that :mod:`hazardval.study.calibration` and
:mod:`hazardval.study.fit` produce; no model code lives here. They fit their column as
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
    from ..paper import display_name

    return display_name(label)


def _setting_name(variant):
    """A changed setting in words: ``frontier_width=2.0`` -> ``frontier width = 2``."""
    name, _, value = str(variant).partition("=")
    if value:
        try:
            value = f"{float(value):g}"
        except ValueError:
            pass
        return f"{name.replace('_', ' ')} = {value.replace('_', ' ')}"
    return name.replace("_", " ")


def search_progress(calibration):
    """Each setting's Table 2 error on every successive-halving rung it reached (a tick each),
    with the lines of our defaults (trial 0) and of the result."""
    import altair as alt

    errors, seeds = calibration["rung_error"].values, calibration["rung_seeds"].values
    sizes = np.isfinite(errors).sum(axis=0)
    labels = [f"seeds 0–{int(n) - 1} ({int(k)} settings)" for n, k in zip(seeds, sizes)]
    trials = calibration["trial"].values
    best = int(calibration.attrs["best_trial"])
    rows = [{"trial": int(t), "rung": labels[r], "error": float(errors[i, r]),
             "goes on": "to the next rung" if r + 1 < len(seeds) and np.isfinite(errors[i, r + 1]) else "stops here"}
            for i, t in enumerate(trials) for r in range(len(seeds)) if np.isfinite(errors[i, r])]
    data = pd.DataFrame(rows)
    x = alt.X("rung:N", sort=labels, title=None, axis=alt.Axis(labelAngle=0, labelLimit=220))
    y = alt.Y("error:Q", title="Table 2 mean |relative error|", scale=alt.Scale(type="log"))
    ticks = alt.Chart(data).mark_tick(thickness=1, opacity=0.5, size=26).encode(
        x=x, y=y, color=alt.Color("goes on:N", scale=alt.Scale(domain=["to the next rung", "stops here"],
                                                         range=["#4c78a8", "#bab0ac"]),
                                  legend=alt.Legend(title=None, orient="bottom")),
        tooltip=["trial:Q", alt.Tooltip("error:Q", format=".3f")])
    followed = data[data["trial"].isin([0, best])].assign(
        setting=lambda d: np.where(d["trial"] == best, f"the result (trial {best})", "our defaults"))
    lines = alt.Chart(followed).mark_line(point=True, strokeWidth=2).encode(
        x=x, y=y, color=alt.Color("setting:N", scale=alt.Scale(range=["#e45756", "#54a24b"]),
                                  legend=alt.Legend(title=None, orient="bottom")))
    chart = (ticks + lines).resolve_scale(color="independent").properties(
        title="The search: successive halving over seeds")
    return fit_single(chart, width=_WIDTH, height=260, overhead=100, min_width=150)


#: Quantile of |change| at which the "which reading moves which cell" colour scale is clipped.
EFFECTS_CLIP_QUANTILE = 0.9


def reading_effects_chart(effects, *, clip_quantile=EFFECTS_CLIP_QUANTILE):
    """Change of each Table 2 cell's error when one setting is changed from the calibrated one.

    A heatmap (setting changed x cell, blue: closer to the paper) above a bar chart of the
    change of the table's mean error. The diverging colour scale is centred at 0 and
    clipped at the ``clip_quantile`` quantile of |change| (stated in the legend), so
    that one large cell does not wash out the others; the tooltip gives every value.
    """
    import altair as alt

    base_error = effects["relative_error"].sel(variant="as is")
    delta = (effects["relative_error"] - base_error).drop_sel(variant="as is")
    frame = delta.to_dataframe(name="change").reset_index()
    frame["cell"] = [f"{_row_name(r)}: {_SHORT[c]}" for r, c in zip(frame["row"], frame["column"])]
    frame["variant"] = [_setting_name(v) for v in frame["variant"]]
    order = (effects["mean_relative_error"] - effects["mean_relative_error"].sel(variant="as is")).drop_sel(
        variant="as is").to_series().sort_values()
    order.index = [_setting_name(v) for v in order.index]
    magnitude = np.abs(frame["change"].to_numpy(dtype=float))
    magnitude = magnitude[np.isfinite(magnitude)]
    limit = float(np.quantile(magnitude, clip_quantile)) if magnitude.size else 0.0
    limit = limit or float(magnitude.max(initial=0.0)) or 1.0
    frame["shown"] = frame["change"].clip(-limit, limit)
    heat = alt.Chart(frame).mark_rect().encode(
        x=alt.X("cell:N", title=None, sort=None, axis=alt.Axis(labelAngle=-60, labelLimit=320)),
        y=alt.Y("variant:N", title="setting changed", sort=list(order.index), axis=alt.Axis(labelLimit=320)),
        color=alt.Color("shown:Q", title=[f"Δ relative error (clipped at ±{limit:.2g},",
                                          f"the {clip_quantile:.0%} quantile of |Δ|)"],
                        scale=alt.Scale(scheme="redblue", domain=[-limit, limit], reverse=True),
                        legend=alt.Legend(orient="bottom", gradientLength=200)),
        tooltip=["variant:N", "cell:N", alt.Tooltip("change:Q", title="Δ relative error", format="+.3f")],
    ).properties(title=["Which setting moves which Table 2 cell", "(blue: closer to the paper)"])
    bars = alt.Chart(order.rename("change").rename_axis("variant").reset_index()).mark_bar().encode(
        x=alt.X("change:Q", title="Δ mean |relative error| of Table 2"),
        y=alt.Y("variant:N", title="setting changed", sort=list(order.index), axis=alt.Axis(labelLimit=320)),
        color=alt.condition(alt.datum.change < 0, alt.value("#4c78a8"), alt.value("#e45756")),
        tooltip=["variant:N", alt.Tooltip("change:Q", format="+.4f")],
    ).properties(title=["Effect on the table's mean error", "(blue: closer)"])
    return fit_grid([heat, bars], panel=_WIDTH, height=18 * len(order), columns=(1,), overhead=240,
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
    # Every layer shares the one x encoding, so that its axis (format, tick step) is the chart's.
    low, high = float(data["delta"].min()), float(data["delta"].max())
    ticks = [round(v, 2) for v in np.arange(np.floor(low * 10) / 10, high + 1e-9, 0.1)]  # one label per 0.1
    x = alt.X("delta:Q", title="δ (chance-constraint bound)", scale=alt.Scale(zero=False, nice=False),
              axis=alt.Axis(format=".1f", values=ticks, labelOverlap="greedy"))
    for metric in ("entropy", "hazard risk"):
        lines = alt.Chart(data[data["metric"] == metric]).mark_line(point=alt.OverlayMarkDef(size=12)).encode(
            x=x, y=alt.Y("mean:Q", title=f"mean {metric}"),
            color=alt.Color("profile:N", title="profile", legend=alt.Legend(orient="bottom")),
            tooltip=["profile:N", alt.Tooltip("delta:Q", format=".2f"), alt.Tooltip("mean:Q", format=".2f")])
        mark = alt.Chart(paper[paper["metric"] == metric]).mark_point(
            shape="diamond", size=140, filled=True, color="black").encode(
            x=x, y="mean:Q", tooltip=[alt.Tooltip("mean:Q", title="paper", format=".2f")])
        rule = alt.Chart(pd.DataFrame({"delta": [0.35]})).mark_rule(strokeDash=[4, 4], color="grey").encode(x=x)
        charts.append((lines + rule + mark).properties(title=[metric, "black diamond: the paper at δ = 0.35"]))
    return fit_grid(charts, panel=360, height=180, columns=(2, 1), overhead=100, min_width=120)
