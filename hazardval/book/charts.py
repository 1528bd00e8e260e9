"""Charts layer: altair charts of the theory, the case study and the sweeps.

Every function takes data (belief maps, candidate-path tables, sweep datasets or the
analysis tables) and returns an ``altair`` chart with tooltips; charts with parameters
a reader would want to slide (alpha, eta, delta) carry interactive selections. No
model code lives here: values come from :mod:`hazardval.model.information`,
:mod:`hazardval.model.planner` and :mod:`hazardval.analysis`.
"""

from __future__ import annotations

# --- theory and case study charts -------------------------------------------------
# Charts of notebooks/01_theory.ipynb and notebooks/02_case_study.ipynb. Inputs come
# from hazardval.analysis.theory and hazardval.analysis.casestudy; altair is imported lazily.

_OBJECTIVE_COLORS = ("#4c78a8", "#f58518", "#54a24b", "#b279a2", "#e45756", "#72b7b2")


def _grid_frame(values, name):
    import numpy as np
    import pandas as pd

    values = np.asarray(values)
    n = values.shape[0]
    rows, cols = np.indices(values.shape)
    return pd.DataFrame({"row": rows.ravel(), "col": cols.ravel(), "cell": np.arange(n * n), name: values.ravel()})


def _info_field(label):
    """The information column objective ``label`` scores and its axis title."""
    from ..model.objectives import parse_method
    from ..analysis.theory import method_information_column

    m = parse_method(label)
    column = method_information_column(m)
    if column == "shannon_information":
        return column, "Shannon information I_S (nats)"
    return column, f"Behavioral information I_B (alpha={m.gain_kind[1]:g}, nats)"


def concept_chart(table, top=None, *, methods=None, width=230, height=210):
    """Candidate paths by information and failure risk, as each objective ranks them.

    One panel per objective (paper fig. concept (a, c)): every distinct candidate path
    of one decision at ``(information the objective uses, R_fail)``, coloured by its
    objective value (light grey: infeasible), the objective's choice as a large diamond and
    its top-3 distinct values numbered. Hovering a path highlights it in every panel.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`hazardval.analysis.theory.rank_paths` table.
    top : pandas.DataFrame, optional
        :func:`hazardval.analysis.theory.top_paths` of ``table`` (default: computed, k=3).
    methods : dict, optional
        Label -> column name (default ``table.attrs["methods"]``).
    """
    import altair as alt
    import numpy as np

    from ..analysis.theory import top_paths

    methods = dict(methods or table.attrs["methods"])
    if top is None:
        top = top_paths(table, 3)
    keep = ["path", "actions", "shannon_information", "failure_risk"]
    keep += [c for c in table.columns if c.startswith("I_B_")]
    keep += [f"J_{n}" for n in methods.values()] + [f"rank_{n}" for n in methods.values()]
    data = table[keep].copy()
    for name in methods.values():
        j = data[f"J_{name}"].to_numpy()
        data[f"J_{name}"] = np.where(np.isfinite(j), j, np.nan)
    data = data.round(5)
    hover = alt.selection_point(fields=["path"], on="pointerover", empty=False, clear="pointerout")
    panels = []
    for i, (label, name) in enumerate(methods.items()):
        x_field, x_title = _info_field(label)
        tooltip = [alt.Tooltip("path:Q"), alt.Tooltip("actions:N"), alt.Tooltip(f"{x_field}:Q", title=x_field, format=".3f"),
                   alt.Tooltip("failure_risk:Q", title="R_fail", format=".3f"),
                   alt.Tooltip(f"J_{name}:Q", title="J", format=".3f"), alt.Tooltip(f"rank_{name}:Q", title="rank")]
        base = alt.Chart(data).encode(
            x=alt.X(f"{x_field}:Q", title=x_title),
            y=alt.Y("failure_risk:Q", title="failure risk R_fail", scale=alt.Scale(domain=[0, 1])),
        )
        feasible = f"isValid(datum['J_{name}'])"
        cloud = base.transform_filter(feasible).mark_circle(opacity=0.55).encode(
            color=alt.Color(f"J_{name}:Q", scale=alt.Scale(scheme="viridis"), legend=None),
            size=alt.condition(hover, alt.value(160), alt.value(28)),
            stroke=alt.condition(hover, alt.value("black"), alt.value(None)),
            tooltip=tooltip,
        ).add_params(hover)
        infeasible = base.transform_filter(f"!{feasible}").mark_circle(opacity=0.5, color="#cccccc", size=24).encode(
            tooltip=tooltip[:4])
        cloud = infeasible + cloud
        mine = top[top["objective"] == label]  # its information is the x_field column
        marks = alt.Chart(mine).encode(x="information:Q", y="failure_risk:Q", tooltip=[
            alt.Tooltip("rank:Q"), alt.Tooltip("actions:N"), alt.Tooltip("information:Q", format=".3f"),
            alt.Tooltip("failure_risk:Q", title="R_fail", format=".3f"), alt.Tooltip("J:Q", format=".3f"),
            alt.Tooltip("n_tied:Q", title="paths with these values")])
        chosen = marks.transform_filter("datum.rank == 1").mark_point(
            shape="diamond", size=260, filled=True, color=_OBJECTIVE_COLORS[i % 6], stroke="black", strokeWidth=1)
        ring = marks.mark_point(size=150, color="black", strokeWidth=1.2)
        text = marks.mark_text(dx=9, dy=-9, fontWeight="bold").encode(text="rank:Q")
        panels.append((cloud + ring + chosen + text).properties(width=width, height=height, title=label))
    return alt.concat(*panels, columns=2).resolve_scale(color="independent").properties(
        title="Candidate paths of one decision, ranked by each objective")


def paths_on_belief_chart(belief, start, paths, *, hazards=None, failures=None, observed=None, title="",
                          size=260, colors=None, value_title="belief b(c)", scheme="greys"):
    """The belief as a heatmap with paths drawn on it, the start marked.

    Parameters
    ----------
    belief : (n, n) array_like
    start : int
        Flat index of the start cell.
    paths : dict
        Label -> list of flat cells after each step (the start is prepended).
    hazards : (n, n) bool array_like, optional
        True hazards, drawn as small black crosses.
    failures : dict, optional
        Label -> flat cell where that path's robot was lost (-1 or None: none).
    observed : dict, optional
        Label -> list of flat cells observed (filled); other entered cells are hollow.
    colors : sequence of str, optional
        One colour per path (a legend is drawn only for several paths).
    value_title, scheme : str
        Legend title and colour scheme of the heatmap.
    """
    import altair as alt
    import numpy as np
    import pandas as pd

    belief = np.asarray(belief, dtype=float)
    n = belief.shape[0]
    colors = list(colors or _OBJECTIVE_COLORS)
    grid = _grid_frame(belief, "belief")
    x = alt.X("col:O", title="col", axis=alt.Axis(values=list(range(0, n, 2))))
    y = alt.Y("row:O", title="row", axis=alt.Axis(values=list(range(0, n, 2))))
    heat = alt.Chart(grid).mark_rect().encode(
        x=x, y=y, color=alt.Color("belief:Q", scale=alt.Scale(scheme=scheme, domain=[0, 1]),
                                  legend=alt.Legend(title=value_title)),
        tooltip=["row:O", "col:O", "cell:Q", alt.Tooltip("belief:Q", title=value_title, format=".3f")])
    layers = [heat]
    if hazards is not None:
        hz = _grid_frame(np.asarray(hazards).astype(int), "hazard")
        hz = hz[hz["hazard"] == 1]
        layers.append(alt.Chart(hz).mark_point(shape="cross", size=55, color="#d62728", filled=True, opacity=0.9)
                      .encode(x=x, y=y, tooltip=["row:O", "col:O", alt.Tooltip("hazard:Q", title="true hazard")]))
    if not paths:
        home = pd.DataFrame([{"row": int(start) // n, "col": int(start) % n, "cell": int(start), "what": "start"}])
        layers.append(alt.Chart(home).mark_point(shape="square", size=200, color="#ffbf00", filled=True,
                                                 stroke="black").encode(x=x, y=y, tooltip=["what:N", "row:O", "col:O"]))
        return alt.layer(*layers).properties(width=size, height=size, title=title)
    rows = []
    for i, (label, cells) in enumerate(paths.items()):
        seen = set(observed.get(label, [])) if observed else None
        for step, c in enumerate([int(start)] + [int(v) for v in cells]):
            rows.append({"path": label, "step": step, "row": c // n, "col": c % n, "cell": c,
                         "observed": "start" if step == 0 else ("yes" if seen is None or c in seen else "no")})
    steps = pd.DataFrame(rows)
    domain = list(paths)
    legend = alt.Legend(title="path", orient="bottom", direction="vertical") if len(domain) > 1 else None
    color = alt.Color("path:N", scale=alt.Scale(domain=domain, range=colors[:len(domain)]), legend=legend)
    plain = alt.Color("path:N", scale=alt.Scale(domain=domain, range=colors[:len(domain)]), legend=None)
    tip = ["path:N", "step:Q", "row:O", "col:O", "observed:N"]
    for i, label in enumerate(domain):
        # Identical paths would hide each other: shift each by a few pixels.
        shift = (i - (len(domain) - 1) / 2) * 4.0
        mine = steps[steps["path"] == label]
        layers.append(alt.Chart(mine).mark_line(strokeWidth=3, opacity=0.85, xOffset=shift, yOffset=shift).encode(
            x=x, y=y, color=color if i == 0 else plain, order="step:Q"))
        layers.append(alt.Chart(mine[mine["step"] > 0]).mark_point(size=70, strokeWidth=2, xOffset=shift,
                                                                   yOffset=shift).encode(
            x=x, y=y, color=plain, fill=alt.condition("datum.observed == 'yes'", plain, alt.value("white")),
            tooltip=tip))
    layers.append(alt.Chart(steps[steps["step"] == 0].drop_duplicates("cell")).mark_point(
        shape="square", size=200, color="#ffbf00", filled=True, stroke="black").encode(x=x, y=y, tooltip=tip))
    if failures:
        fail = pd.DataFrame([{"path": k, "row": v // n, "col": v % n, "cell": v} for k, v in failures.items()
                             if v is not None and v >= 0])
        if not fail.empty:
            layers.append(alt.Chart(fail).mark_point(shape="cross", size=420, color="#d62728", strokeWidth=2,
                                                     filled=False, angle=45).encode(
                x=x, y=y, tooltip=["path:N", "row:O", "col:O", alt.Tooltip("cell:Q", title="failure cell")]))
            layers.append(alt.Chart(fail).mark_text(dy=-17, fontWeight="bold", color="#d62728", text="lost").encode(x=x, y=y))
    return alt.layer(*layers).properties(width=size, height=size, title=title)


def prelec_chart(curves, *, alpha=0.8, alpha_range=(0.1, 3.0)):
    """Prelec weighting ``w_alpha(p)`` for several alphas (paper fig. prelec_weighting).

    Lines per alpha, the identity (dashed), the fixed point ``p = 1/e`` and a slider
    (``alpha``) drawing one more curve, computed in the page.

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
                       bind=alt.binding_range(min=alpha_range[0], max=alpha_range[1], step=0.05, name="alpha "))
    x = alt.X("p:Q", title="physical probability p (e.g. path risk R_fail)")
    y = alt.Y("w:Q", title="weighted probability w_alpha(p)")
    lines = alt.Chart(curves).mark_line(strokeWidth=1.8).encode(
        x=x, y=y, color=alt.Color("alpha:O", scale=alt.Scale(scheme="plasma"), title="alpha"),
        tooltip=[alt.Tooltip("alpha:Q"), alt.Tooltip("p:Q", format=".3f"), alt.Tooltip("w:Q", format=".3f")])
    identity = alt.Chart(pd.DataFrame({"p": [0.0, 1.0], "w": [0.0, 1.0]})).mark_line(
        strokeDash=[5, 4], color="black").encode(x=x, y=y)
    fixed = alt.Chart(pd.DataFrame({"p": [1 / math.e], "w": [1 / math.e], "label": ["fixed point p = 1/e"]})).encode(
        x=x, y=y, tooltip=[alt.Tooltip("p:Q", format=".4f"), alt.Tooltip("label:N")])
    grid = pd.DataFrame({"p": np.linspace(0, 1, 101)})
    live = alt.Chart(grid).transform_calculate(
        w="datum.p <= 0 ? 0 : (datum.p >= 1 ? 1 : exp(-pow(-log(datum.p), alpha_slider)))").mark_line(
        color="black", strokeWidth=3.5, opacity=0.45).encode(x=x, y=y, tooltip=[
            alt.Tooltip("p:Q", format=".3f"), alt.Tooltip("w:Q", title="w (slider alpha)", format=".3f")]).add_params(slider)
    chart = lines + identity + live + fixed.mark_point(size=110, color="black", filled=True) + fixed.mark_text(
        dx=10, dy=14, align="left").encode(text="label:N")
    return chart.properties(width=380, height=330, title="Prelec weighting w_alpha(p) = exp(-(-log p)^alpha), beta = 1")


def preference_map_chart(grid, curve, *, title=None):
    """Preference regions ``J_1 - J_2 = dB_alpha - eta dW_alpha`` over (alpha, eta) (fig. theory_geometry (a)).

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
        prefers="datum.difference > 0 ? 'path 1 (more information, riskier)' : 'path 2 (safer)'",
    ).mark_rect().encode(
        x=alt.X("alpha_lo:Q", title="Prelec curvature alpha", scale=alt.Scale(domain=[alphas[0] - da / 2, alphas[-1] + da / 2], nice=False)),
        x2="alpha_hi:Q",
        y=alt.Y("eta_lo:Q", title="risk sensitivity eta", scale=alt.Scale(domain=[etas[0] - de / 2, etas[-1] + de / 2], nice=False)),
        y2="eta_hi:Q",
        color=alt.Color("difference:Q", title="J1 - J2", scale=alt.Scale(scheme="redblue", domain=[-bound, bound], reverse=True)),
        tooltip=[alt.Tooltip("alpha:Q", format=".2f"), alt.Tooltip("eta:Q", format=".2f"),
                 alt.Tooltip("difference:Q", title="J1 - J2", format=".4f"), "prefers:N"])
    inside = curve[(curve["eta_star"] >= etas[0]) & (curve["eta_star"] <= etas[-1]) & (curve["regime"] == "switch")]
    line = alt.Chart(inside).mark_line(color="black", strokeWidth=2.5).encode(
        x="alpha:Q", y="eta_star:Q",
        tooltip=[alt.Tooltip("alpha:Q", format=".2f"), alt.Tooltip("eta_star:Q", title="eta*", format=".3f")])
    return (heat + line).properties(width=360, height=300, title=title or "Preference regions: J(path 1) - J(path 2)")


def switching_curve_chart(curve, *, eta_max=None, title=None):
    """The switching boundary ``eta*(alpha) = dB_alpha / dW_alpha`` (eq. eta_star, fig. theory_geometry (b)).

    Below the curve the planner prefers path 1, above it path 2. A rule marks alpha = 1
    (linear risk weighting).
    """
    import altair as alt
    import pandas as pd

    data = curve[curve["regime"] == "switch"].copy()
    top = float(eta_max if eta_max is not None else max(1.0, 1.1 * data["eta_star"].max()))
    data["eta_star_shown"] = data["eta_star"].clip(upper=top)
    data["top"] = top
    x = alt.X("alpha:Q", title="Prelec curvature alpha")
    y = alt.Y("eta_star_shown:Q", title="switching risk sensitivity eta*(alpha)", scale=alt.Scale(domain=[0, top]))
    tip = [alt.Tooltip("alpha:Q", format=".2f"), alt.Tooltip("eta_star:Q", title="eta*", format=".3f"),
           alt.Tooltip("dB:Q", title="dB_alpha", format=".4f"), alt.Tooltip("dW:Q", title="dW_alpha", format=".4f")]
    below = alt.Chart(data).mark_area(color="#d6604d", opacity=0.25).encode(x=x, y=y)
    above = alt.Chart(data).mark_area(color="#4393c3", opacity=0.25).encode(x=x, y="eta_star_shown:Q", y2="top:Q")
    line = alt.Chart(data).mark_line(color="black", strokeWidth=2.5, point=alt.OverlayMarkDef(size=18)).encode(
        x=x, y=y, tooltip=tip)
    labels = alt.Chart(pd.DataFrame({"alpha": [data["alpha"].min(), data["alpha"].min()],
                                     "eta": [0.04 * top, 0.96 * top],
                                     "text": ["path 1 preferred", "path 2 preferred"]})).mark_text(
        align="left", dx=4, fontWeight="bold").encode(x="alpha:Q", y="eta:Q", text="text:N")
    one = alt.Chart(pd.DataFrame({"alpha": [1.0]})).mark_rule(strokeDash=[4, 4]).encode(x="alpha:Q")
    return (below + above + line + one + labels).properties(width=360, height=300,
                                                            title=title or "Switching curve eta*(alpha)")


def transformed_frontier_chart(points, lines, *, alpha=None, eta=None, eta_range=(0.0, 8.0), max_rows=1800):
    """The transformed tradeoff set ``(w_alpha(R), I_B)``, its frontier and supporting lines (Prop. 2).

    Parameters
    ----------
    points : pandas.DataFrame
        :func:`hazardval.analysis.theory.transformed_points` rows for one or more alphas.
        Points with equal coordinates (per alpha) are drawn once (``paths`` counts them).
    lines : pandas.DataFrame
        :func:`hazardval.analysis.theory.supporting_lines` rows for the same alphas: the lines
        ``I_B = J* + eta r`` (dashed) and their maximisers (diamonds).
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
    alphas = sorted(float(a) for a in data["alpha"].unique())
    alpha = alphas[len(alphas) // 2] if alpha is None else float(alpha)
    eta = float(lines["eta"].median()) if eta is None else float(eta)
    pick = alt.param(name="frontier_alpha", value=alpha, bind=alt.binding_radio(options=alphas, name="alpha "))
    slide = alt.param(name="frontier_eta", value=eta,
                      bind=alt.binding_range(min=eta_range[0], max=eta_range[1], step=0.05, name="eta "))
    keep = "datum.alpha == frontier_alpha"
    y_top = float(data["I_B"].max()) * 1.05 + 1e-9
    x = alt.X("w_risk:Q", title="perceived risk w_alpha(R_fail)", scale=alt.Scale(domain=[0, 1]))
    y = alt.Y("I_B:Q", title="Behavioral information I_B (nats)", scale=alt.Scale(domain=[0, y_top]))
    tip = [alt.Tooltip("path:Q"), alt.Tooltip("w_risk:Q", format=".3f"), alt.Tooltip("I_B:Q", format=".3f"),
           alt.Tooltip("failure_risk:Q", title="R_fail", format=".3f"), alt.Tooltip("paths:Q", title="paths here"),
           alt.Tooltip("pareto:N")]
    base = alt.Chart(data).transform_filter(keep)
    cloud = base.mark_circle(size=26, opacity=0.5).encode(
        x=x, y=y, color=alt.Color("pareto:N", scale=alt.Scale(domain=[False, True], range=["#9ecae1", "#08519c"]),
                                  legend=alt.Legend(title="Pareto (upper-left)")), tooltip=tip)
    front = base.transform_filter("datum.pareto").mark_line(interpolate="step-after", color="#08519c").encode(
        x=x, y=y, order="w_risk:Q")
    fixed = alt.Chart(lines).transform_filter(keep).transform_calculate(r0="0", r1="1")
    eta_scale = alt.Scale(scheme="goldred")
    rules = fixed.mark_rule(strokeDash=[6, 4], strokeWidth=1.6, clip=True).encode(
        x="r0:Q", x2="r1:Q", y="y0:Q", y2="y1:Q",
        color=alt.Color("eta:O", scale=eta_scale, legend=alt.Legend(title="supporting line, eta")),
        tooltip=[alt.Tooltip("eta:Q"), alt.Tooltip("J:Q", title="max J", format=".3f"), alt.Tooltip("path:Q")])
    fixed_best = fixed.mark_point(shape="diamond", size=170, filled=True, stroke="black").encode(
        x="w_risk:Q", y="I_B:Q", color=alt.Color("eta:O", scale=eta_scale, legend=None),
        tooltip=[alt.Tooltip("eta:Q"), alt.Tooltip("path:Q"), alt.Tooltip("w_risk:Q", format=".3f"),
                 alt.Tooltip("I_B:Q", format=".3f"), alt.Tooltip("J:Q", format=".3f")])
    live = base.transform_calculate(J="datum.I_B - frontier_eta * datum.w_risk").transform_window(
        order="rank()", sort=[alt.SortField("J", order="descending"), alt.SortField("sequence_rank")]
    ).transform_filter("datum.order == 1").transform_calculate(
        r0="0", r1="1", y0="datum.J", y1="datum.J + frontier_eta")
    live_rule = live.mark_rule(color="black", strokeWidth=2, clip=True).encode(
        x=alt.X("r0:Q"), x2="r1:Q", y=alt.Y("y0:Q"), y2="y1:Q")
    live_best = live.mark_point(shape="diamond", size=300, filled=True, color="black").encode(
        x="w_risk:Q", y="I_B:Q", tooltip=[alt.Tooltip("path:Q", title="maximiser (slider eta)"),
                                          alt.Tooltip("J:Q", format=".3f"), alt.Tooltip("w_risk:Q", format=".3f"),
                                          alt.Tooltip("I_B:Q", format=".3f")])
    chart = alt.layer(alt.layer(cloud, front), alt.layer(rules, fixed_best), live_rule, live_best).add_params(
        pick, slide).resolve_scale(color="independent")
    return chart.properties(width=420, height=340,
                            title="Transformed tradeoff set P_alpha and supporting lines J = I_B - eta w_alpha(R)")


def case_study_chart(dataset, *, size=260):
    """The case study (paper fig. valuation_case_study) from its dataset.

    Three panels: the world's true hazards with the start; then, per objective, the
    belief with the planned path (cells in order; filled: observed, hollow: not), the
    true hazards and the failure cell. Titles give k/n observations, planned information
    and risk.

    Parameters
    ----------
    dataset : xarray.Dataset
        :meth:`hazardval.analysis.casestudy.CaseStudy.to_dataset` output.
    """
    import altair as alt
    import numpy as np

    start = int(dataset.attrs["start"])
    hazards = dataset["hazards"].values
    n = hazards.shape[0]
    world = paths_on_belief_chart(np.asarray(hazards, dtype=float), start, {}, title="World: true hazards",
                                  size=size, value_title="hazard Z_c", scheme="reds")
    panels = [world]
    for i, label in enumerate(dataset["objective"].values):
        d = dataset.sel(objective=label)
        cells = [int(c) for c in d["path_cells"].values if c >= 0]
        steps = int(d["executed_steps"])
        observed = [c for k, c in enumerate(cells) if k < steps and d["observation"].values[k] >= 0]
        title = [f"{label}", f"observed {int(d['observed'])}/{int(d['planned_observations'])}, "
                 f"I = {float(d['planned_information']):.2f} nats, R_fail = {float(d['planned_risk']):.2f}",
                 f"outcome: {str(d['failure_cause'].values)} after {steps}/{len(cells)} steps"]
        panels.append(paths_on_belief_chart(
            dataset["belief"].values, start, {str(label): cells}, hazards=hazards,
            failures={str(label): int(d["failure_cell"])}, observed={str(label): observed},
            title=alt.TitleParams(title, fontSize=11), size=size, colors=[_OBJECTIVE_COLORS[i % 6]]))
    return alt.hconcat(*panels).resolve_scale(color="independent", fill="independent").properties(
        title=f"Same world, belief and start (seed {dataset.attrs['seed']}, deployment {dataset.attrs['deployment']}, "
              f"{n}x{n})")



# --- Stage 1 / Stage 2 charts -----------------------------------------------------

#: Colours of the method families (Stage 1 / Stage 2 charts), in legend order.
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


def _family_scale():
    import altair as alt

    return alt.Scale(domain=list(FAMILY_COLORS), range=list(FAMILY_COLORS.values()))


def _regime_scale():
    import altair as alt

    return alt.Scale(domain=list(REGIME_COLORS), range=list(REGIME_COLORS.values()))


def _method_tooltip():
    import altair as alt

    return [
        alt.Tooltip("name:N", title="method"),
        alt.Tooltip("method:N", title="label"),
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


def stage1_frontier(points, *, title="Stage 1: filtered non-degenerate information-risk frontier",
                    width=430, height=360):
    """Entropy reduction against hazard risk per method, with the Pareto frontier (fig. stage1_pareto).

    Parameters
    ----------
    points : pandas.DataFrame
        :func:`hazardval.analysis.pooled_points` (means pooled over all runs, ``family``,
        ``status``, ``degenerate``, ``frontier``, ``paper``).
    title : str
    width, height : int

    Returns
    -------
    altair.LayerChart
        Points coloured by family (degenerate methods grey crosses), the frontier as a
        dashed line, the paper's table methods labelled; click the legend to highlight a
        family, hover for numbers, drag/scroll to pan and zoom.
    """
    import altair as alt

    data = points.reset_index()
    data = data[["method", "name", "family", "status", "degenerate", "frontier", "paper", "entropy_reduction",
                 "hazard_risk", "total_risk", "losses", "hazard_losses", "noop_fraction", "max_distance"]]
    pick = alt.selection_point(fields=["family"], bind="legend")
    x = alt.X("hazard_risk:Q", title="expected hazard risk (sum of R_fail over deployments)")
    y = alt.Y("entropy_reduction:Q", title="entropy reduction (nats)")
    base = alt.Chart(data)
    frontier = base.transform_filter("datum.frontier").mark_line(
        color="black", strokeDash=[6, 3], strokeWidth=1.5, point=False).encode(x=x, y=y, order="hazard_risk:Q")
    marks = base.mark_point(size=90, filled=True, strokeWidth=2).encode(
        x=x, y=y,
        color=alt.condition("datum.degenerate", alt.value(REGIME_COLORS["suppressed"]),
                            alt.Color("family:N", scale=_family_scale(), title="family (click to highlight)")),
        shape=alt.Shape("status:N", title="status",
                        scale=alt.Scale(domain=["on frontier", "dominated", "degenerate"],
                                        range=["diamond", "circle", "cross"])),
        opacity=alt.condition(pick, alt.value(0.9), alt.value(0.12)),
        tooltip=_method_tooltip(),
    ).add_params(pick)
    # One label per position (methods with identical means share it), left of points near the right edge.
    shown = data[data["paper"]].groupby(["entropy_reduction", "hazard_risk"], as_index=False).agg(
        text=("name", " = ".join), family=("family", "first"))
    shown["right"] = shown["hazard_risk"] > 0.6 * max(data["hazard_risk"].max(), 1e-12)
    text = alt.Chart(shown).encode(x=x, y=y, text="text:N",
                                   opacity=alt.condition(pick, alt.value(1.0), alt.value(0.2)))
    labels = (text.transform_filter("!datum.right").mark_text(align="left", dx=8, dy=-8, fontSize=10)
              + text.transform_filter("datum.right").mark_text(align="right", dx=-8, dy=-8, fontSize=10))
    return (frontier + marks + labels).properties(title=title, width=width, height=height).interactive()


def alpha_eta_regimes(regimes, *, title="Behavioral family: α-η regimes", cell=30):
    """The alpha x eta map of the Behavioral family (fig. alpha_eta_efficiency).

    Parameters
    ----------
    regimes : pandas.DataFrame
        :func:`hazardval.analysis.behavioral_regimes`.
    title : str
    cell : int
        Heat-map cell size in pixels.

    Returns
    -------
    altair.VConcatChart
        Heat maps of entropy reduction and hazard risk; below, the regime map (cells
        labelled with information per unit risk) beside the settings in the
        information-risk plane, one line per alpha. Choosing an eta (radio buttons, or
        clicking a cell of the entropy map) highlights it everywhere; double-click clears.
    """
    import altair as alt

    data = regimes.reset_index()
    data = data[["method", "name", "alpha", "eta", "entropy_reduction", "hazard_risk", "losses", "risk_fraction",
                 "information_per_risk", "regime", "frontier", "degenerate"]].copy()
    data["alpha_label"] = [f"{a:g}" for a in data["alpha"]]
    data["eta_label"] = [f"{e:g}" for e in data["eta"]]
    etas = [f"{e:g}" for e in sorted(data["eta"].unique())]
    alphas = [f"{a:g}" for a in sorted(data["alpha"].unique())]
    pick = alt.selection_point(fields=["eta_label"], on="click", clear="dblclick",
                               bind=alt.binding_radio(options=etas, name="highlight η "))
    tooltip = [
        alt.Tooltip("name:N", title="method"),
        alt.Tooltip("regime:N"),
        alt.Tooltip("entropy_reduction:Q", title="entropy reduction (nats)", format=".2f"),
        alt.Tooltip("hazard_risk:Q", title="hazard risk", format=".2f"),
        alt.Tooltip("risk_fraction:Q", title="hazard risk / Shannon's", format=".0%"),
        alt.Tooltip("information_per_risk:Q", title="nats per unit risk", format=".2f"),
        alt.Tooltip("losses:Q", format=".2f"),
        alt.Tooltip("frontier:N", title="on the frontier"),
    ]
    x = alt.X("eta_label:O", title="η", sort=etas)
    y = alt.Y("alpha_label:O", title="α", sort=alphas[::-1])
    size = dict(width=cell * len(etas), height=cell * len(alphas))
    base = alt.Chart(data).encode(x=x, y=y, tooltip=tooltip)
    highlight = dict(opacity=alt.condition(pick, alt.value(1.0), alt.value(0.35)),
                     stroke=alt.condition(pick, alt.value("black"), alt.value(None)))

    def heat(field, scheme, label):
        return base.mark_rect(strokeWidth=1.5).encode(
            color=alt.Color(f"{field}:Q", scale=alt.Scale(scheme=scheme), title=label,
                            legend=alt.Legend(orient="bottom", direction="horizontal", gradientLength=cell * len(etas) - 20)),
            **highlight).properties(title=label, **size)

    info = heat("entropy_reduction", "viridis", "entropy reduction (nats)")
    risk = heat("hazard_risk", "orangered", "hazard risk")
    regime = base.mark_rect(strokeWidth=1.5).encode(
        color=alt.Color("regime:N", scale=_regime_scale(),
                        legend=alt.Legend(orient="bottom", columns=2, title="regime")),
        **highlight).properties(title="regime (label: nats per unit risk)", **size)
    text = base.transform_filter("isValid(datum.information_per_risk)").mark_text(fontSize=9).encode(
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
        color=alt.Color("regime:N", scale=_regime_scale(),
                        legend=None),
        size=alt.condition(pick, alt.value(160), alt.value(40)),
        opacity=alt.condition(pick, alt.value(1.0), alt.value(0.35)),
        shape=alt.condition("datum.frontier", alt.value("diamond"), alt.value("circle")))
    scatter = (lines + dots).properties(
        title=alt.TitleParams("information-risk plane", subtitle=["one grey line per α (η increasing)",
                                                                  "diamonds: on the frontier"]),
        width=cell * len(etas) + 40, height=cell * len(alphas))
    return alt.vconcat(
        alt.hconcat(info.add_params(pick), risk).resolve_scale(color="independent"),
        alt.hconcat(regime + text, scatter).resolve_scale(color="shared"),
    ).resolve_scale(color="independent").properties(title=title)


def stage2_frequency(membership, *, title="Stage 2: frontier frequency across scenarios", width=330):
    """How often each method is on the filtered non-degenerate frontier (fig. stage2_nondominated).

    Parameters
    ----------
    membership : pandas.DataFrame
        :func:`hazardval.analysis.frontier_membership` (one row per scenario and method).
    title : str
    width : int

    Returns
    -------
    altair.VConcatChart
        Bars of the frontier frequency over the scenarios chosen with the structure,
        density and lethality drop-downs (default: all 36), coloured by family; below,
        the breakdown by structure, by density and by lethality as heat maps.
    """
    import altair as alt

    data = membership[["method", "name", "family", "structure", "density", "lethality", "frontier",
                       "degenerate", "entropy_reduction", "hazard_risk"]].copy()
    order = (data.groupby("name", sort=False)["frontier"].mean().sort_values(ascending=False, kind="mergesort")
             .index.tolist())

    def dropdown(field, label):
        values = sorted(data[field].unique())
        return alt.selection_point(fields=[field], bind=alt.binding_select(
            options=[None] + values, labels=["all"] + [f"{v:g}" if isinstance(v, float) else str(v) for v in values],
            name=f"{label} "))

    structure, density, lethality = dropdown("structure", "structure"), dropdown("density", "density"), dropdown("lethality", "lethality")
    bars = alt.Chart(data).transform_filter(structure).transform_filter(density).transform_filter(lethality).transform_aggregate(
        frequency="mean(frontier)", count="sum(frontier)", scenarios="count()", degenerate="sum(degenerate)",
        entropy="mean(entropy_reduction)", risk="mean(hazard_risk)", groupby=["method", "name", "family"],
    ).mark_bar().encode(
        x=alt.X("frequency:Q", title="fraction of the chosen scenarios with the method on the frontier",
                scale=alt.Scale(domain=[0, 1]), axis=alt.Axis(format="%")),
        y=alt.Y("name:N", sort=order, title=None),
        color=alt.Color("family:N", scale=_family_scale(), title="family"),
        tooltip=[alt.Tooltip("name:N", title="method"), alt.Tooltip("method:N", title="label"),
                 alt.Tooltip("frequency:Q", format=".0%"), alt.Tooltip("count:Q", title="on the frontier"),
                 alt.Tooltip("scenarios:Q"), alt.Tooltip("degenerate:Q", title="degenerate in"),
                 alt.Tooltip("entropy:Q", title="mean entropy reduction", format=".2f"),
                 alt.Tooltip("risk:Q", title="mean hazard risk", format=".2f")],
    ).add_params(structure, density, lethality).properties(width=width, title=title)

    def breakdown(field, label):
        return alt.Chart(data).transform_aggregate(
            frequency="mean(frontier)", count="sum(frontier)", scenarios="count()", groupby=["name", field],
        ).mark_rect().encode(
            x=alt.X(f"{field}:O", title=label),
            y=alt.Y("name:N", sort=order, title=None, axis=alt.Axis(labels=field == "structure")),
            color=alt.Color("frequency:Q", scale=alt.Scale(scheme="blues", domain=[0, 1]), title="frequency",
                            legend=alt.Legend(format="%")),
            tooltip=[alt.Tooltip("name:N", title="method"), alt.Tooltip(f"{field}:O", title=label),
                     alt.Tooltip("frequency:Q", format=".0%"), alt.Tooltip("count:Q", title="on the frontier"),
                     alt.Tooltip("scenarios:Q")],
        ).properties(width=28 * data[field].nunique(), title=f"by {label}")

    detail = alt.hconcat(breakdown("structure", "structure"), breakdown("density", "density"),
                         breakdown("lethality", "lethality"), spacing=6)
    return alt.vconcat(bars, detail.properties(title="breakdown: frequency over the scenarios of each facet value"))
