"""Charts layer: altair charts of the theory, the case study and the sweeps.

Every function takes data (belief maps, candidate-path tables, sweep datasets or the
analysis tables) and returns an ``altair`` chart with tooltips; charts with parameters
a reader would want to slide (alpha, eta, delta) carry interactive selections. No
model code lives here: values come from :mod:`hazardval.model.information`,
:mod:`hazardval.model.planner` and :mod:`hazardval.analysis`.

Every chart fits its column at any width: its ``usermeta.hazardval_fit`` tells the
book's script (``_static/hazardval/charts.js``) how to shrink a single view or how many
panels of a grid to put side by side (:func:`fit_single`, :func:`fit_grid`). The sizes
given here are the desktop layout, which the static export (SVG/PNG, the PDF) shows.
Legends sit below the plots so that they never take width from them, every colour
encoding has one, and symbols use the paper's notation written with Unicode symbols and subscripts (ζ, Ωₕ, Iₛ, Bα, wα, R), never underscores; one theme (:data:`THEME`) sets every font.
"""

from __future__ import annotations

#: Width (CSS pixels) the static export and the PDF are laid out for.
DESKTOP_WIDTH = 800

#: The book's one chart theme (registered with altair as :data:`THEME_NAME`): every
#: text at least 11 px, titles left-aligned, legends and axes in the same sizes.
THEME_NAME = "hazardval"
THEME = {
    "config": {
        "font": "DejaVu Sans, Helvetica, Arial, sans-serif",
        "title": {"fontSize": 15, "subtitleFontSize": 12, "subtitleColor": "#444444", "anchor": "start",
                  "offset": 8, "limit": 0},
        "axis": {"labelFontSize": 12, "titleFontSize": 13, "titleFontWeight": "normal", "labelLimit": 260,
                 "titlePadding": 8},
        "legend": {"labelFontSize": 12, "titleFontSize": 12, "titleFontWeight": "normal", "labelLimit": 320,
                   "titleLimit": 400, "columnPadding": 14, "rowPadding": 4},
        "header": {"labelFontSize": 12, "titleFontSize": 13},
        "text": {"fontSize": 12},
        "concat": {"spacing": 24},
        "view": {"stroke": "#dddddd"},
    }
}


def enable_theme():
    """Register and enable :data:`THEME` (idempotent); every chart of the book uses it.

    Returns
    -------
    str
        :data:`THEME_NAME`.
    """
    import altair as alt

    if THEME_NAME not in alt.theme.names():
        alt.theme.register(THEME_NAME, enable=False)(lambda: THEME)
    alt.theme.enable(THEME_NAME)
    return THEME_NAME

_OBJECTIVE_COLORS = ("#4c78a8", "#f58518", "#54a24b", "#b279a2", "#e45756", "#72b7b2")


# --- fitting charts to their column ---------------------------------------------------


def fit_single(chart, *, width, height, min_width=200, overhead=60, aspect=None):
    """Give a single-view (or layered) chart a desktop size and let the page shrink it.

    Parameters
    ----------
    chart : altair.Chart or altair.LayerChart
    width, height : int
        Desktop size of the plot area (pixels).
    min_width : int
        The plot area never gets narrower than this.
    overhead : int
        Pixels beside the plot area (axis labels and titles).
    aspect : float, optional
        Height / width, kept when the plot shrinks (square maps: 1).
    """
    fit = {"mode": "single", "width": width, "min_width": min_width, "overhead": overhead, "aspect": aspect}
    return chart.properties(width=width, height=height, usermeta={"hazardval_fit": fit})


def _columns_that_fit(columns, panel, overhead, gap, available):
    for c in columns:
        if c * (panel + overhead) + (c - 1) * gap <= available:
            return c
    return 1


def fit_grid(panels, *, panel, height, columns=(2, 1), overhead=60, gap=20, min_width=160, aspect=None,
             title=None):
    """Lay out panels as a grid whose column count follows the page width.

    Parameters
    ----------
    panels : list of altair charts
        Single or layered views (their own ``width``/``height`` are replaced).
    panel : int
        Desktop width of each plot area.
    height : int
        Height of each plot area (scaled with the width when ``aspect`` is given).
    columns : sequence of int
        Column counts to try, widest first (the last should be 1).
    overhead, gap, min_width, aspect
        As in :func:`fit_single`; ``gap`` is the space between panels.
    title : str or altair.TitleParams, optional

    Returns
    -------
    altair.ConcatChart
        Laid out for :data:`DESKTOP_WIDTH` (the static export); the page re-lays it out.
    """
    import altair as alt

    sized = [p.properties(width=panel, height=height) for p in panels]
    static = _columns_that_fit(columns, panel, overhead, gap, DESKTOP_WIDTH)
    fit = {"mode": "grid", "panel": panel, "columns": list(columns), "overhead": overhead, "gap": gap,
           "min_width": min_width, "aspect": aspect}
    chart = alt.concat(*sized, columns=static, spacing=gap).properties(usermeta={"hazardval_fit": fit})
    return chart.properties(title=title) if title is not None else chart


def _bottom_legend(title, **options):
    import altair as alt

    return alt.Legend(title=title, orient="bottom", **options)


# --- Fig. 1(b): the fixed layers and the swapped valuation layer --------------------------

#: The layers of Fig. 1(b), top to bottom: (name, what it is in the paper's notation, fixed?).
VALUATION_LAYERS = (
    ("Sensor model", "binary reading Y(c), true- and false-positive rates", True),
    ("Bayesian belief update", "bₜ₊₁ = τ(bₜ, ζ, Yζ)   Eq. (2)", True),
    ("Physical risk model", "R(ζ; bₜ) = failure risk   Eq. (7)", True),
    ("Candidate paths", "ζ ∈ Ωₕ(xₜ)   Eq. (1)", True),
    ("Valuation layer J", "", False),
    ("Planner", "ζ* ∈ argmax J(ζ; bₜ)   Eq. (8)", True),
    ("Failure-truncated execution", "a failure stops the path and its sensing", True),
)

#: The objectives the valuation layer can hold (Fig. 1(b)): label and equation.
VALUATION_OBJECTIVES = (
    ("Shannon", "Jₛ = Iₛ   (12)"),
    ("Risk-penalized Shannon", "Jₛ,η = Iₛ − ηR   (13)"),
    ("Behavioral risk", "Jα,η = Bα − η wα(R)   (11)"),
    ("Chance-constrained Shannon", "max Iₛ s.t. R ≤ δ   (14)"),
)
_CHIP_COLORS = ("#c6dbef", "#fdd0a2", "#c7e9c0", "#dadaeb")


def valuation_layers_chart(*, width=520, title=("The valuation layer is", "the only part that changes")):
    """Fig. 1(b), drawn: the fixed layers of the planning loop and the swapped valuation layer.

    One box per layer (grey: the same for every objective), the valuation layer holding the
    four objectives the experiments compare (coloured), arrows in the order of one
    decision, and the loop back from execution to the belief update.

    Parameters
    ----------
    width : int
        Desktop width (the page shrinks it to the column).
    title : str

    Returns
    -------
    altair.LayerChart
    """
    import altair as alt
    import pandas as pd

    rows, chips = [], []
    row_h, gap = 1.0, 0.45
    y = 0.0
    for name, detail, fixed in VALUATION_LAYERS:
        height = row_h * (2.6 if not fixed else 1.0)
        rows.append({"name": name, "detail": detail, "kind": "fixed (same for every objective)" if fixed
                     else "valuation layer (swapped between objectives)", "y0": y, "y1": y + height,
                     "x0": 0.0, "x1": 1.0, "ty": y + (0.5 if fixed else 0.35) * row_h})
        if not fixed:
            for i, (label, eq) in enumerate(VALUATION_OBJECTIVES):
                cx, cy = (i % 2) * 0.5, y + 0.7 * row_h + (i // 2) * 0.95 * row_h
                chips.append({"objective": label, "eq": eq, "x0": cx + 0.03, "x1": cx + 0.47, "y0": cy,
                              "y1": cy + 0.85 * row_h, "tx": cx + 0.25, "ty": cy + 0.42 * row_h})
        y += height + gap
    boxes, objectives = pd.DataFrame(rows), pd.DataFrame(chips)
    arrows = pd.DataFrame([{"y0": r["y1"], "y1": n["y0"], "x": 0.5} for r, n in zip(rows, rows[1:])])
    total = y - gap
    xs = alt.Scale(domain=[0, 1], nice=False, padding=0)
    ys = alt.Scale(domain=[-0.1, total + 0.1], reverse=True, nice=False, zero=False, padding=0)
    x = dict(scale=xs, axis=None)
    kinds = ["fixed (same for every objective)", "valuation layer (swapped between objectives)"]
    base = alt.Chart(boxes)
    rects = base.mark_rect(cornerRadius=6, stroke="#444444", strokeWidth=1).encode(
        x=alt.X("x0:Q", **x), x2="x1:Q", y=alt.Y("y0:Q", scale=ys, axis=None), y2="y1:Q",
        color=alt.condition(f"datum.kind == '{kinds[0]}'", alt.value("#e7e7e7"), alt.value("#fde9c9")),
        tooltip=[alt.Tooltip("name:N", title="layer"), alt.Tooltip("detail:N", title="in the paper"),
                 alt.Tooltip("kind:N")])
    names = base.transform_calculate(cx="0.5").mark_text(fontWeight="bold", fontSize=12, dy=-7).encode(
        x=alt.X("cx:Q", scale=xs), y=alt.Y("ty:Q", scale=ys), text="name:N")
    details = base.transform_calculate(cx="0.5").mark_text(fontSize=12, dy=8, color="#333333").encode(
        x=alt.X("cx:Q", scale=xs), y=alt.Y("ty:Q", scale=ys), text="detail:N")
    chip = alt.Chart(objectives)
    chip_rects = chip.mark_rect(cornerRadius=4, stroke="#444444", strokeWidth=0.8).encode(
        x=alt.X("x0:Q", scale=xs), x2="x1:Q", y=alt.Y("y0:Q", scale=ys), y2="y1:Q",
        fill=alt.Fill("objective:N", scale=alt.Scale(domain=[o for o, _ in VALUATION_OBJECTIVES],
                                                     range=list(_CHIP_COLORS)),
                      legend=_bottom_legend("objective in the valuation layer", direction="vertical")),
        tooltip=[alt.Tooltip("objective:N"), alt.Tooltip("eq:N", title="objective (equation)")])
    chip_name = chip.mark_text(fontSize=12, fontWeight="bold", dy=-8).encode(
        x=alt.X("tx:Q", scale=xs), y=alt.Y("ty:Q", scale=ys), text="objective:N")
    chip_text = chip.mark_text(fontSize=12, dy=8).encode(x=alt.X("tx:Q", scale=xs), y=alt.Y("ty:Q", scale=ys),
                                                         text="eq:N")
    arrow_line = alt.Chart(arrows).mark_rule(strokeWidth=1.5).encode(
        x=alt.X("x:Q", scale=xs), y=alt.Y("y0:Q", scale=ys), y2="y1:Q")
    heads = alt.Chart(arrows).mark_point(shape="triangle-down", filled=True, size=60, color="black",
                                         yOffset=-4).encode(x=alt.X("x:Q", scale=xs), y=alt.Y("y1:Q", scale=ys))
    chart = alt.layer(rects, names, details, chip_rects, chip_name, chip_text, arrow_line, heads).resolve_scale(
        fill="independent").properties(title=alt.TitleParams(
            list(title) if not isinstance(title, str) else title, subtitle=["grey: fixed, the same for every objective;", "orange: the valuation layer, swapped",
                             "(a decision runs top to bottom)"]))
    return fit_single(chart, width=width, height=int(46 * total), min_width=260, overhead=10)


# --- theory and case study charts -------------------------------------------------------
# Charts of notebooks/01_theory.ipynb and notebooks/02_case_study.ipynb. Inputs come
# from hazardval.analysis.theory and hazardval.analysis.casestudy; altair is imported lazily.


def _grid_frame(values, name):
    import numpy as np
    import pandas as pd

    values = np.asarray(values)
    n = values.shape[0]
    rows, cols = np.indices(values.shape)
    return pd.DataFrame({"row": rows.ravel(), "col": cols.ravel(), "cell": np.arange(n * n), name: values.ravel()})


def _info_field(label):
    """The information column objective ``label`` scores and its axis title (paper symbols)."""
    from ..model.objectives import parse_objective
    from ..analysis.theory import objective_information_column

    m = parse_objective(label)
    column = objective_information_column(m)
    if column == "shannon_information":
        return column, "Shannon information Iₛ (nats)"
    return column, f"Behavioral information Bα, α = {m.gain_kind[1]:g} (nats)"


def concept_chart(table, top=None, *, objectives=None, panel=240, height=210):
    """Fig. 1(a, c): candidate paths by information and failure risk, as each objective ranks them.

    One panel per objective: every distinct candidate path of one decision at
    ``(information the objective uses, R)``, coloured by its objective value ``J`` (a
    legend per panel; light grey: infeasible), the objective's choice as a large diamond
    and its top-3 distinct values numbered. Hovering a path highlights it in every panel.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`hazardval.analysis.theory.rank_paths` table.
    top : pandas.DataFrame, optional
        :func:`hazardval.analysis.theory.top_paths` of ``table`` (default: computed, k=3).
    objectives : dict, optional
        Label -> column name (default ``table.attrs["objectives"]``).
    panel, height : int
        Desktop size of each panel.
    """
    import altair as alt
    import numpy as np

    from ..paper import display_name
    from ..analysis.theory import top_paths

    objectives = dict(objectives or table.attrs["objectives"])
    if top is None:
        top = top_paths(table, 3)
    keep = ["path", "actions", "shannon_information", "failure_risk"]
    keep += [c for c in table.columns if c.startswith("I_B_")]
    keep += [f"J_{n}" for n in objectives.values()] + [f"rank_{n}" for n in objectives.values()]
    data = table[keep].copy()
    for name in objectives.values():
        j = data[f"J_{name}"].to_numpy()
        data[f"J_{name}"] = np.where(np.isfinite(j), j, np.nan)
    data = data.round(5)
    hover = alt.selection_point(fields=["path"], on="pointerover", empty=False, clear="pointerout")
    panels = []
    for i, (label, name) in enumerate(objectives.items()):
        x_field, x_title = _info_field(label)
        tooltip = [alt.Tooltip("path:Q"), alt.Tooltip("actions:N"), alt.Tooltip(f"{x_field}:Q", title=x_title,
                                                                                 format=".3f"),
                   alt.Tooltip("failure_risk:Q", title="R", format=".3f"),
                   alt.Tooltip(f"J_{name}:Q", title="J", format=".3f"), alt.Tooltip(f"rank_{name}:Q", title="rank")]
        base = alt.Chart(data).encode(
            x=alt.X(f"{x_field}:Q", title=x_title),
            y=alt.Y("failure_risk:Q", title="failure risk R", scale=alt.Scale(domain=[0, 1])),
        )
        feasible = f"isValid(datum['J_{name}'])"
        layers = []
        if data[f"J_{name}"].isna().any():  # an empty layer would make Vega warn about its extent
            layers.append(base.transform_filter(f"!{feasible}").mark_circle(opacity=0.5, color="#cccccc", size=24)
                          .encode(tooltip=tooltip[:4]))
        layers.append(base.transform_filter(feasible).mark_circle(opacity=0.6).encode(
            color=alt.Color(f"J_{name}:Q", scale=alt.Scale(scheme="viridis"),
                            legend=_bottom_legend("objective value J (grey: infeasible)" if len(layers) else
                                                  "objective value J", gradientLength=160)),
            size=alt.condition(hover, alt.value(160), alt.value(28)),
            stroke=alt.condition(hover, alt.value("black"), alt.value(None)),
            tooltip=tooltip,
        ).add_params(hover))
        mine = top[top["objective"] == label]  # its information is the x_field column
        marks = alt.Chart(mine).encode(x="information:Q", y="failure_risk:Q", tooltip=[
            alt.Tooltip("rank:Q"), alt.Tooltip("actions:N"), alt.Tooltip("information:Q", format=".3f"),
            alt.Tooltip("failure_risk:Q", title="R", format=".3f"), alt.Tooltip("J:Q", format=".3f"),
            alt.Tooltip("n_tied:Q", title="paths with these values")])
        chosen = marks.transform_filter("datum.rank == 1").mark_point(
            shape="diamond", size=260, filled=True, color=_OBJECTIVE_COLORS[i % 6], stroke="black", strokeWidth=1)
        ring = marks.mark_point(size=150, color="black", strokeWidth=1.2)
        text = marks.mark_text(dx=9, dy=-9, fontWeight="bold").encode(text="rank:Q")
        panels.append(alt.layer(*layers, ring, chosen, text).properties(title=display_name(label)))
    return fit_grid(panels, panel=panel, height=height, columns=(4, 2, 1), overhead=70,
                    title=alt.TitleParams(["Candidate paths of one decision,", "ranked by each objective"])).resolve_scale(
        color="independent")


def paths_on_belief_chart(belief, start, path=None, *, hazards=None, failure=None, observed=None, title="",
                          color=_OBJECTIVE_COLORS[0], value_title="belief bₜ(c)", scheme="greys", domain=(0, 1),
                          legend=True):
    """The belief as a heat map with one path drawn on it and the start marked.

    Parameters
    ----------
    belief : (n, n) array_like
    start : int
        Flat index of the start cell.
    path : list of int, optional
        Flat cells after each step (the start is prepended); None draws the map only.
    hazards : (n, n) bool array_like, optional
        True hazards, drawn as small red crosses.
    failure : int, optional
        Flat cell where the robot was lost (-1 or None: none), a large red cross.
    observed : list of int, optional
        Cells observed (filled circles); other entered cells are hollow.
    title : str or altair.TitleParams
    color : str
        The path's colour.
    value_title, scheme, domain
        Legend title, colour scheme and domain of the heat map.
    legend : bool
        Draw the heat map's legend (below the map).

    Returns
    -------
    altair.LayerChart
        Without a size (the caller's layout sets it).
    """
    import altair as alt
    import numpy as np
    import pandas as pd

    belief = np.asarray(belief, dtype=float)
    n = belief.shape[0]
    grid = _grid_frame(belief, "belief")
    ticks = list(range(0, n, 2))
    x = alt.X("col:O", title="col", axis=alt.Axis(values=ticks, labelAngle=0))
    y = alt.Y("row:O", title="row", axis=alt.Axis(values=ticks))
    heat = alt.Chart(grid).mark_rect().encode(
        x=x, y=y, color=alt.Color("belief:Q", scale=alt.Scale(scheme=scheme, domain=list(domain)),
                                  legend=_bottom_legend(value_title, gradientLength=140) if legend else None),
        tooltip=["row:O", "col:O", "cell:Q", alt.Tooltip("belief:Q", title=value_title, format=".3f")])
    layers = [heat]
    if hazards is not None:
        hz = _grid_frame(np.asarray(hazards).astype(int), "hazard")
        hz = hz[hz["hazard"] == 1]
        if len(hz):
            layers.append(alt.Chart(hz).mark_point(shape="cross", size=55, color="#d62728", filled=True, opacity=0.9)
                          .encode(x=x, y=y, tooltip=["row:O", "col:O", alt.Tooltip("hazard:Q", title="true hazard")]))
    cells = [int(start)] + [int(v) for v in (path or [])]
    seen = set(observed) if observed is not None else None
    steps = pd.DataFrame([{"step": k, "row": c // n, "col": c % n, "cell": c,
                           "observed": "start" if k == 0 else ("yes" if seen is None or c in seen else "no")}
                          for k, c in enumerate(cells)])
    tip = ["step:Q", "row:O", "col:O", "observed:N"]
    if path:
        layers.append(alt.Chart(steps).mark_line(strokeWidth=3, opacity=0.9, color=color).encode(
            x=x, y=y, order="step:Q"))
        layers.append(alt.Chart(steps[steps["step"] > 0]).mark_point(size=80, strokeWidth=2, color=color).encode(
            x=x, y=y, fill=alt.condition("datum.observed == 'yes'", alt.value(color), alt.value("white")),
            tooltip=tip))
    layers.append(alt.Chart(steps[steps["step"] == 0]).mark_point(
        shape="square", size=200, color="#ffbf00", filled=True, stroke="black").encode(x=x, y=y, tooltip=tip))
    if failure is not None and failure >= 0:
        fail = pd.DataFrame([{"row": failure // n, "col": failure % n, "cell": failure}])
        layers.append(alt.Chart(fail).mark_point(shape="cross", size=420, color="#d62728", strokeWidth=2,
                                                 filled=False, angle=45).encode(
            x=x, y=y, tooltip=["row:O", "col:O", alt.Tooltip("cell:Q", title="failure cell")]))
        layers.append(alt.Chart(fail).mark_text(dy=-17, fontWeight="bold", color="#d62728", text="lost").encode(
            x=x, y=y))
    return alt.layer(*layers).properties(title=title)


def chosen_paths_chart(belief, start, paths, *, hazards=None, panel=220,
                       title=("The path each objective", "chooses at this decision")):
    """The chosen path of each objective, one panel each, on the same belief.

    Objectives that choose the same path say so in their panel's title (drawn on one
    map they would hide each other); a path that enters a single cell stays visible.

    Parameters
    ----------
    belief : (n, n) array_like
    start : int
    paths : dict
        Objective label -> flat cells after each step.
    hazards : (n, n) bool array_like, optional
    panel : int
        Desktop width of each (square) panel.
    """
    import altair as alt

    from ..paper import display_name

    panels = []
    for i, (label, cells) in enumerate(paths.items()):
        twins = [display_name(o) for o, c in paths.items() if o != label and list(c) == list(cells)]
        entered = len(set(cells) - {int(start)})
        subtitle = [f"enters {entered} cell{'s' if entered != 1 else ''}"]
        if twins:
            subtitle.append("same path as " + ", ".join(twins))
        panels.append(paths_on_belief_chart(
            belief, start, list(cells), hazards=hazards, color=_OBJECTIVE_COLORS[i % 6],
            title=alt.TitleParams(display_name(label), subtitle=subtitle, fontSize=12)))
    return fit_grid(panels, panel=panel, height=panel, columns=(4, 2, 1), overhead=50, aspect=1,
                    title=alt.TitleParams(list(title) if not isinstance(title, str) else title)).resolve_scale(
        color="shared")


def prelec_chart(curves, *, alpha=0.8, alpha_range=(0.1, 3.0)):
    """Fig. 2: the Prelec weighting ``w_α(p)`` for several α.

    Lines per α (legend below), the identity (dashed; α = 1), the fixed point
    ``p = 1/e`` and a slider (``alpha``) drawing one more curve, computed in the page.

    Parameters
    ----------
    curves : pandas.DataFrame
        :func:`hazardval.analysis.theory.prelec_curves` output (columns alpha, p, w).
    alpha : float
        Initial slider value.
    """
    import math

    import altair as alt
    import numpy as np
    import pandas as pd

    slider = alt.param(name="alpha_slider", value=alpha,
                       bind=alt.binding_range(min=alpha_range[0], max=alpha_range[1], step=0.05, name="α (Prelec curvature): "))
    x = alt.X("p:Q", title="physical probability p (e.g. path risk R)")
    y = alt.Y("w:Q", title="weighted probability wα(p)")
    lines = alt.Chart(curves).mark_line(strokeWidth=1.8).encode(
        x=x, y=y, color=alt.Color("alpha:O", scale=alt.Scale(scheme="plasma"),
                                  legend=_bottom_legend("α", columns=4, symbolType="stroke")),
        tooltip=[alt.Tooltip("alpha:Q", title="α"), alt.Tooltip("p:Q", format=".3f"),
                 alt.Tooltip("w:Q", format=".3f")])
    identity = alt.Chart(pd.DataFrame({"p": [0.0, 1.0], "w": [0.0, 1.0]})).mark_line(
        strokeDash=[5, 4], color="black").encode(x=x, y=y)
    fixed = alt.Chart(pd.DataFrame({"p": [1 / math.e], "w": [1 / math.e], "label": ["fixed point p = 1/e"]})).encode(
        x=x, y=y, tooltip=[alt.Tooltip("p:Q", format=".4f"), alt.Tooltip("label:N")])
    grid = pd.DataFrame({"p": np.linspace(0, 1, 101)})
    live = alt.Chart(grid).transform_calculate(
        w="datum.p <= 0 ? 0 : (datum.p >= 1 ? 1 : exp(-pow(-log(datum.p), alpha_slider)))").mark_line(
        color="black", strokeWidth=3.5, opacity=0.45).encode(x=x, y=y, tooltip=[
            alt.Tooltip("p:Q", format=".3f"), alt.Tooltip("w:Q", title="w (slider α)", format=".3f")]).add_params(slider)
    chart = lines + identity + live + fixed.mark_point(size=110, color="black", filled=True) + fixed.mark_text(
        dx=10, dy=14, align="left").encode(text="label:N")
    chart = chart.properties(title=alt.TitleParams(["Prelec weighting", "wα(p) = exp(−(−log p)^α), β = 1"],
                                                   subtitle=["thick grey: one more α (chosen below the chart);", "dashed: the identity (α = 1)"]))
    return fit_single(chart, width=400, height=320, min_width=240, overhead=60)


def preference_map_chart(grid, curve, *, title=None):
    """Fig. 3(a): preference regions ``J_1 − J_2 = ΔB_α − η ΔW_α`` over (α, η).

    Parameters
    ----------
    grid : xarray.DataArray
        :func:`hazardval.analysis.theory.preference_grid` output.
    curve : pandas.DataFrame
        :func:`hazardval.analysis.theory.switching_curve` output (drawn where inside the map).
    """
    import altair as alt
    import numpy as np

    data = grid.to_dataframe(name="difference").reset_index()[["alpha", "eta", "difference"]].round(6)
    alphas, etas = np.sort(grid["alpha"].values), np.sort(grid["eta"].values)
    da = float(np.min(np.diff(alphas))) if alphas.size > 1 else 0.1
    de = float(np.min(np.diff(etas))) if etas.size > 1 else 0.1
    bound = float(np.nanmax(np.abs(data["difference"])))
    heat = alt.Chart(data).transform_calculate(
        alpha_lo=f"datum.alpha - {da / 2}", alpha_hi=f"datum.alpha + {da / 2}",
        eta_lo=f"datum.eta - {de / 2}", eta_hi=f"datum.eta + {de / 2}",
        prefers="datum.difference > 0 ? 'ζ₁ (more information, riskier)' : 'ζ₂ (safer)'",
    ).mark_rect().encode(
        x=alt.X("alpha_lo:Q", title="Prelec curvature α",
                scale=alt.Scale(domain=[alphas[0] - da / 2, alphas[-1] + da / 2], nice=False)),
        x2="alpha_hi:Q",
        y=alt.Y("eta_lo:Q", title="risk sensitivity η",
                scale=alt.Scale(domain=[etas[0] - de / 2, etas[-1] + de / 2], nice=False)),
        y2="eta_hi:Q",
        color=alt.Color("difference:Q", scale=alt.Scale(scheme="redblue", domain=[-bound, bound], reverse=True),
                        legend=_bottom_legend(["J(ζ₁) − J(ζ₂)", "(red: ζ₁ preferred, blue: ζ₂)"], gradientLength=180)),
        tooltip=[alt.Tooltip("alpha:Q", title="α", format=".2f"), alt.Tooltip("eta:Q", title="η", format=".2f"),
                 alt.Tooltip("difference:Q", title="J(ζ₁) − J(ζ₂)", format=".4f"), alt.Tooltip("prefers:N")])
    layers = [heat]
    inside = curve[(curve["eta_star"] >= etas[0]) & (curve["eta_star"] <= etas[-1]) & (curve["regime"] == "switch")]
    if len(inside):
        layers.append(alt.Chart(inside).mark_line(color="black", strokeWidth=2.5).encode(
            x="alpha:Q", y="eta_star:Q",
            tooltip=[alt.Tooltip("alpha:Q", title="α", format=".2f"),
                     alt.Tooltip("eta_star:Q", title="η*", format=".3f")]))
    chart = alt.layer(*layers).properties(title=alt.TitleParams(
        title or "Preference regions J(ζ₁) − J(ζ₂)", subtitle=["black: the switching boundary", "η*(α), Eq. (17)"]))
    return fit_single(chart, width=380, height=300, min_width=220, overhead=60)


def _alpha_domain(values):
    values = [float(v) for v in values]
    return [min(values + [1.0]), max(values + [1.0])]


def _thin_axis(values, *, most=8):
    """An axis with at most ``most`` round ticks over ``values`` (labels never run into each other)."""
    import math

    import altair as alt

    low, high = _alpha_domain(values)
    span = max(high - low, 1e-9)
    step = next(s for s in (0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0) if span / s <= most)
    ticks = [round(k * step, 10) for k in range(math.ceil(low / step - 1e-9), math.floor(high / step + 1e-9) + 1)]
    return alt.Axis(values=ticks, format="~g", labelOverlap="greedy", labelFlush=True)


def switching_curve_chart(curve, *, eta_max=None, title=None):
    """Fig. 3(b): the switching boundary ``η*(α) = ΔB_α / ΔW_α`` (Eq. (17)).

    Below the curve the planner prefers ζ₁, above it ζ₂. A dashed rule marks α = 1
    (linear risk weighting).
    """
    import altair as alt
    import pandas as pd

    data = curve[curve["regime"] == "switch"].copy()
    top = float(eta_max if eta_max is not None else max(1.0, 1.1 * data["eta_star"].max()))
    data["eta_star_shown"] = data["eta_star"].clip(upper=top)
    data["top"] = top
    x = alt.X("alpha:Q", title="Prelec curvature α", scale=alt.Scale(domain=_alpha_domain(data["alpha"]), nice=False),
              axis=_thin_axis(data["alpha"]))
    y = alt.Y("eta_star_shown:Q", title="switching risk sensitivity η*(α)", scale=alt.Scale(domain=[0, top]))
    tip = [alt.Tooltip("alpha:Q", title="α", format=".2f"), alt.Tooltip("eta_star:Q", title="η*", format=".3f"),
           alt.Tooltip("dB:Q", title="ΔBα", format=".4f"), alt.Tooltip("dW:Q", title="ΔWα", format=".4f")]
    regions = ["ζ₁ preferred (η < η*)", "ζ₂ preferred (η > η*)"]
    region = alt.Color("region:N", scale=alt.Scale(domain=regions, range=["#d6604d", "#4393c3"]),
                       legend=_bottom_legend(None, direction="vertical"))
    below = alt.Chart(data).transform_calculate(region=f"'{regions[0]}'").mark_area(opacity=0.25).encode(
        x=x, y=y, color=region)
    above = alt.Chart(data).transform_calculate(region=f"'{regions[1]}'").mark_area(opacity=0.25).encode(
        x=x, y="eta_star_shown:Q", y2="top:Q", color=region)
    line = alt.Chart(data).mark_line(color="black", strokeWidth=2.5, point=alt.OverlayMarkDef(size=18)).encode(
        x=x, y=y, tooltip=tip)
    one = alt.Chart(pd.DataFrame({"alpha": [1.0]})).mark_rule(strokeDash=[4, 4]).encode(x="alpha:Q")
    chart = (below + above + line + one).properties(title=alt.TitleParams(
        title or "Switching curve η*(α)", subtitle="dashed: α = 1, where wα is the identity"))
    return fit_single(chart, width=380, height=300, min_width=220, overhead=60)


def transformed_frontier_chart(points, lines, *, alpha=None, eta=None, eta_range=(0.0, 8.0), max_rows=1800):
    """Fig. 3(c): the transformed tradeoff set ``P_α`` (Eq. (19)), its frontier and supporting lines.

    Parameters
    ----------
    points : pandas.DataFrame
        :func:`hazardval.analysis.theory.transformed_points` rows for one or more alphas.
        Points with equal coordinates (per alpha) are drawn once (``paths`` counts them).
    lines : pandas.DataFrame
        :func:`hazardval.analysis.theory.supporting_lines` rows for the same alphas: the lines
        ``B_α = J* + η r`` (dashed) and their maximisers (diamonds).
    alpha : float, optional
        Initially shown alpha (radio buttons choose among the alphas of ``points``).
    eta : float, optional
        Initial value of the eta slider; the page draws that eta's supporting line and
        maximiser (computed in the browser from the same points).
    """
    import altair as alt
    import numpy as np
    import pandas as pd

    from ..analysis.theory import distinct_rows

    data = distinct_rows(points.sort_values("sequence_rank"), ["w_risk", "I_B"], decimals=9, by=["alpha"])
    data = data.rename(columns={"n_tied": "paths"})
    if len(data) > max_rows:  # keep the frontier, thin the dominated interior
        front = data[data["pareto"]]
        rest = data[~data["pareto"]]
        step = int(np.ceil(len(rest) / max(1, max_rows - len(front))))
        data = pd.concat([front, rest.iloc[::step]])
    data["set"] = np.where(data["pareto"], "Pareto frontier (upper left)", "dominated")
    alphas = sorted(float(a) for a in data["alpha"].unique())
    alpha = alphas[len(alphas) // 2] if alpha is None else float(alpha)
    eta = float(lines["eta"].median()) if eta is None else float(eta)
    pick = alt.param(name="frontier_alpha", value=alpha, bind=alt.binding_radio(options=alphas, name="α (Prelec curvature): "))
    slide = alt.param(name="frontier_eta", value=eta,
                      bind=alt.binding_range(min=eta_range[0], max=eta_range[1], step=0.05, name="η (risk sensitivity): "))
    keep = "datum.alpha == frontier_alpha"
    y_top = float(data["I_B"].max()) * 1.05 + 1e-9
    x = alt.X("w_risk:Q", title="perceived risk wα(R)", scale=alt.Scale(domain=[0, 1]))
    y = alt.Y("I_B:Q", title="Behavioral information Bα (nats)", scale=alt.Scale(domain=[0, y_top]))
    tip = [alt.Tooltip("path:Q"), alt.Tooltip("w_risk:Q", title="wα(R)", format=".3f"),
           alt.Tooltip("I_B:Q", title="Bα", format=".3f"), alt.Tooltip("failure_risk:Q", title="R", format=".3f"),
           alt.Tooltip("paths:Q", title="paths here"), alt.Tooltip("set:N")]
    base = alt.Chart(data).transform_filter(keep)
    sets = ["dominated", "Pareto frontier (upper left)"]
    cloud = base.mark_circle(size=26, opacity=0.6).encode(
        x=x, y=y, color=alt.Color("set:N", scale=alt.Scale(domain=sets, range=["#9ecae1", "#08519c"]),
                                  legend=_bottom_legend("paths", direction="vertical")), tooltip=tip)
    front = base.transform_filter("datum.pareto").mark_line(interpolate="step-after", color="#08519c").encode(
        x=x, y=y, order="w_risk:Q")
    fixed = alt.Chart(lines).transform_filter(keep).transform_calculate(r0="0", r1="1")
    eta_scale = alt.Scale(scheme="goldred")
    rules = fixed.mark_rule(strokeDash=[6, 4], strokeWidth=1.6, clip=True).encode(
        x="r0:Q", x2="r1:Q", y="y0:Q", y2="y1:Q",
        color=alt.Color("eta:O", scale=eta_scale, legend=_bottom_legend("η of the line", direction="vertical")),
        tooltip=[alt.Tooltip("eta:Q", title="η"), alt.Tooltip("J:Q", title="max J", format=".3f"),
                 alt.Tooltip("path:Q")])
    fixed_best = fixed.mark_point(shape="diamond", size=170, filled=True, stroke="black").encode(
        x="w_risk:Q", y="I_B:Q", color=alt.Color("eta:O", scale=eta_scale),
        tooltip=[alt.Tooltip("eta:Q", title="η"), alt.Tooltip("path:Q"), alt.Tooltip("w_risk:Q", format=".3f"),
                 alt.Tooltip("I_B:Q", title="Bα", format=".3f"), alt.Tooltip("J:Q", format=".3f")])
    live = base.transform_calculate(J="datum.I_B - frontier_eta * datum.w_risk").transform_window(
        order="rank()", sort=[alt.SortField("J", order="descending"), alt.SortField("sequence_rank")]
    ).transform_filter("datum.order == 1").transform_calculate(
        r0="0", r1="1", y0="datum.J", y1="datum.J + frontier_eta")
    live_rule = live.mark_rule(color="black", strokeWidth=2, clip=True).encode(
        x=alt.X("r0:Q"), x2="r1:Q", y=alt.Y("y0:Q"), y2="y1:Q")
    live_best = live.mark_point(shape="diamond", size=300, filled=True, color="black").encode(
        x="w_risk:Q", y="I_B:Q", tooltip=[alt.Tooltip("path:Q", title="maximiser (slider η)"),
                                          alt.Tooltip("J:Q", format=".3f"), alt.Tooltip("w_risk:Q", format=".3f"),
                                          alt.Tooltip("I_B:Q", title="Bα", format=".3f")])
    chart = alt.layer(alt.layer(cloud, front), alt.layer(rules, fixed_best), live_rule, live_best).add_params(
        pick, slide).resolve_scale(color="independent")
    chart = chart.properties(title=alt.TitleParams(
        ["Transformed tradeoff set Pα", "and supporting lines J = Bα − η wα(R)"],
        subtitle=["black: the line of the chosen η and its maximiser", "(α and η are chosen below the chart)"]))
    return fit_single(chart, width=420, height=340, min_width=240, overhead=60)


def case_study_chart(dataset, *, panel=260):
    """Fig. 4: the case study from its dataset.

    Three panels, two side by side (each half the column; on a phone one above the other):
    per objective, the belief with the planned path (cells in order; filled: observed,
    hollow: not), the true hazards and the failure cell; then the world's true hazards with
    the start. Titles give k/n observations, planned information and risk.

    Parameters
    ----------
    dataset : xarray.Dataset
        :meth:`hazardval.analysis.casestudy.CaseStudy.to_dataset` output.
    panel : int
        Desktop width of each (square) map.
    """
    import altair as alt
    import numpy as np

    from ..paper import display_name

    start = int(dataset.attrs["start"])
    hazards = dataset["hazards"].values
    n = hazards.shape[0]
    world = paths_on_belief_chart(np.asarray(hazards, dtype=float), start, None, title=alt.TitleParams(
        "World: the true hazards", subtitle=["unknown to the robot", "yellow: the start"], fontSize=12),
        value_title="true hazard (1: hazard)", scheme="reds")
    panels = []
    for i, label in enumerate(dataset["objective"].values):
        d = dataset.sel(objective=label)
        cells = [int(c) for c in d["path_cells"].values if c >= 0]
        steps = int(d["executed_steps"])
        observed = [c for k, c in enumerate(cells) if k < steps and d["observation"].values[k] >= 0]
        symbol = "Iₛ" if str(label).startswith("shannon") else "Bα"
        outcome = str(d["failure_cause"].values)
        subtitle = [f"observed {int(d['observed'])}/{int(d['planned_observations'])} planned cells",
                    f"{symbol} = {float(d['planned_information']):.2f} nats, R = {float(d['planned_risk']):.2f}",
                    f"{outcome} after {steps}/{len(cells)} steps"]
        panels.append(paths_on_belief_chart(
            dataset["belief"].values, start, cells, hazards=hazards, failure=int(d["failure_cell"]),
            observed=observed, color=_OBJECTIVE_COLORS[i % 6],
            title=alt.TitleParams(display_name(str(label)), subtitle=subtitle, fontSize=12)))
    panels.append(world)
    title = alt.TitleParams(
        ["Same world, belief bₜ and start", f"seed {dataset.attrs['seed']}, deployment {dataset.attrs['deployment']}, "
         f"{n}×{n}"], subtitle=["filled circles: observed; hollow: not observed;", "red crosses: true hazards"])
    return fit_grid(panels, panel=panel, height=panel, columns=(2, 1), overhead=45, aspect=1,
                    title=title).resolve_scale(color="independent")


# --- Stage 1 / Stage 2 charts -----------------------------------------------------

#: Colours of the objective families (Stage 1 / Stage 2 charts), in legend order.
FAMILY_COLORS = {
    "Shannon": "#d62728",
    "Behavioral IG": "#9467bd",
    "Behavioral risk": "#1f77b4",
    "Risk-penalized Shannon": "#ff7f0e",
    "Chance-constrained Shannon": "#2ca02c",
}
#: Colours of the Behavioral regimes (alpha-eta regime map).
REGIME_COLORS = {
    "aggressive": "#d62728",
    "intermediate": "#ffbf00",
    "conservative": "#1f77b4",
    "suppressed": "#b0b0b0",
}
#: Colour of degenerate objectives in the Stage 1 frontier.
DEGENERATE_COLOR = "#7f7f7f"


def family_scale():
    """The colour scale of the objective families (:data:`FAMILY_COLORS`), shared by every chart that colours by family."""
    import altair as alt

    return alt.Scale(domain=list(FAMILY_COLORS), range=list(FAMILY_COLORS.values()))


def _regime_scale():
    import altair as alt

    return alt.Scale(domain=list(REGIME_COLORS), range=list(REGIME_COLORS.values()))


def _objective_tooltip():
    import altair as alt

    return [
        alt.Tooltip("name:N", title="objective"),
        alt.Tooltip("family:N"),
        alt.Tooltip("status:N"),
        alt.Tooltip("entropy_reduction:Q", title="entropy reduction (nats)", format=".2f"),
        alt.Tooltip("hazard_risk:Q", title="hazard risk", format=".2f"),
        alt.Tooltip("total_risk:Q", title="total risk", format=".2f"),
        alt.Tooltip("losses:Q", format=".2f"),
        alt.Tooltip("hazard_losses:Q", title="hazard losses", format=".2f"),
        alt.Tooltip("noop_fraction:Q", title="no-op fraction", format=".0%"),
        alt.Tooltip("max_distance:Q", title="max distance (cells)", format=".2f"),
    ]


def _padded(values, fraction=0.04):
    """A linear scale starting a little below zero, so that points at zero clear the axis."""
    import altair as alt

    top = max(float(values.max()), 1e-9)
    return alt.Scale(domain=[-fraction * top, top * (1 + fraction)], nice=False)


def _positive_axis():
    """An axis that labels and grids only values >= 0 (the padding below zero stays blank)."""
    import altair as alt

    hidden = {"condition": {"test": "datum.value < 0", "value": 0}, "value": 1}
    return alt.Axis(labelExpr="datum.value < 0 ? '' : datum.label", gridOpacity=hidden, tickOpacity=hidden)


def stage1_frontier(points, *, title=("Stage 1: filtered non-degenerate", "information-risk frontier"),
                    width=560, height=380):
    """Fig. 5(a): entropy reduction against hazard risk per objective, with the Pareto frontier.

    Parameters
    ----------
    points : pandas.DataFrame
        :func:`hazardval.analysis.pooled_points` (means pooled over all runs, ``family``,
        ``status``, ``degenerate``, ``frontier``, ``paper``).
    title : str
    width, height : int
        Desktop size of the plot area.

    Returns
    -------
    altair.LayerChart
        Points coloured by family (legend) and shaped by status (legend); degenerate
        objectives grey crosses, those at the same position drawn once with their count;
        the frontier as a dashed line; the paper's Table 2 objectives drawn on top, numbered,
        their names in the subtitle. Click the family legend to
        highlight a family, hover for numbers, drag/scroll to pan and zoom.
    """
    import altair as alt

    data = points.reset_index()
    data = data[["objective", "name", "family", "status", "degenerate", "frontier", "paper", "entropy_reduction",
                 "hazard_risk", "total_risk", "losses", "hazard_losses", "noop_fraction", "max_distance"]].copy()
    pick = alt.selection_point(fields=["family"], bind="legend")
    x = alt.X("hazard_risk:Q", title="expected hazard risk (Σ R over deployments)",
              scale=_padded(data["hazard_risk"]), axis=_positive_axis())
    y = alt.Y("entropy_reduction:Q", title="entropy reduction (nats)", scale=_padded(data["entropy_reduction"]),
              axis=_positive_axis())
    shapes = alt.Scale(domain=["on frontier", "dominated", "degenerate"], range=["diamond", "circle", "cross"])
    family = alt.Color("family:N", scale=family_scale(), legend=_bottom_legend(
        "family", direction="vertical"))
    shape = alt.Shape("status:N", scale=shapes, legend=_bottom_legend("status", direction="vertical"))
    live = data[~data["degenerate"]]
    layers = []
    if data["frontier"].any():
        layers.append(alt.Chart(data).transform_filter("datum.frontier").mark_line(
            color="black", strokeDash=[6, 3], strokeWidth=1.5).encode(x=x, y=y, order="hazard_risk:Q"))
    layers.append(alt.Chart(live).mark_point(size=80, filled=True, strokeWidth=2).encode(
        x=x, y=y, color=family, shape=shape, opacity=alt.condition(pick, alt.value(0.85), alt.value(0.12)),
        tooltip=_objective_tooltip()).add_params(pick))
    stuck = data[data["degenerate"]]
    if len(stuck):
        grouped = stuck.groupby(["entropy_reduction", "hazard_risk"], as_index=False).agg(
            count=("name", "size"), names=("name", ", ".join), status=("status", "first"),
            family=("family", "first"))
        grouped["text"] = [f"{c} degenerate" if c > 1 else "degenerate" for c in grouped["count"]]
        marks = alt.Chart(grouped).encode(x=x, y=y)
        layers.append(marks.mark_point(size=140, strokeWidth=2.5, color=DEGENERATE_COLOR).encode(
            shape=shape, tooltip=[alt.Tooltip("count:Q", title="degenerate objectives here"),
                                  alt.Tooltip("names:N", title="objectives"),
                                  alt.Tooltip("entropy_reduction:Q", format=".2f"),
                                  alt.Tooltip("hazard_risk:Q", format=".2f")]))
        layers.append(marks.mark_text(align="left", dx=10, dy=-10, fontSize=12, color=DEGENERATE_COLOR).encode(
            text="text:N"))
    shown = data[data["paper"]].groupby(["entropy_reduction", "hazard_risk"], as_index=False).agg(
        text=("name", " = ".join), family=("family", "first"), status=("status", "first"))
    key = []
    if len(shown):
        # The paper's objectives, numbered from the most informative: a number beside each point (with
        # a white halo, so that it reads over the cloud) and the names in the subtitle. Nothing to
        # cross or to overlap, at any width.
        labels = shown.sort_values("entropy_reduction", ascending=False).reset_index(drop=True)
        labels["number"] = [str(i + 1) for i in range(len(labels))]
        key = [f"{n}: {t}" for n, t in zip(labels["number"], labels["text"])]
        layers.append(alt.Chart(labels).mark_point(size=150, filled=True, stroke="black", strokeWidth=1.2).encode(
            x=x, y=y, color=family, shape=shape, tooltip=[alt.Tooltip("text:N", title="paper's Table 2 objective")]))
        for stroke in ("white", None):
            text = alt.Chart(labels).mark_text(align="right", baseline="bottom", dx=-7, dy=-5, fontSize=13,
                                               fontWeight="bold", **({"stroke": stroke, "strokeWidth": 4}
                                                                      if stroke else {"color": "black"}))
            layers.append(text.encode(x=x, y=y, text="number:N"))
    subtitle = ["dashed: the frontier; numbered: the paper's Table 2 objectives"] + key
    chart = alt.layer(*layers).properties(title=alt.TitleParams(
        list(title) if not isinstance(title, str) else title, subtitle=subtitle)).interactive()
    return fit_single(chart, width=width, height=height, min_width=260, overhead=60)


def alpha_eta_regimes(regimes, *, title="Behavioral family: α-η regimes", cell=30):
    """Fig. 5(b): the α × η map of the Behavioral family.

    Parameters
    ----------
    regimes : pandas.DataFrame
        :func:`hazardval.analysis.behavioral_regimes`.
    title : str
    cell : int
        Heat-map cell size in pixels.

    Returns
    -------
    altair.ConcatChart
        Four panels (two side by side where they fit): heat maps of entropy reduction
        and hazard risk, the regime map (cells labelled with information per unit risk)
        and the settings in the information-risk plane, one line per α; every colour
        has its legend below its panel. Choosing an η (radio buttons, or clicking a cell
        of the entropy map) highlights it everywhere; double-click clears.
    """
    import altair as alt

    data = regimes.reset_index()
    data = data[["objective", "name", "alpha", "eta", "entropy_reduction", "hazard_risk", "losses", "risk_fraction",
                 "information_per_risk", "regime", "frontier", "degenerate"]].copy()
    data["alpha_label"] = [f"{a:g}" for a in data["alpha"]]
    data["eta_label"] = [f"{e:g}" for e in data["eta"]]
    etas = [f"{e:g}" for e in sorted(data["eta"].unique())]
    alphas = [f"{a:g}" for a in sorted(data["alpha"].unique())]
    pick = alt.selection_point(fields=["eta_label"], on="click", clear="dblclick",
                               bind=alt.binding_radio(options=etas, name="highlight η: "))
    tooltip = [
        alt.Tooltip("name:N", title="objective"),
        alt.Tooltip("regime:N"),
        alt.Tooltip("entropy_reduction:Q", title="entropy reduction (nats)", format=".2f"),
        alt.Tooltip("hazard_risk:Q", title="hazard risk", format=".2f"),
        alt.Tooltip("risk_fraction:Q", title="hazard risk / Shannon's", format=".0%"),
        alt.Tooltip("information_per_risk:Q", title="nats per unit risk", format=".2f"),
        alt.Tooltip("losses:Q", format=".2f"),
        alt.Tooltip("frontier:N", title="on the frontier"),
    ]
    x = alt.X("eta_label:O", title="η", sort=etas, axis=alt.Axis(labelAngle=0))
    y = alt.Y("alpha_label:O", title="α", sort=alphas[::-1])
    base = alt.Chart(data).encode(x=x, y=y, tooltip=tooltip)
    highlight = dict(opacity=alt.condition(pick, alt.value(1.0), alt.value(0.35)),
                     stroke=alt.condition(pick, alt.value("black"), alt.value(None)))

    def heat(field, scheme, label):
        return base.mark_rect(strokeWidth=1.5).encode(
            color=alt.Color(f"{field}:Q", scale=alt.Scale(scheme=scheme),
                            legend=_bottom_legend(label, direction="horizontal", gradientLength=cell * len(etas) - 20)),
            **highlight).properties(title=label)

    info = heat("entropy_reduction", "viridis", "entropy reduction (nats)").add_params(pick)
    risk = heat("hazard_risk", "orangered", "hazard risk")
    regime = base.mark_rect(strokeWidth=1.5).encode(
        color=alt.Color("regime:N", scale=_regime_scale(), legend=_bottom_legend("regime", columns=2)),
        **highlight)
    text = base.transform_filter("isValid(datum.information_per_risk)").mark_text(fontSize=12).encode(
        text=alt.Text("information_per_risk:Q", format=".2f"),
        color=alt.condition("datum.regime == 'conservative' || datum.regime == 'aggressive'",
                            alt.value("white"), alt.value("black")))
    plane_x = alt.X("hazard_risk:Q", title="hazard risk")
    plane_y = alt.Y("entropy_reduction:Q", title="entropy reduction (nats)")
    plane = alt.Chart(data)
    lines = plane.mark_line(color="#999999", strokeWidth=1).encode(
        x=plane_x, y=plane_y, detail="alpha_label:N", order="eta:Q")
    dots = plane.mark_point(filled=True).encode(
        x=plane_x, y=plane_y, tooltip=tooltip,
        color=alt.Color("regime:N", scale=_regime_scale(), legend=_bottom_legend("regime", columns=2)),
        size=alt.condition(pick, alt.value(160), alt.value(40)),
        opacity=alt.condition(pick, alt.value(1.0), alt.value(0.35)),
        shape=alt.Shape("on_frontier:N", scale=alt.Scale(domain=["on the frontier", "not on it"],
                                                          range=["diamond", "circle"]),
                        legend=_bottom_legend("Stage 1 frontier", direction="vertical")))
    scatter = alt.layer(lines, dots.transform_calculate(
        on_frontier="datum.frontier ? 'on the frontier' : 'not on it'")).properties(
        title=alt.TitleParams("information-risk plane", subtitle="one grey line per α (η increasing)"))
    panels = [info, risk, alt.layer(regime, text).properties(title="regime (label: nats per unit risk)"), scatter]
    return fit_grid(panels, panel=cell * len(etas), height=cell * len(alphas), columns=(4, 2, 1), overhead=60,
                    title=title).resolve_scale(color="independent", shape="independent")


def stage2_frequency(membership, *, title=("Stage 2: frontier frequency", "across scenarios"), width=200):
    """Fig. 6: how often each objective is on the filtered non-degenerate frontier.

    Parameters
    ----------
    membership : pandas.DataFrame
        :func:`hazardval.analysis.frontier_membership` (one row per scenario and objective).
    title : str
    width : int
        Desktop width of the plots.

    Returns
    -------
    altair.ConcatChart
        Bars of the frontier frequency over the scenarios chosen with the structure,
        density and lethality drop-downs (default: all 36), coloured by family (legend);
        beside it (below it on a phone), the breakdown by structure, by density and by
        lethality as one heat map.
    """
    import altair as alt
    import pandas as pd

    data = membership[["objective", "name", "family", "structure", "density", "lethality", "frontier",
                       "degenerate", "entropy_reduction", "hazard_risk"]].copy()
    order = (data.groupby("name", sort=False)["frontier"].mean().sort_values(ascending=False, kind="mergesort")
             .index.tolist())

    def dropdown(field, label):
        values = sorted(data[field].unique())
        return alt.selection_point(fields=[field], bind=alt.binding_select(
            options=[None] + values, labels=["all"] + [f"{v:g}" if isinstance(v, float) else str(v) for v in values],
            name=f"{label} "))

    structure, density, lethality = dropdown("structure", "structure"), dropdown("density", "density"), dropdown(
        "lethality", "lethality")
    bars = alt.Chart(data).transform_filter(structure).transform_filter(density).transform_filter(
        lethality).transform_aggregate(
        frequency="mean(frontier)", count="sum(frontier)", scenarios="count()", degenerate="sum(degenerate)",
        entropy="mean(entropy_reduction)", risk="mean(hazard_risk)", groupby=["objective", "name", "family"],
    ).mark_bar().encode(
        x=alt.X("frequency:Q", title=["fraction of the chosen", "scenarios on the frontier"],
                scale=alt.Scale(domain=[0, 1]), axis=alt.Axis(format="%")),
        y=alt.Y("name:N", sort=order, title=None),
        color=alt.Color("family:N", scale=family_scale(), legend=_bottom_legend("family", direction="vertical")),
        tooltip=[alt.Tooltip("name:N", title="objective"),
                 alt.Tooltip("frequency:Q", format=".0%"), alt.Tooltip("count:Q", title="on the frontier"),
                 alt.Tooltip("scenarios:Q"), alt.Tooltip("degenerate:Q", title="degenerate in"),
                 alt.Tooltip("entropy:Q", title="mean entropy reduction", format=".2f"),
                 alt.Tooltip("risk:Q", title="mean hazard risk", format=".2f")],
    ).add_params(structure, density, lethality).properties(title=alt.TitleParams(title, limit=300))
    facets = []
    for field, label in (("structure", "structure"), ("density", "density"), ("lethality", "lethality")):
        part = data.groupby(["name", field], as_index=False)["frontier"].agg(frequency="mean", count="sum",
                                                                             scenarios="size")
        part["facet"] = label
        part["value"] = [f"{v:g}" if isinstance(v, float) else str(v) for v in part[field]]
        part["column"] = [f"{label} {v}" for v in part["value"]]
        facets.append(part.drop(columns=[field]))
    breakdown = pd.concat(facets, ignore_index=True)
    columns = list(dict.fromkeys(breakdown["column"]))
    heat = alt.Chart(breakdown).mark_rect().encode(
        x=alt.X("column:O", sort=columns, title=["scenarios with this structure,", "density or lethality"],
                axis=alt.Axis(labelAngle=-50)),
        y=alt.Y("name:N", sort=order, title=None),
        color=alt.Color("frequency:Q", scale=alt.Scale(scheme="blues", domain=[0, 1]),
                        legend=_bottom_legend("frequency on the frontier", format="%", gradientLength=160)),
        tooltip=[alt.Tooltip("name:N", title="objective"), alt.Tooltip("facet:N"), alt.Tooltip("value:N"),
                 alt.Tooltip("frequency:Q", format=".0%"), alt.Tooltip("count:Q", title="on the frontier"),
                 alt.Tooltip("scenarios:Q")],
    ).properties(title=alt.TitleParams(["breakdown: frequency over the", "scenarios of each facet value"]))
    # Side by side where the column allows it (a desktop, the static export and the PDF), one above
    # the other on a phone.
    return fit_grid([bars, heat], panel=width, height=18 * len(order), columns=(2, 1), overhead=190,
                    min_width=110).resolve_scale(color="independent")
