"""Sentences of the book that state a result, computed from the table they describe.

A page that says which path an objective picks, or how many planned cells a robot
observed, takes the sentence from here, so that a rerun on other settings cannot leave
text that contradicts its own figure or table. Each function returns MyST Markdown (a
:class:`hazardval.book.figures.BookOutput` via :func:`statement`).
"""

from __future__ import annotations

#: CSS class of a computed sentence in the HTML (the browser tests compare it with its table).
SENTENCE_CLASS = "hazardval-computed"


def statement(markdown: str):
    """A computed sentence as a notebook output (a paragraph marked :data:`SENTENCE_CLASS` in HTML)."""
    from .figures import BookOutput

    return BookOutput(f":::{{container}} {SENTENCE_CLASS}\n{markdown}\n:::\n", markdown)


def _listed(words) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    words = list(words)
    return ", ".join(words[:-1]) + " and " + words[-1] if len(words) > 1 else "".join(words)


def _name(label):
    from ..paper import display_name

    return display_name(label)


def decision_sentence(top) -> str:
    """Which path each objective picks at one decision, against Shannon's.

    Parameters
    ----------
    top : pandas.DataFrame
        :func:`hazardval.analysis.theory.top_paths` (columns ``objective``, ``rank``, ``path``,
        ``information``, ``shannon_information``, ``failure_risk``); its rank-1 rows are the choices.

    Returns
    -------
    str
        E.g. "Shannon picks path 400 (Iₛ = 2.15 nats, R = 0.88). Risk-pen. Shannon (η=2) picks the same
        path. ... 1 of the 3 other objectives picks a path of lower risk R than Shannon's."
    """
    chosen = top[top["rank"] == 1].drop_duplicates("objective")
    rows = list(chosen.itertuples(index=False))
    if not rows:
        return ""
    reference = next((r for r in rows if str(r.objective).startswith("shannon")), rows[0])
    parts = [f"{_name(reference.objective)} picks path {reference.path} ($I_{{\\mathrm{{S}}}}$ = "
             f"{reference.shannon_information:.2f} nats, $R$ = {reference.failure_risk:.2f})."]
    safer = 0
    others = [r for r in rows if r is not reference]
    for r in others:
        if r.path == reference.path:
            parts.append(f"{_name(r.objective)} picks the same path.")
            continue
        lower = r.failure_risk < reference.failure_risk
        safer += lower
        parts.append(f"{_name(r.objective)} picks path {r.path} ($I_{{\\mathrm{{S}}}}$ = "
                     f"{r.shannon_information:.2f}, $R$ = {r.failure_risk:.2f}).")
    noun = "objective picks" if safer == 1 else "objectives pick"
    parts.append(f"At this decision {safer} of the {len(others)} other {noun} a path of lower risk than "
                 f"{_name(reference.objective)}'s.")
    return " ".join(parts)


def case_study_sentence(dataset) -> str:
    """What happened to each plan of the case study, from its dataset (k/n observations and the outcome).

    Parameters
    ----------
    dataset : xarray.Dataset
        :meth:`hazardval.analysis.casestudy.CaseStudy.to_dataset`.

    Returns
    -------
    str
        E.g. "Shannon observed 1/8 planned cells (lost to a hazard); Beh. risk (α=0.8, η=2) observed 8/8."
    """
    dim = "objective" if "objective" in dataset.dims else dataset["planned_risk"].dims[0]
    parts = []
    for label in dataset[dim].values:
        d = dataset.sel({dim: label})
        cause = str(d["failure_cause"].values)
        outcome = "" if cause == "none" else f" (lost: {cause})"
        parts.append(f"{_name(str(label))} observed {int(d['observed'])}/{int(d['planned_observations'])} "
                     f"planned cells{outcome}")
    return "In this build " + "; ".join(parts) + "."


# --- settings in words, read from what a page ran ---------------------------------------------

#: The words of the Scenario settings a reader meets, in the order they are stated.
SETTING_WORDS = {
    "grid_size": "grid", "structure": "hazard structure", "density": "hazard density", "lethality": "lethality",
    "p_tp": "sensor true-positive rate", "p_fp": "sensor false-positive rate",
    "malfunction": "malfunction probability per step", "horizon": "planning horizon H",
    "deployments": "deployments per run", "connectivity": "moves", "prior": "prior hazard belief",
}


def _setting_value(key, value) -> str:
    if key == "grid_size":
        return f"{int(value)}×{int(value)}"
    if key == "connectivity":
        return f"{int(value)}-connected"
    if isinstance(value, bool) or value is None:
        return str(value).lower()
    if isinstance(value, (int, float)):
        value = float(value)
        return f"{value:g}" if value == int(value) and key in ("horizon", "deployments") else (
            f"{value:.2f}" if key in ("density", "lethality", "p_tp", "p_fp", "malfunction", "prior") else f"{value:g}")
    return str(value)


def _words(key) -> str:
    return SETTING_WORDS.get(key, key.replace("_", " "))


def scenario_sentence(parameters, *, defaults=None) -> str:
    """The world and run of a page in words, and how they depart from our defaults.

    Parameters
    ----------
    parameters : dict or hazardval.Scenario
        The scenario's parameters (:meth:`hazardval.Scenario.parameters`) as the page used them.
    defaults : dict, optional
        The parameters to compare with (default: ``hazardval.Scenario()``'s, our defaults).

    Returns
    -------
    str
        E.g. "A 15×15 grid with clustered hazards at density 0.10 and lethality 0.70, sensor rates
        0.90 (true positive) and 0.05 (false positive), malfunction probability 0.05 per step,
        planning horizon H = 5, 40 deployments per run: our defaults."
    """
    from ..model.scenario import Scenario

    if hasattr(parameters, "parameters"):
        parameters = parameters.parameters()
    defaults = Scenario().parameters() if defaults is None else defaults
    p = parameters
    text = (f"A {_setting_value('grid_size', p['grid_size'])} grid with {p['structure']} hazards at density "
            f"{float(p['density']):.2f} and lethality {_lethality(p['lethality'])}, sensor rates {float(p['p_tp']):.2f} "
            f"(true positive) and {float(p['p_fp']):.2f} (false positive), malfunction probability "
            f"{float(p['malfunction']):.2f} per step, planning horizon $H = {int(p['horizon'])}$, "
            f"{int(p['deployments'])} deployments per run")
    changed = [k for k in p if k in defaults and p[k] != defaults[k]]
    if not changed:
        return text + ": our defaults."
    listed = "; ".join(f"{_words(k)}: {_shown_value(k, p[k])} (our default: {_shown_value(k, defaults[k])})"
                       for k in changed)
    return text + f". It departs from our defaults in: {listed}."


def _lethality(value) -> str:
    if isinstance(value, (list, tuple)):
        return "varying by cell"
    return f"{float(value):.2f}"


def _shown_value(key, value) -> str:
    if isinstance(value, (list, tuple)):
        return "a map" if value and isinstance(value[0], (list, tuple)) else ", ".join(map(str, value))
    return _setting_value(key, value)


def _set(values) -> str:
    return "\\{" + ", ".join(f"{v:g}" for v in values) + "\\}"


def objectives_phrase(labels) -> str:
    """The objectives of a sweep in the paper's words, e.g. "Shannon, the risk-augmented Behavioral
    family for α ∈ {…} and η ∈ {…} (η = 0: pure Behavioral IG), risk-penalized Shannon for η ∈ {…}
    and chance-constrained Shannon for δ ∈ {…}"."""
    from ..model.objectives import parse_objective
    from ..paper import display_name

    parsed = [parse_objective(str(label)) for label in labels]
    parts = []
    if any(m.family == "shannon" for m in parsed):
        parts.append("Shannon")
    behavioral = [(m.get("alpha"), m.get("eta")) for m in parsed if m.family == "behavioral"]
    if behavioral:
        alphas, etas = sorted({a for a, _ in behavioral}), sorted({e for _, e in behavioral})
        if len(set(behavioral)) == len(alphas) * len(etas) and len(behavioral) > 1:
            ig = " ($\\eta = 0$: pure Behavioral IG)" if 0 in etas else ""
            parts.append(f"the risk-augmented Behavioral family for $\\alpha \\in {_set(alphas)}$ and "
                         f"$\\eta \\in {_set(etas)}${ig}")
        else:
            risk = sorted(set(b for b in behavioral if b[1] != 0))
            ig = sorted(set(a for a, e in behavioral if e == 0))
            if risk:
                ra, re_ = sorted({a for a, _ in risk}), sorted({e for _, e in risk})
                if len(risk) == len(ra) * len(re_):
                    parts.append(f"the risk-augmented Behavioral family for $\\alpha \\in {_set(ra)}$ × "
                                 f"$\\eta \\in {_set(re_)}$")
                else:
                    parts.append("the risk-augmented Behavioral objectives " +
                                 ", ".join(display_name(m.label) for m in parsed if m.family == "behavioral"
                                           and m.get("eta") != 0))
            if ig:
                parts.append(f"pure Behavioral IG for $\\alpha \\in {_set(ig)}$")
    for family, words, key in (("risk_penalized", "risk-penalized Shannon", "eta"),
                               ("chance_constrained", "chance-constrained Shannon", "delta")):
        values = sorted({m.get(key) for m in parsed if m.family == family})
        if values:
            symbol = "\\eta" if key == "eta" else "\\delta"
            parts.append(f"{words} for ${symbol} \\in {_set(values)}$")
    known = {"shannon", "behavioral", "risk_penalized", "chance_constrained"}
    others = [display_name(m.label) for m in parsed if m.family not in known]
    if others:
        parts.append(", ".join(others))
    return _listed(parts) or "no objective"


def _values_phrase(values, digits=2) -> str:
    return _listed(f"{float(v):.{digits}f}" for v in values)


def sweep_sentence(dataset) -> str:
    """What a Stage 1 or Stage 2 dataset holds, in words, read from the dataset itself.

    Returns
    -------
    str
        E.g. "This build ran 816 runs: the clustered and frontier hazard structures at density 0.10
        and lethality 0.70 on a 15×15 grid, 68 objectives (...), 6 seeds per scenario and 40
        deployments of horizon H = 5 per run."
    """
    import json

    from ..analysis import dataset_summary
    from ..experiments.schema import OBJECTIVE_DIM

    params = json.loads(dataset.attrs["scenario_parameters"])
    size = dataset_summary({"d": dataset})["d"]
    structures = [str(s) for s in dataset["structure"].values]
    structure_words = f"the {_listed(structures)} hazard structure{'s' if len(structures) > 1 else ''}"
    densities, lethalities = dataset["density"].values, dataset["lethality"].values
    d_word = "density" if len(densities) == 1 else "densities"
    l_word = "lethality" if len(lethalities) == 1 else "lethalities"
    scenarios = int(size["scenarios"])
    crossed = f" ({scenarios} scenarios)" if scenarios > 1 else ""
    from ..experiments.stages import STAGES

    objectives = [str(o) for o in dataset[OBJECTIVE_DIM].values]
    paper = list(STAGES[dataset.attrs["stage"]].objectives) if dataset.attrs.get("stage") in STAGES else []
    if paper and set(paper) <= set(objectives):
        added = [o for o in objectives if o not in paper]
        what = f"the paper's {len(paper)} objectives ({objectives_phrase(paper)})"
        if added:
            what += f" plus {', '.join(_name(o) for o in added)}"
    else:
        what = f"{len(objectives)} objectives ({objectives_phrase(objectives)})"
    n = int(params["grid_size"])
    return (f"This build ran {int(size['runs']):,} runs: {structure_words} at {d_word} "
            f"{_values_phrase(densities)} and {l_word} {_values_phrase(lethalities)} on a {n}×{n} grid{crossed}; "
            f"{what}; {int(size['seeds'])} {'seed' if int(size['seeds']) == 1 else 'seeds'} per "
            f"scenario; {int(size['deployments per run'])} deployments of horizon $H = {int(params['horizon'])}$ "
            f"per run. Every objective meets the same worlds and the same random draws (common random numbers), "
            f"so the differences between objectives come from the objective alone.")


def departures_sentence(dataset) -> str:
    """How a stage dataset departs from the paper's design of its stage (Table 1), from the
    stage's objectives and from our defaults, in words.

    Returns
    -------
    str
        E.g. "It departs from the paper's Stage 1 in: seeds: 6 (the paper: 100); density: 0.20
        (the paper: 0.10)." or "These are the paper's Stage 1 settings."
    """
    from ..analysis.comparison import departures_from_paper
    from ..experiments.profiles import profile_setting
    from ..experiments.schema import OBJECTIVE_DIM
    from ..experiments.stages import STAGES
    from .provenance import sweep_settings

    name = dataset.attrs.get("stage")
    stage = {"stage1": "Stage 1", "stage2": "Stage 2"}.get(name, "stage")
    found = departures_from_paper(dataset, include_seeds=True)
    parts = []
    if found:
        listed = "; ".join(f"{d['setting']}: {d['ours']} (the paper: {d['paper']})" for d in found)
        parts.append(f"It departs from the paper's {stage} in: {listed}.")
    objectives = [str(o) for o in dataset[OBJECTIVE_DIM].values]
    if name in STAGES:
        ours, paper = set(objectives), list(STAGES[name].objectives)
        added = [o for o in objectives if o not in paper]
        dropped = [o for o in paper if o not in ours]
        if added:
            parts.append(f"It adds {', '.join(_name(o) for o in added)} to the paper's objectives.")
        if dropped:
            parts.append(f"It runs {len(paper) - len(dropped)} of the paper's {len(paper)} objectives.")
    stated = {d["key"] for d in found} | {"seeds", "structures", "densities", "lethalities", "objectives"}
    profiled = set(profile_setting(str(dataset.attrs.get("profile") or "defaults")))
    other = {k: v for k, v in sweep_settings(dataset).items() if k not in stated and k not in profiled}
    if other:
        from ..model.scenario import Scenario

        defaults = Scenario().parameters()
        listed = "; ".join(f"{_words(k)}: {_shown_value(k, v)} (our default: {_shown_value(k, defaults.get(k))})"
                           for k, v in other.items())
        parts.append(f"Beyond the settings the paper states, it departs from our defaults in: {listed}.")
    return " ".join(parts) if parts else f"These are the paper's {stage} settings."


def profile_sentence(dataset, *, parameter=None) -> str:
    """Which reading of the paper's unstated settings a sweep used (the profile its dataset
    records), in a reader's words; ``parameter``: the page's ``profile`` parameter."""
    from ..experiments.profiles import profile_statement

    return profile_statement(parameter, chosen=str(dataset.attrs.get("profile") or "") or None)


def degeneracy_sentence(*, min_entropy_reduction, min_max_distance, max_noop_fraction, on="its means over all runs"):
    """The test for a degenerate policy, by its meaning and its values (the page's thresholds)."""
    nats = "nat" if float(min_entropy_reduction) == 1 else "nats"
    cells = "cell" if float(min_max_distance) == 1 else "cells"
    return (f"An objective is *degenerate* when, on {on}, it reduces the entropy by less than "
            f"{float(min_entropy_reduction):g} {nats} (near-zero exploration), stays within "
            f"{float(min_max_distance):g} {cells} of the base at its farthest (near-base behaviour), or stays put in "
            f"more than {float(max_noop_fraction):.0%} of its deployments (frequent no-ops)")


def regime_sentence(*, aggressive_risk_fraction, conservative_risk_fraction) -> str:
    """The rule of the Behavioral regimes, by its meaning and its values."""
    return (f"The regime is **suppressed** if the setting is degenerate, else **aggressive** if its hazard risk is at "
            f"least {float(aggressive_risk_fraction):.0%} of Shannon's ($\\rho \\ge {float(aggressive_risk_fraction):g}$), "
            f"**conservative** if it is at most {float(conservative_risk_fraction):.0%} of Shannon's "
            f"($\\rho \\le {float(conservative_risk_fraction):g}$), and **intermediate** otherwise")


def frontier_sentence(points) -> str:
    """Who is on the pooled frontier and how many objectives are degenerate, from the points drawn.

    Parameters
    ----------
    points : pandas.DataFrame
        :func:`hazardval.analysis.pooled_points` (``name``, ``frontier``, ``degenerate``, ``hazard_risk``,
        ``entropy_reduction``).
    """
    front = points[points["frontier"]].sort_values("hazard_risk")
    degenerate = int(points["degenerate"].sum())
    if not len(front):
        return f"In this build no objective is on the frontier; {degenerate} of {len(points)} are degenerate."
    low, high = front.iloc[0], front.iloc[-1]
    many = "objective is" if len(front) == 1 else "objectives are"
    text = (f"In this build {len(front)} of the {len(points)} {many} on the frontier, from {low['name']} "
            f"(hazard risk {low['hazard_risk']:.1f}, entropy reduction {low['entropy_reduction']:.1f} nats)")
    if len(front) > 1:
        text += f" to {high['name']} (hazard risk {high['hazard_risk']:.1f}, {high['entropy_reduction']:.1f} nats)"
    verb = "is" if degenerate == 1 else "are"
    return text + f"; {degenerate} {verb} degenerate."


def structures_phrase(dataset) -> str:
    """The hazard structures of a sweep in words: "both structures", "the 4 structures" or "the clustered structure"."""
    structures = [str(s) for s in dataset["structure"].values]
    if len(structures) == 1:
        return f"the {structures[0]} structure"
    if len(structures) == 2:
        return f"both structures ({structures[0]} and {structures[1]})"
    return f"the {len(structures)} structures"


def frequency_sentence(frequency) -> str:
    """The most frequent frontier objectives of Stage 2, from the counts of Fig. 6.

    Parameters
    ----------
    frequency : pandas.DataFrame
        :func:`hazardval.analysis.frontier_frequency` (index: objective labels; ``count``,
        ``scenarios``, ``frequency``), sorted or not.
    """
    if not len(frequency):
        return ""
    ranked = frequency.sort_values(["frequency", "count"], ascending=False)
    scenarios = int(ranked["scenarios"].max())
    top = ranked[ranked["frequency"] == ranked["frequency"].iloc[0]]
    names = [_name(str(label)) for label in top.index]
    verb = "is" if len(names) == 1 else "are"
    text = (f"In this build {_listed(names)} {verb} on the frontier most often: in {int(top['count'].iloc[0])} of the "
            f"{scenarios} scenarios ({top['frequency'].iloc[0]:.0%})")
    rest = ranked.drop(top.index)
    if len(rest):
        nxt = rest.iloc[0]
        text += f"; next comes {_name(str(rest.index[0]))} ({int(nxt['count'])} of {scenarios})"
    shannon = [label for label in ranked.index if str(label) == "shannon"]
    if shannon and shannon[0] not in top.index:
        s = ranked.loc[shannon[0]]
        text += f"; Shannon is on it in {int(s['count'])} of {scenarios}"
    return text + "."


def decision_found_sentence(decision, *, objectives, paths, grid_size) -> str:
    """Which decision the theory page's search found, in words.

    Parameters
    ----------
    decision : dict
        :func:`hazardval.analysis.casestudy.find_concept_decision` (``seed``, ``deployment``, ``source``,
        ``start``, ``n_distinct``, ``searched``).
    objectives : list of str
        The objectives compared.
    paths : int
        The number of distinct candidate paths.
    grid_size : int
    """
    start = int(decision["start"])
    return (f"The search found deployment {decision['deployment']} of seed {decision['seed']} of the "
            f"{_name(str(decision['source']))} run: from cell {start} (row {start // grid_size}, column "
            f"{start % grid_size}), the {len(objectives)} objectives choose {decision['n_distinct']} different paths "
            f"among its {paths} distinct candidate paths ({decision['searched']} decisions searched).")


def case_found_sentence(case) -> str:
    """Which decision the case study's search found, in words (a :class:`~hazardval.analysis.casestudy.CaseStudy`)."""
    start = int(case.start)
    return (f"The search found deployment {case.deployment} of seed {case.seed} of the {_name(str(case.source))} run, "
            f"starting from cell {start}: {len(case.candidates)} qualifying decisions among {case.searched} searched.")
