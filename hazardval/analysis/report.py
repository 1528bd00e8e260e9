"""The report's text about the experiments: every setting (the paper's and ours), the datasets, and the
claims under our defaults and under the negative controls (:func:`claims_matrix`).

:data:`SETTINGS_TEMPLATE` is the prose of :func:`settings_table`, one ``(setting, paper,
ours)`` triple of :meth:`str.format` templates. The ``paper`` templates read
:data:`~hazardval.paper.PAPER_SETTINGS` (``{paper[...]}``) only. The ``ours``
templates read the :class:`~hazardval.Scenario` the datasets record (``{scenario.field}``,
its properties such as ``{scenario.effective_frontier_radius}``), the phrase of each of its
readings of what the paper leaves unstated (``{reading[name]}``, from
:data:`READING_PHRASES`), the model's constants (``{tie_tolerance}``, the action names),
the datasets' coordinates and the analysis parameters; nothing in them is derived again
or typed twice.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..experiments.schema import OBJECTIVE_DIM
from ..model.planner import TIE_TOLERANCE, action_names
from ..model.scenario import READINGS
from ..model.validation import check_int, check_real
from .frontier import (
    DEGENERACY_DEFAULTS,
    REGIME_DEFAULTS,
    degeneracy_thresholds,
    recorded_analysis,
    regime_fractions,
)
from ..paper import PAPER_SETTINGS
from .statistics import n_scenarios, recorded_parameters, recorded_scenario

#: The settings table's prose: ``(setting, paper template, ours template)`` per row (see the module docstring).
SETTINGS_TEMPLATE = (
    ("Grid and base",
     "{paper[grid_size]}×{paper[grid_size]} grid (Table 1); base not stated",
     "{scenario.grid_size}×{scenario.grid_size}, cells row-major c = r·n + col; base (start) cell "
     "({scenario.base[0]}, {scenario.base[1]}){centre}; {reading[protected]}"),
    ("Stage 1 design", "{paper_design[stage1]}", "{our_design[stage1]}"),
    ("Stage 2 design", "{paper_design[stage2]}", "{our_design[stage2]}"),
    ("Action set and horizon",
     "finite-horizon paths over an action set; actions and H not stated",
     "H = {scenario.horizon} actions from {{{actions}}}; {reading[self_avoiding]} "
     "({n_actions}^{scenario.horizon} sequences before the grid constraint)"),
    ("Hazard structures",
     "{paper_structures} (Stage 1) and {paper_extra_structures} more (Stage 2); none defined",
     "a weight map per structure, {reading[hazard_count][draw]}: clustered = "
     "{scenario.n_clusters} Gaussian blobs (centres uniform over cells, σ = {scenario.cluster_sigma:g} cells); "
     "frontier = Gaussian band in Manhattan distance from the base around radius "
     "{scenario.effective_frontier_radius:g} (σ = {scenario.frontier_width:g}); uniform = constant; gradient = "
     "distance^{scenario.gradient_power:g}; every admissible cell keeps a tiny positive weight "
     "{reading[hazard_count][floor]}"),
    ("Number of hazards", "density only",
     "{reading[hazard_count][count]}: {hazard_counts}"),
    ("Prior belief", "not stated", "b₀(c) = {prior} for every cell, {reading[prior_safe]}"),
    ("Sensor",
     "p_TP = {paper[p_tp]:.2f}, p_FP = {paper[p_fp]:.2f} (Table 1); observation model not stated",
     "p_TP = {scenario.p_tp:g}, p_FP = {scenario.p_fp:g}; one binary observation per unique cell a path enters; exact "
     "Bayes update of the per-cell Bernoulli marginal; cells independent"),
    ("Lethality",
     "{paper_lethalities[stage1]} (Stage 1), {paper_lethalities[stage2]} (Stage 2) (Table 1)",
     "{lethalities}; constant over the grid; a hazard strikes with probability l(c) {reading[hazard_strikes][when]}"),
    ("Malfunction",
     "rate {paper[malfunction]:.2f} (Table 1); at which steps not stated",
     "probability {scenario.malfunction:g} {reading[malfunction_per][when]}; a hazard and a malfunction at the same "
     "step are one loss counted under both causes"),
    ("Revisits and the start cell", "unique visited cells V(ζ)",
     "a cell entered several times in one path counts once {reading[hazard_strikes][once]}; "
     "{reading[start_in_path]}"),
    ("Failure", "execution stops, later cells are not observed, restart from the base",
     "{reading[failure_observed]}; the next deployment starts from the base with a new robot and the belief is kept; "
     "{reading[restart]}"),
    ("Random numbers", "not stated",
     "common random numbers: the world depends on (world parameters, seed); every execution draw (malfunction, "
     "hazard, observation streams) on (scenario, seed, deployment, step) only, from a counter-based generator, so "
     "every objective meets the same world and luck and results do not depend on worker count or order"),
    ("Planner", "finite-horizon dynamic-programming planner",
     "exact maximiser of J over the whole path set, computed on the distinct entered-cell sets (a cached template "
     "built by dynamic programming over partial paths) with pruning by J ≤ information and a tabulated risk penalty "
     "bound"),
    ("Ties", "not stated",
     "values within {tie_tolerance:g} of the maximum tie; the first path in lexicographic order of action sequences "
     "wins (action order {actions})"),
    ("Chance constraint infeasible", "not stated",
     "paths with {reading[chance_risk]} {reading[chance_comparison]} δ score −∞; {infeasible}: a no-op deployment "
     "(a chosen path that enters no cell, for any objective)"),
    ("Prelec β", "β = {paper[beta]:g}",
     "{betas}; at α = β = 1 the weighting is the identity exactly (special-cased), so Behavioral valuation with "
     "α = 1 reproduces the Shannon baselines bit for bit"),
    ("Degenerate policies", "near-zero entropy reduction, near-base behaviour, frequent no-ops; no thresholds",
     "mean entropy reduction < {degeneracy[min_entropy_reduction]:g} nats, or mean farthest distance < "
     "{degeneracy[min_max_distance]:g} cells, or more than {degeneracy[max_noop_fraction]:.0%} no-op deployments; "
     "means over seeds per scenario (Stage 2 frontier) or pooled over all runs (Stage 1 figure)"),
    ("Frontier", "filtered non-degenerate frontier",
     "non-degenerate objectives not Pareto-dominated in (entropy reduction ↑, hazard risk ↓); Stage 1 on means pooled "
     "over all runs (all structures), Stage 2 per scenario on means over seeds"),
    ("Regimes (fig. alpha_eta_efficiency)", "aggressive, intermediate, conservative, suppressed; no rules",
     "suppressed = degenerate; aggressive = hazard risk ≥ {regimes[aggressive_risk_fraction]:.0%} of Shannon's; "
     "conservative = ≤ {regimes[conservative_risk_fraction]:.0%}; intermediate = the rest"),
    ("Metrics", "entropy reduction (nats, summed, not normalised), expected hazard and total risk, losses",
     "entropy reduction = Σ_c H(b₀(c)) − H(b_final(c)); hazard risk = Σ over deployments of the chosen path's "
     "R_fail (at planning time); total risk = Σ 1 − (1 − R_fail)(1 − malfunction)^{reading[malfunction_per][power]}; "
     "losses (hazard, malfunction, "
     "both counted once); no-ops; max_distance = largest Manhattan distance from the base of a cell the robot "
     "occupied and survived (0 if it never left); observations collected"),
    ("Aggregates", "mean values; no intervals reported",
     "means over all runs (scenarios × seeds) with {confidence:.0%} stratified percentile-bootstrap intervals "
     "({n_boot} resamples; each resamples the seeds within every scenario, the same resamples for every objective and "
     "metric)"),
    ("Runs",
     "{paper[deployments]} deployments per run; {paper[stage1][seeds]} (Stage 1) and {paper[stage2][seeds]} "
     "(Stage 2) seeds (Table 1)",
     "{scenario.deployments} deployments per run; {seeds}"),
)


#: The prose of each reading of :data:`hazardval.model.scenario.READINGS`, per value: a phrase,
#: or a dict of the phrases of the rows that reading changes (``{reading[name][part]}``).
READING_PHRASES = {
    "protected": {"base_and_neighbours": "the base and its 4-neighbours never hold a hazard",
                  "base": "only the base never holds a hazard",
                  "none": "every cell, the base included, may hold a hazard"},
    "prior_safe": {"base": "b₀(base) = 0", "protected": "b₀ = 0 on the base and on every cell that never holds a hazard"},
    "self_avoiding": {False: "every sequence that stays on the grid is a candidate",
                      True: "every sequence that stays on the grid and never moves back into a cell it visited (its "
                            "start included) is a candidate"},
    "hazard_count": {
        "exact": {"draw": "hazards drawn without replacement from it (Efraimidis-Spirakis)",
                  "floor": "so the count is exact",
                  "count": "exactly round(density·n²) hazard cells with Python's round (half to even)"},
        "bernoulli": {"draw": "each admissible cell a hazard independently, with a probability proportional to its "
                              "weight (capped at 1, the rest rescaled)",
                      "floor": "so it can hold a hazard",
                      "count": "round(density·n²) hazard cells expected, with Python's round (half to even); the "
                               "count itself is random"}},
    "hazard_strikes": {
        "first_entry": {"when": "on the first entry of a cell in the current path",
                        "once": "(information, risk, observation, hazard draw)"},
        "every_visit": {"when": "at every step the robot is in the cell, stays included",
                        "once": "(information, risk, observation), but its hazard can strike at every step in it"}},
    "malfunction_per": {"step": {"when": "at every step of a path, stay steps included", "power": "H"},
                        "cell": {"when": "at the steps of a path that enter a new cell only",
                                 "power": "(entered cells)"}},
    "start_in_path": {False: "the path's start cell is excluded",
                      True: "the path's start cell is included (observed again, in the risk, and the robot can be "
                            "struck where it stands)"},
    "failure_observed": {False: "the cell where the robot fails yields no observation",
                         True: "the cell where the robot fails still yields its observation"},
    "restart": {"end": "after a completed path the next deployment starts where it ended",
                "base": "after a completed path the next deployment starts from the base too"},
    "chance_risk": {"hazard": "R_fail", "total": "total risk 1 − (1 − R_fail)(1 − malfunction)^H"},
    "chance_comparison": {"<=": ">", "<": "≥"},  # the infeasible side of the constraint
    "infeasible": {"stay": "the robot stays put for H steps (still facing malfunction)",
                   "skip": "the deployment is skipped (no step, no draw)"},
}

#: The readings the prose shows through the action set (``{actions}``) instead of a phrase.
READINGS_IN_ACTIONS = ("allow_stay",)


def _infeasible_text(scenario):
    """When no path satisfies the constraint: the default case states why it never happens."""
    defaults = {name: default for name, (default, _) in READINGS.items()}
    # The all-stay path enters no cell: R_fail = 0 passes "R_fail <= delta" whatever delta is.
    always_feasible = all(scenario.readings[name] == defaults[name]
                          for name in ("allow_stay", "start_in_path", "chance_risk", "chance_comparison"))
    if always_feasible:
        return "the all-stay path (R_fail = 0) is always feasible, so when nothing else is the robot stays put"
    return f"when no path is feasible {READING_PHRASES['infeasible'][scenario.infeasible]}"


def _values_text(values, digits=2):
    """Values joined by ``/``: with ``digits`` decimals, or in ``g`` format when ``digits`` is None."""
    return "/".join(f"{float(v):g}" if digits is None else f"{v:.{digits}f}" for v in values)


# Decimals of the paper's Table 1 lethalities, per stage (as the table prints them).
_PAPER_LETHALITY_DIGITS = {"stage1": 2, "stage2": 1}


def _paper_design(stage):
    p = PAPER_SETTINGS[stage]
    names = f" ({', '.join(p['structure_names'])})" if p["structure_names"] else ""
    return (f"{p['structures']} hazard structures{names}, density {_values_text(p['densities'])}, lethality "
            f"{_values_text(p['lethalities'], _PAPER_LETHALITY_DIGITS[stage])}, {p['seeds']} seeds (Table 1)")


def _our_design(dataset):
    if dataset is None:
        return "no dataset"
    structures = [str(v) for v in dataset["structure"].values]
    return (f"{len(structures)} hazard structures ({', '.join(structures)}), density "
            f"{_values_text(dataset['density'].values, None)}, lethality "
            f"{_values_text(dataset['lethality'].values, None)}, {dataset.sizes['seed']} seeds")


def _map_summary(value):
    """A scalar, or a per-cell map summarised (never printed cell by cell)."""
    grid = np.asarray(value, dtype=float)
    if grid.ndim == 0:
        return f"{float(grid):g}"
    return (f"a {'×'.join(map(str, grid.shape))} per-cell map (min {grid.min():.3g}, mean {grid.mean():.3g}, "
            f"max {grid.max():.3g})")


def _prior_text(prior, densities):
    """The prior: a number, a map's summary, or the hazard density of each scenario (``prior='density'``)."""
    if isinstance(prior, str):
        return f"the scenario's hazard density ({_values_text(densities, None)})"
    return _map_summary(prior)


def _behavioral_betas(datasets):
    betas = sorted({float(b) for _, ds in datasets for b, o in zip(ds["beta"].values, ds["family"].values)
                    if o == "behavioral"})
    return "β = " + ", ".join(f"{b:g}" for b in betas) if betas else "no Behavioral objective in the datasets"


def _template_values(dataset, datasets, options):
    """The values :data:`SETTINGS_TEMPLATE` reads for one stage (see the module docstring).

    ``dataset`` is the stage's sweep, ``datasets`` every ``(title, sweep)`` of the table
    (for the rows about all stages), ``options`` the stage's analysis parameters.
    """
    scenario = recorded_scenario(dataset)
    by_stage = dict((ds.attrs.get("stage"), ds) for _, ds in datasets)
    actions = action_names(scenario.connectivity, scenario.allow_stay)
    densities = sorted(set().union(*(map(float, ds["density"].values) for _, ds in datasets)))
    return {
        "paper": PAPER_SETTINGS,
        "paper_design": {stage: _paper_design(stage) for stage in ("stage1", "stage2")},
        "paper_structures": ", ".join(PAPER_SETTINGS["stage1"]["structure_names"]),
        "paper_extra_structures": PAPER_SETTINGS["stage2"]["structures"] - PAPER_SETTINGS["stage1"]["structures"],
        "paper_lethalities": {stage: _values_text(PAPER_SETTINGS[stage]["lethalities"], digits)
                              for stage, digits in _PAPER_LETHALITY_DIGITS.items()},
        "scenario": scenario,
        "centre": " (the centre)" if scenario.base == scenario.replace(base=None).base else "",
        "our_design": {"stage1": _our_design(by_stage.get("stage1", datasets[0][1])),
                       "stage2": _our_design(by_stage.get("stage2"))},
        "reading": {name: phrases[scenario.readings[name]] for name, phrases in READING_PHRASES.items()},
        "infeasible": _infeasible_text(scenario),
        "actions": ", ".join(actions),
        "n_actions": len(actions),
        "hazard_counts": ", ".join(f"{d:g} → {scenario.replace(density=d).n_hazards}" for d in densities),
        "prior": _prior_text(scenario.prior, densities),
        "lethalities": "; ".join(f"{title}: {_values_text(ds['lethality'].values, None)}" for title, ds in datasets),
        "tie_tolerance": TIE_TOLERANCE,
        "betas": _behavioral_betas(datasets),
        "degeneracy": degeneracy_thresholds({k: options[k] for k in DEGENERACY_DEFAULTS}),
        "regimes": regime_fractions({k: options[k] for k in REGIME_DEFAULTS}),
        "confidence": options["confidence"],
        "n_boot": options["n_boot"],
        "seeds": "; ".join(f"{title}: {ds.sizes['seed']} seeds" for title, ds in datasets),
    }


def _per_stage(texts: dict) -> str:
    """One text when every stage has the same, else ``Stage 1: ...; Stage 2: ...``."""
    values = list(texts.values())
    if all(v == values[0] for v in values):
        return values[0]
    return "; ".join(f"{title}: {text}" for title, text in texts.items())


#: Rows about Stage 1's analysis only (the regimes are a Stage 1 figure).
_STAGE1_ROWS = ("Regimes (fig. alpha_eta_efficiency)",)


def settings_table(stage1, stage2=None, *, degeneracy=None, regimes=None, confidence=None, n_boot=None):
    """Every setting of the experiments: what the paper states, and what this implementation used.

    The ``paper`` column comes from :data:`PAPER_SETTINGS` (the paper's Table 1) and the
    paper's text only, never from the datasets; the ``ours`` column comes from the
    :class:`~hazardval.Scenario` each dataset records, their coordinates, the model's
    constants and the analysis parameters each stage's notebook recorded with it
    (:func:`~hazardval.analysis.frontier.recorded_analysis`), so it is true of the data it
    describes. A setting on which the stages differ is given per stage (``Stage 1: ...;
    Stage 2: ...``). The prose is :data:`SETTINGS_TEMPLATE`.

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The Stage 1 sweep and, optionally, the Stage 2 sweep.
    degeneracy, regimes : dict, optional
        Override the recorded thresholds of :func:`degenerate` and fractions of
        :func:`behavioral_regimes` (for every stage).
    confidence, n_boot : float, int, optional
        Override the recorded level and resamples of the bootstrap intervals.

    Returns
    -------
    pandas.DataFrame
        Index ``setting``; columns ``paper`` (what the paper says) and ``ours``.
    """
    given = {**(degeneracy_thresholds(degeneracy) if degeneracy else {}),
             **(regime_fractions(regimes) if regimes else {})}
    if confidence is not None:
        given["confidence"] = check_real("confidence", confidence, low=0.0, high=1.0, low_open=True, high_open=True)
    if n_boot is not None:
        given["n_boot"] = check_int("n_boot", n_boot, low=1)
    datasets = [("Stage 1", stage1)] + ([("Stage 2", stage2)] if stage2 is not None else [])
    values = {title: _template_values(ds, datasets, {**recorded_analysis(ds), **given}) for title, ds in datasets}
    first = values["Stage 1"]
    rows = []
    for setting, paper, ours in SETTINGS_TEMPLATE:
        stages = {"Stage 1": first} if setting in _STAGE1_ROWS else values
        rows.append((setting, paper.format(**first),
                     _per_stage({title: ours.format(**v) for title, v in stages.items()})))
    return pd.DataFrame(rows, columns=["setting", "paper", "ours"]).set_index("setting")


def settings_markdown(settings) -> str:
    """The table of :func:`settings_table` as Markdown, one item per setting."""
    return "\n".join(f"- **{name}.** *Paper:* {row['paper']}. *Ours:* {row['ours']}."
                     for name, row in settings.iterrows())


def dataset_summary(datasets) -> pd.DataFrame:
    """Size and provenance of sweep datasets, one column per dataset.

    Parameters
    ----------
    datasets : dict
        ``{title: xarray.Dataset}``.
    """
    rows = {}
    for title, ds in datasets.items():
        a = ds.attrs
        scenarios = n_scenarios(ds)
        rows[title] = {
            "runs": scenarios * ds.sizes[OBJECTIVE_DIM] * ds.sizes["seed"],
            "scenarios": scenarios,
            "objectives": ds.sizes[OBJECTIVE_DIM],
            "seeds": ds.sizes["seed"],
            "deployments per run": recorded_parameters(ds, "deployments")["deployments"],
            # Provenance is shown as recorded; a dataset written without it shows None.
            "hazardval": a.get("hazardval_version"),
            "git commit": a.get("git_commit"),
            "created": a.get("created"),
            "backend": a.get("backend"),
            "command": a.get("command"),
            "fingerprint": a.get("fingerprint"),
        }
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- the claims under negative controls
def claims_matrix(settings: dict, **options) -> pd.DataFrame:
    """Every claim's verdict under each setting (claims x settings).

    Parameters
    ----------
    settings : dict
        ``{setting: (stage1, stage2)}``, e.g. :func:`hazardval.study.controls.control_sweeps`; a key of
        :data:`~hazardval.analysis.claims.CONTROLS` is shown by its title.
    **options
        Of :func:`~hazardval.analysis.claim_data`.

    Returns
    -------
    pandas.DataFrame
        Index ``#`` (the claims' numbers); columns ``claim``, then one per setting holding
        ``holds``, ``does not hold`` or ``undecidable``, with `` (control)`` after the
        verdict under a control the claim names, and ``controls fail`` (True when the claim
        fails or is undecidable under every control it names that is in ``settings``).
        ``attrs['holds']`` has the verdicts as True / False / None.
    """
    from .claims import CONTROLS, claim_data, evaluate_claims
    from .verdicts import control_claim_data

    records = {name: evaluate_claims(control_claim_data(name, s1, s2, **options) if name in CONTROLS
                                     else claim_data(s1, s2, **options)) for name, (s1, s2) in settings.items()}
    first = next(iter(records.values()))
    table = pd.DataFrame({"claim": [c.statement for c in first]}, index=pd.RangeIndex(1, len(first) + 1, name="#"))
    holds = {}
    for name, claims in records.items():
        title = CONTROLS[name].title if name in CONTROLS else name
        holds[title] = [c.holds for c in claims]
        table[title] = [c.verdict + (" (control)" if name in c.controls else "") for c in claims]
    table["controls fail"] = [all(records[k][i].holds is not True for k in claim.controls if k in records)
                              for i, claim in enumerate(first)]
    table.attrs["holds"] = holds
    return table


def differences_markdown(records) -> str:
    """The claims that do not hold (or are undecidable) on these datasets, with our numbers, as Markdown.

    ``records`` are :class:`~hazardval.analysis.claims.Claim` (their criterion's verdict) or
    :class:`~hazardval.analysis.verdicts.Verdict` (with their null model: a claim holding but not
    beyond chance is listed too).
    """
    def verdict(record):
        return record.final if hasattr(record, "final") else record.verdict

    def claim(record):
        return record.claim if hasattr(record, "claim") else record

    rows = [(number, r) for number, r in enumerate(records, 1) if verdict(r) != "holds"]
    if not rows:
        return f"All {len(records)} claims hold on these datasets."
    return "\n".join(f"- **Claim {number}, {claim(r).statement}:** {verdict(r)} on these datasets (ours: "
                     f"{claim(r).ours})." for number, r in rows)


def controls_markdown(seeds_stage1, seeds_stage2) -> str:
    """The negative controls as a Markdown list: each one's title, what is absent in it and how it is swept."""
    from .claims import CONTROLS

    from .verdicts import DATA_CONTROLS

    off = "off: with it every policy, Shannon included, is degenerate and every premise blank"
    scenario = [f"- *{c.title}*: {c.absent} (`hazardval sweep STAGE {c.command}`, Stage 1 at {seeds_stage1} seeds, "
                f"Stage 2 at {seeds_stage2}; degeneracy filter {off if c.degeneracy else 'as recorded'})"
                for c in CONTROLS.values()]
    data = [f"- *{DATA_CONTROLS['identical']}* (built from our defaults' datasets): every policy is the same, so no "
            "claim about what valuation changes may hold",
            f"- *{DATA_CONTROLS['seed_shuffle']}* (built from our defaults' datasets): every mean is kept, the pairing "
            "of the objectives' runs on the same world and luck is not",
            "- *random relabelings of the objective axis* (the null model of every claim about which objective does "
            "what; the same permutation for every metric, scenario and seed)"]
    return ";\n".join(scenario + data) + "."
