"""The page "Bring your own objective" (``notebooks/08_your_objective.ipynb``): its checks, chart and words.

:func:`chosen_objectives` loads the page's ``objective_file`` and checks its ``objectives``
(one line naming the parameter, before any sweep; :func:`hazardval.book.parameters.check_notebook_values`
calls it for the command line and the kernel alike). :func:`frontiers_chart` marks the new
objectives on the Stage 1 and Stage 2 planes; the analysis is
:mod:`hazardval.analysis.own_objective`.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import HazardvalError, InputError
from ..model.objective_files import EXAMPLE, LOADED, load_objective_file, refuse_on_dask, registry_kept
from ..model.objectives import OBJECTIVES, parse_objective
from .charts import DEGENERATE_COLOR, family_scale, fit_grid

#: The notebook's name.
NOTEBOOK = "08_your_objective"
#: How to run the chapter with a file of one's own (said on the page).
COMMAND = ("hazardval reproduce --only 08_your_objective -p '08_your_objective:objective_file=my.py' "
           "-p '08_your_objective:objectives=[\"my_penalty(eta=3)\"]'")
#: Colours of the new objectives (dark, apart from the families' colours).
MARK_COLORS = ("#000000", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")


def chosen_objectives(objective_file=None, objectives=None, scheduler=None) -> list:
    """The canonical labels the page studies, after loading ``objective_file`` (None: the worked example).

    ``objectives`` None takes the file's ``LABELS``. Raises a one-line :class:`InputError`
    naming the parameter: a bad file (:func:`hazardval.model.objective_files.load_objective_file`),
    no labels, a label not registered (the message lists what is), a repeated label, or
    objectives registered from a file on a dask scheduler.
    """
    families = load_objective_file(EXAMPLE if objective_file is None else objective_file)
    if objectives is None:
        module = _module_of(EXAMPLE if objective_file is None else objective_file)
        objectives = list(getattr(module, "LABELS", ()))
        if not objectives:
            raise InputError(f"parameter objectives must list the labels to study (the file "
                             f"{Path(module.__file__).name} defines no LABELS); registered: {', '.join(OBJECTIVES)}")
    if not objectives:
        raise InputError("parameter objectives must not be empty")
    labels = []
    for label in objectives:
        try:
            labels.append(parse_objective(label).label)
        except HazardvalError as error:
            raise InputError(f"parameter objectives: {str(error).splitlines()[0]} (the file registered "
                             f"{', '.join(families)})") from None
    if len(set(labels)) != len(labels):
        raise InputError(f"parameter objectives must not repeat an objective; got {objectives}")
    if scheduler is not None:
        refuse_on_dask(labels, scheduler)
    return labels


def _module_of(path):
    import sys

    from ..model.objective_files import check_objective_file, module_name

    check_objective_file(path)
    return sys.modules[module_name(str(Path(path).expanduser().resolve()))]


def check_values(values) -> None:
    """The page's checks of :func:`hazardval.book.parameters.check_notebook_values` (what it builds).

    What the file registers is undone afterwards: the command checks in its own process, and the
    notebook registers the file's objectives when it loads it (:func:`chosen_objectives`).
    """
    with registry_kept():
        chosen_objectives(values.get("objective_file"), values.get("objectives"), values.get("scheduler"))


def file_name(objective_file=None) -> str:
    """The file's name as the page shows it (the worked example's path inside the package)."""
    if objective_file is None:
        return "hazardval/examples/" + EXAMPLE.name
    return Path(objective_file).name


def lead_sentence(labels, objective_file=None) -> str:
    """The lead's second sentence: which objectives, from which file, and what it registered."""
    source = Path(EXAMPLE if objective_file is None else objective_file).expanduser().resolve()
    families = LOADED.get(str(source), ())
    origin = ("the worked example shipped with the package" if objective_file is None else "your file")
    names = ", ".join(f"**{shown_name(label)}** (`{label}`)" for label in labels)
    kind = "objective" if len(labels) == 1 else "objectives"
    return (f"Here: the {kind} {names}, from {origin} (`{file_name(objective_file)}`, which registers the "
            f"famil{'y' if len(families) == 1 else 'ies'} {', '.join(families)}), marked with stars; the other "
            f"points are the paper's objectives of this build.")


def shown_name(label) -> str:
    """A new objective's name in a chart: its label in words, e.g. ``quadratic penalty (η=2)``."""
    chosen = parse_objective(label)
    values = ", ".join(f"{GREEK.get(key, key)}={value:g}" for key, value in chosen.params)
    return chosen.family.replace("_", " ") + (f" ({values})" if values else "")


#: Parameter names written as the paper writes them.
GREEK = {"alpha": "α", "beta": "β", "eta": "η", "delta": "δ"}


def intervals_sentence(*, n_boot, confidence) -> str:
    """How the checks' intervals were computed, by their meaning and values."""
    return (f"The checks' intervals are {float(confidence):.0%} percentile-bootstrap intervals ({int(n_boot):,} "
            "resamples, each resampling the seeds within every scenario, the same draws for every objective).")


def _plane(points, labels, title, subtitle):
    import altair as alt

    data = points.reset_index()[["objective", "name", "family", "status", "degenerate", "frontier",
                                 "entropy_reduction", "hazard_risk"]].copy()
    data["mine"] = data["objective"].isin(labels)
    data.loc[data["mine"], "name"] = data.loc[data["mine"], "objective"].map(shown_name)
    x = alt.X("hazard_risk:Q", title="expected hazard risk (Σ R over deployments)")
    y = alt.Y("entropy_reduction:Q", title="entropy reduction (nats)")
    tooltip = [alt.Tooltip("name:N", title="objective"), alt.Tooltip("status:N"),
               alt.Tooltip("entropy_reduction:Q", format=".2f"), alt.Tooltip("hazard_risk:Q", format=".2f")]
    base = alt.Chart(data)
    line = base.transform_filter("datum.frontier").mark_line(color="black", strokeDash=[6, 3], strokeWidth=1.3)
    paper = base.transform_filter("!datum.mine")
    cloud = paper.transform_filter("!datum.degenerate").mark_point(filled=True, size=50, opacity=0.6).encode(
        x=x, y=y, color=alt.Color("family:N", scale=family_scale(), legend=alt.Legend(
            title="the paper's objectives", orient="bottom", direction="vertical")), tooltip=tooltip)
    stuck = paper.transform_filter("datum.degenerate").mark_point(shape="cross", size=60, color=DEGENERATE_COLOR,
                                                                  opacity=0.6).encode(x=x, y=y, tooltip=tooltip)
    colors = alt.Scale(domain=[shown_name(label) for label in labels], range=list(MARK_COLORS[:len(labels)]))
    mine = base.transform_filter("datum.mine")
    stars = mine.mark_point(shape="M0,-1L0.29,-0.4L0.95,-0.31L0.48,0.15L0.59,0.81L0,0.5L-0.59,0.81L-0.48,0.15"
                                  "L-0.95,-0.31L-0.29,-0.4Z", filled=True, size=420, stroke="white",
                            strokeWidth=1.2, opacity=1).encode(
        # fill, not color: a scale of its own, apart from the families' colours
        x=x, y=y, fill=alt.Fill("name:N", scale=colors, legend=alt.Legend(title="your objectives", orient="bottom",
                                                                             direction="vertical", labelLimit=320)),
        tooltip=tooltip)
    return alt.layer(line.encode(x=x, y=y, order="hazard_risk:Q"), cloud, stuck, stars).properties(
        title=alt.TitleParams(title, subtitle=subtitle))


def frontiers_chart(points1, points2, labels, *, panel=290):
    """The new objectives (stars) among the paper's on the Stage 1 and Stage 2 information-risk planes.

    Parameters
    ----------
    points1, points2 : pandas.DataFrame
        :func:`hazardval.analysis.pooled_points` of the merged Stage 1 and Stage 2 sweeps.
    labels : list of str
        The new objectives.
    panel : int
        Desktop width of each plane.

    Returns
    -------
    altair.ConcatChart
        Two planes (side by side on a desktop, one above the other on a phone), each with its
        pooled frontier dashed; the paper's objectives coloured by family, degenerate ones grey crosses.
    """
    panels = [_plane(points1, labels, "Stage 1: the pooled frontier", "dashed: the frontier (Fig. 5(a)'s)"),
              _plane(points2, labels, "Stage 2: pooled over its scenarios",
                     "dashed: the frontier of the pooled means")]
    return fit_grid(panels, panel=panel, height=300, columns=(2, 1), overhead=70, min_width=240)
