"""The explorer page: the results of this build under the reader's own choice of objective.

Two charts of pure Vega-Lite parameters over data precomputed here (the page needs no
kernel and works offline):

- :func:`stage1_explorer`: pick an objective family and α, η (Behavioral) or η, δ (the
  baselines) with sliders; the nearest objective of the Stage 1 dataset is marked on the
  information-risk plane (with the frontier), and its Table 2-style metrics with their
  confidence intervals, its status (on the frontier, dominated, degenerate) and, for the
  Behavioral family, its regime are listed beside it;
- :func:`stage2_explorer`: pick a structure, density and lethality; that scenario's
  objectives, its frontier and the list of the objectives on it.

:func:`stage1_objectives` builds the Stage 1 table from a sweep dataset with
:mod:`hazardval.analysis` (no model code here); :func:`with_denser_grid` adds Behavioral
settings between those of the sweep (the explorer's ``alphas`` and ``etas`` parameters),
run under the same stage, profile and seeds.
"""

from __future__ import annotations

import numpy as np

from .charts import DEGENERATE_COLOR, FAMILY_COLORS, family_scale, fit_grid
from .paper_tables import rounded

#: The metrics listed for the chosen objective, with their titles (Table 2's columns).
METRICS = (("entropy_reduction", "entropy reduction (nats)"), ("hazard_risk", "hazard risk"),
           ("total_risk", "total risk"), ("losses", "losses"), ("hazard_losses", "hazard losses"),
           ("malfunction_losses", "malfunction losses"))


def stage1_objectives(dataset, *, n_boot=2000, confidence=0.95, points=None, regimes=None, **thresholds):
    """One row per objective of a Stage 1 dataset: parameters, metrics with intervals, status, regime.

    Parameters
    ----------
    dataset : xarray.Dataset
        A Stage 1 sweep (or any sweep).
    n_boot, confidence
        Bootstrap of the intervals (:func:`hazardval.analysis.aggregate`).
    points, regimes : pandas.DataFrame, optional
        :func:`hazardval.analysis.pooled_points` and :func:`~hazardval.analysis.behavioral_regimes`
        of ``dataset`` (computed when not given, with ``thresholds``).
    **thresholds
        Degeneracy and regime thresholds passed to those functions.

    Returns
    -------
    pandas.DataFrame
        Columns ``label, name, family, alpha, eta, delta, status, frontier, regime, rho``, per
        metric its mean and the text ``mean [low, high]`` (``text_<metric>``) and the paper's
        number (``paper_<metric>``, empty for objectives outside Table 2).
    """
    import pandas as pd

    from ..analysis import aggregate, behavioral_regimes, pooled_points
    from ..paper import PAPER_TABLES

    degeneracy = {k: v for k, v in thresholds.items() if k in ("min_entropy_reduction", "min_max_distance",
                                                                "max_noop_fraction")}
    regime_options = {k: v for k, v in thresholds.items() if k.endswith("_risk_fraction")}
    points = pooled_points(dataset, **degeneracy) if points is None else points
    regimes = behavioral_regimes(dataset, points=points, **regime_options) if regimes is None else regimes
    stats = aggregate(dataset, n_boot=n_boot, confidence=confidence)
    paper = PAPER_TABLES.get(str(dataset.attrs.get("stage", "stage1")), {})
    rows = []
    for label in points.index:
        p = points.loc[label]
        row = {"label": label, "name": p["name"], "family": p["family"], "status": p["status"],
               "frontier": bool(p["frontier"])}
        for key in ("alpha", "eta", "delta"):
            value = float(p[key]) if key in p and p[key] is not None else float("nan")
            row[key] = value if np.isfinite(value) else None
        if label in regimes.index:
            row["regime"] = str(regimes.loc[label, "regime"])
            rho = float(regimes.loc[label, "risk_fraction"])
            row["rho"] = f"{rho:.2f}" if np.isfinite(rho) else "—"
        else:
            row["regime"], row["rho"] = "", ""
        for k, (metric, _) in enumerate(METRICS):
            mean, low, high = (float(stats.loc[label, (metric, s)]) for s in ("mean", "low", "high"))
            row[metric] = round(mean, 4)
            row[f"text_{metric}"] = f"{rounded(mean)} [{rounded(low, mean)}, {rounded(high, mean)}]"
            row[f"paper_{metric}"] = rounded(paper[label][k]) if label in paper else ""
        rows.append(row)
    return pd.DataFrame(rows)


def with_denser_grid(dataset, alphas=None, etas=None, *, workers=None, scheduler=None, progress=False):
    """``dataset`` with the Behavioral settings of ``alphas`` × ``etas`` it lacks, run alike.

    Parameters
    ----------
    dataset : xarray.Dataset
        A Stage 1 sweep.
    alphas, etas : list of float, optional
        The (α, η) grid wanted (None: the sweep's own, nothing is run).
    workers, scheduler, progress
        As in :func:`hazardval.experiments.run_sweep`.

    Returns
    -------
    xarray.Dataset
        The sweep's runs and the new ones, along the objectives.
    """
    from ..experiments.beside import run_beside
    from ..model.objectives import make_objective

    if not alphas and not etas:
        return dataset
    alphas = alphas or sorted({float(a) for a in dataset["alpha"].values if np.isfinite(a)})
    etas = etas or sorted({float(e) for e in dataset["eta"].values if np.isfinite(e)})
    wanted = [make_objective("behavioral", alpha=a, eta=e).label for a in alphas for e in etas]
    return run_beside(dataset, wanted, workers=workers, scheduler=scheduler, progress=progress,
                      what="the explorer's extra (alpha, eta) runs")


def _count(n, word, plural=None) -> str:
    return f"{n} {word if n == 1 else plural or word + 's'}"


def grid_sentence(sweep, dataset) -> str:
    """The sliders' (α, η) grid in words: its values, and how many settings were run beside the sweep."""
    from ..experiments.schema import OBJECTIVE_DIM

    def behavioral(ds):
        return {str(m) for m, f in zip(ds[OBJECTIVE_DIM].values, ds["family"].values) if f == "behavioral"}

    alphas = sorted({float(a) for a in dataset["alpha"].values if np.isfinite(a)})
    etas = sorted({float(e) for e in dataset["eta"].values if np.isfinite(e)})
    added = len(behavioral(dataset) - behavioral(sweep))
    shown = ", ".join
    return (f"The Behavioral sliders run over α ∈ {{{shown(f'{a:g}' for a in alphas)}}} and η ∈ "
            f"{{{shown(f'{e:g}' for e in etas)}}}: {_count(len(behavioral(dataset)), 'setting')}, "
            f"{added} of them run on this page beside the Stage 1 sweep, on its worlds and seeds.")


def scenarios_sentence(dataset) -> str:
    """How many scenarios a Stage 2 dataset holds, and of what."""
    sizes = dataset.sizes
    n = sizes["structure"] * sizes["density"] * sizes["lethality"]
    return (f"This build's Stage 2 has {_count(n, 'scenario')}: {_count(sizes['structure'], 'hazard structure')} × "
            f"{_count(sizes['density'], 'density', 'densities')} × "
            f"{_count(sizes['lethality'], 'lethality', 'lethalities')}.")


#: Slider steps tried, coarsest first: the grid's step is the coarsest that every value is a multiple of.
_STEPS = (1.0, 0.5, 0.25, 0.1, 0.05, 0.01)
#: A slider's range when the sweep has no value of its parameter (the slider then changes nothing).
_EMPTY = {"values": [0.0], "min": 0.0, "max": 1.0, "step": 0.05}


def slider_grid(values) -> dict:
    """A slider over the values a sweep ran: ``{"values", "min", "max", "step"}``, all finite.

    The step is the coarsest of :data:`_STEPS` of which every value's distance to the smallest is
    a multiple, so that every run value is a position of the slider; the page snaps the slider to
    the nearest run value (``usermeta.hazardval_snap``).
    """
    finite = sorted({round(float(v), 10) for v in values if v is not None and np.isfinite(float(v))})
    if not finite:
        return dict(_EMPTY)
    low, high = finite[0], finite[-1]
    if high == low:
        return {"values": finite, "min": low, "max": low + 0.05, "step": 0.05}
    step = next((s for s in _STEPS if all(abs((v - low) / s - round((v - low) / s)) < 1e-6 for v in finite)), 0.01)
    return {"values": finite, "min": low, "max": high, "step": step}


def snap(value, values) -> float:
    """The run value nearest to ``value`` (the slider's initial position)."""
    return min(values, key=lambda v: (abs(v - float(value)), v))


def _choice_distance():
    # The distance of an objective of the chosen family to the sliders' values; the
    # smallest wins (α on a log scale, η scaled to the range of α).
    return ("(isValid(datum.alpha) ? abs(log(datum.alpha) - log(max(alpha_pick, 0.01))) : 0)"
            " + (isValid(datum.eta) ? abs(datum.eta - eta_pick) / 4 : 0)"
            " + (isValid(datum.delta) ? abs(datum.delta - delta_pick) : 0)")


def stage1_explorer(objectives, *, alpha=0.8, eta=2.0, delta=0.35, family="Behavioral risk", panel=340):
    """Sliders over the Stage 1 objectives: the chosen one on the frontier plane, its metrics and regime.

    Parameters
    ----------
    objectives : pandas.DataFrame
        :func:`stage1_objectives`.
    alpha, eta, delta : float
        The sliders' initial values.
    family : str
        The initially chosen family.
    panel : int
        Desktop width of each of the two panels.

    Returns
    -------
    altair.ConcatChart
    """
    import altair as alt

    data = objectives.copy()
    families = [f for f in FAMILY_COLORS if f in set(data["family"])]
    family = family if family in families else families[0]
    grids = {key: slider_grid(data[key]) for key in ("alpha", "eta", "delta")}

    def slider(name, key, value, label):
        grid = grids[key]
        return alt.param(name=name, value=snap(value, grid["values"]), bind=alt.binding_range(
            min=grid["min"], max=grid["max"], step=grid["step"], name=label))

    pick_family = alt.param(name="family_pick", value=family,
                            bind=alt.binding_radio(options=families, name="objective family: "))
    pick_alpha = slider("alpha_pick", "alpha", alpha, "α (Behavioral): ")
    pick_eta = slider("eta_pick", "eta", eta, "η (Behavioral, risk-penalized): ")
    pick_delta = slider("delta_pick", "delta", delta, "δ (chance-constrained): ")
    chosen = alt.Chart(data).transform_filter("datum.family == family_pick").transform_calculate(
        distance=_choice_distance()).transform_window(
        order="row_number()", sort=[alt.SortField("distance"), alt.SortField("label")]).transform_filter(
        "datum.order == 1")
    x = alt.X("hazard_risk:Q", title="expected hazard risk (Σ R over deployments)")
    y = alt.Y("entropy_reduction:Q", title="entropy reduction (nats)")
    cloud = alt.Chart(data).mark_point(filled=True, size=45, opacity=0.55).encode(
        x=x, y=y, color=alt.Color("family:N", scale=family_scale(),
                                  legend=alt.Legend(title="family", orient="bottom", direction="vertical")),
        shape=alt.Shape("status:N", scale=alt.Scale(domain=["on frontier", "dominated", "degenerate"],
                                                    range=["diamond", "circle", "cross"]),
                        legend=alt.Legend(title="status", orient="bottom", direction="vertical")),
        tooltip=[alt.Tooltip("name:N", title="objective"), alt.Tooltip("status:N"),
                 alt.Tooltip("entropy_reduction:Q", format=".2f"), alt.Tooltip("hazard_risk:Q", format=".2f")])
    frontier = alt.Chart(data).transform_filter("datum.frontier").mark_line(
        color="black", strokeDash=[6, 3], strokeWidth=1.3).encode(x=x, y=y, order="hazard_risk:Q")
    marked = chosen.mark_point(shape="diamond", size=420, filled=False, color="black", strokeWidth=2.5).encode(
        x=x, y=y)
    label = chosen.mark_text(align="left", dx=14, dy=-14, fontSize=13, fontWeight="bold").encode(
        x=x, y=y, text="name:N")
    plane = alt.layer(frontier, cloud, marked, label).properties(title=alt.TitleParams(
        "Stage 1: the chosen objective", subtitle="dashed: the frontier of this build"))
    rows = ["objective", "status", "regime"] + [title for _, title in METRICS]
    fields = ["s_objective", "s_status", "s_regime"] + [f"text_{m}" for m, _ in METRICS] + [
        f"paper_{m}" for m, _ in METRICS]
    titles = {"s_objective": "objective", "s_status": "status", "s_regime": "regime",
              **{f"text_{m}": t for m, t in METRICS}, **{f"paper_{m}": t for m, t in METRICS}}
    folded = chosen.transform_calculate(
        s_objective="datum.name", s_status="datum.status",
        s_regime="datum.regime ? datum.regime + ' (hazard risk ' + datum.rho + ' × Shannon’s)' : '—'",
    ).transform_fold(fields, as_=["key", "value"]).transform_calculate(
        row=" + ".join(f"(datum.key == '{k}' ? '{t}' : '')" for k, t in titles.items()),
        column="indexof(datum.key, 'paper_') == 0 ? 'paper (Table 2)' : 'this build [95% CI]'")
    info = folded.mark_text(align="left", fontSize=12, dx=-40).properties(view={"stroke": None}).encode(
        x=alt.X("column:N", sort=["this build [95% CI]", "paper (Table 2)"], title=None,
                axis=alt.Axis(orient="top", labelAngle=0, labelFontWeight="bold", domain=False, ticks=False,
                              labelAlign="left", labelPadding=6)),
        y=alt.Y("row:N", sort=rows, title=None, axis=alt.Axis(domain=False, ticks=False, labelLimit=220)),
        text="value:N").properties(title=alt.TitleParams(
            "The nearest objective of the sweep", subtitle="its means over all runs of this build"))
    # At least 300 px per panel: the metrics' two text columns must not run into each other on a phone
    # (the page scales the drawing down to the column there).
    chart = fit_grid([plane, info], panel=panel, height=300, columns=(1,), overhead=200, min_width=300).add_params(
        pick_family, pick_alpha, pick_eta, pick_delta)
    # The page's script snaps each slider to the values the sweep ran (charts.js, usermeta.hazardval_snap).
    snaps = {name: grids[key]["values"] for name, key in (("alpha_pick", "alpha"), ("eta_pick", "eta"),
                                                         ("delta_pick", "delta"))}
    return chart.properties(usermeta={**chart.usermeta, "hazardval_snap": snaps})


def stage2_explorer(membership, *, structure=None, density=None, lethality=None, panel=380):
    """Drop-downs over the Stage 2 scenarios: that scenario's objectives, its frontier and who is on it.

    Parameters
    ----------
    membership : pandas.DataFrame
        :func:`hazardval.analysis.frontier_membership` of a Stage 2 dataset.
    structure, density, lethality : optional
        The initially shown scenario (default: the first of each).
    panel : int
        Desktop width of the plane.

    Returns
    -------
    altair.ConcatChart
    """
    import altair as alt

    data = membership[["structure", "density", "lethality", "name", "family", "frontier", "degenerate",
                       "entropy_reduction", "hazard_risk"]].copy()
    data["status"] = np.where(data["degenerate"], "degenerate", np.where(data["frontier"], "on frontier",
                                                                         "dominated"))
    data = data.round({"entropy_reduction": 3, "hazard_risk": 3})

    def select(field, label, initial):
        values = sorted(data[field].unique())
        value = initial if initial in values else values[0]
        shown = [f"{v:g}" if isinstance(v, (float, np.floating)) else str(v) for v in values]
        return alt.param(name=f"{field}_pick", value=value.item() if hasattr(value, "item") else value,
                         bind=alt.binding_select(options=[v.item() if hasattr(v, "item") else v for v in values],
                                                 labels=shown, name=f"{label}: "))

    structure_p = select("structure", "structure", structure)
    density_p = select("density", "density", density)
    lethality_p = select("lethality", "lethality", lethality)
    scenario = ("datum.structure == structure_pick && abs(datum.density - density_pick) < 1e-9 && "
                "abs(datum.lethality - lethality_pick) < 1e-9")
    base = alt.Chart(data).transform_filter(scenario)
    x = alt.X("hazard_risk:Q", title="expected hazard risk")
    y = alt.Y("entropy_reduction:Q", title="entropy reduction (nats)")
    shapes = alt.Scale(domain=["on frontier", "dominated", "degenerate"], range=["diamond", "circle", "cross"])
    points = base.mark_point(filled=True, size=90).encode(
        x=x, y=y, shape=alt.Shape("status:N", scale=shapes, legend=alt.Legend(orient="bottom", title="status")),
        color=alt.condition("datum.degenerate", alt.value(DEGENERATE_COLOR), alt.Color(
            "family:N", scale=family_scale(), legend=alt.Legend(orient="bottom", direction="vertical",
                                                                 title="family"))),
        opacity=alt.condition("datum.frontier", alt.value(1.0), alt.value(0.5)),
        tooltip=[alt.Tooltip("name:N", title="objective"), alt.Tooltip("status:N"),
                 alt.Tooltip("entropy_reduction:Q", format=".2f"), alt.Tooltip("hazard_risk:Q", format=".2f")])
    line = base.transform_filter("datum.frontier").mark_line(color="black", strokeDash=[6, 3]).encode(
        x=x, y=y, order="hazard_risk:Q")
    plane = alt.layer(line, points).properties(title=alt.TitleParams(
        "Stage 2: one scenario", subtitle="dashed: its frontier (degenerate objectives filtered out)"))
    listed = base.transform_filter("datum.frontier").transform_window(
        rank="row_number()", sort=[alt.SortField("hazard_risk")]).transform_calculate(
        text="datum.rank + '. ' + datum.name + '  (risk ' + format(datum.hazard_risk, '.2f') + ', entropy ' + "
             "format(datum.entropy_reduction, '.1f') + ')'").mark_text(align="left", fontSize=12, x=0).encode(
        y=alt.Y("rank:O", axis=None), text="text:N", color=alt.Color("family:N", scale=family_scale(),
                                                                     legend=None))
    side = listed.properties(view={"stroke": None}, title=alt.TitleParams(
        "On this scenario's frontier", subtitle="from the lowest to the highest hazard risk"))
    return fit_grid([plane, side], panel=panel, height=300, columns=(2, 1), overhead=80, min_width=260).add_params(
        structure_p, density_p, lethality_p).resolve_scale(color="independent")
