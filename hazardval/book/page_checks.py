"""What each page builds from its parameters, checked before any kernel starts by the rules of the
functions its cells call, so that a value a cell would refuse is refused first, in one line.

One function per kind of page, named in :mod:`hazardval.book.pipeline` (``builds=``); each takes the
page (:class:`hazardval.book.parameters.Page`, its values already type- and range-checked, a stage
page's sweep already made) and raises :class:`~hazardval.errors.InputError`, to which the page adds
the notebook's name. The rules are not repeated here: each check calls the function that owns it.
"""

from __future__ import annotations

from ..errors import InputError
from ..experiments import cost
from ..model.objectives import parse_objective
from ..model.scenario import Scenario


def world(page) -> Scenario:
    """A page that runs one scenario: the scenario, its objectives and their cost."""
    values = page.values()
    settings = dict(grid_size=values["grid_size"], structure=values["structure"], density=values["density"],
                    lethality=values["lethality"], horizon=values["horizon"], deployments=values["deployments"],
                    **values.get("scenario_options", {}))
    cost.check_grid(settings["grid_size"], 1, None)  # before the scenario allocates its maps
    scenario = Scenario(**settings)
    cost.check_world_weights(scenario)
    n_seeds = len(values.get("seeds") or values.get("concept_seeds") or [0])
    labels = [m for key in ("objectives", "shannon_objective", "behavioral_objective", "source_objective")
              if key in values for m in (values[key] if isinstance(values[key], list) else [values[key]])]
    for label in labels:
        parse_objective(label)
    cost.check(cost.estimate([scenario], max(len(labels), 1), n_seeds), None)
    return scenario


def theory(page) -> None:
    """01_theory: the world, the concept decision's deployments, the alpha x eta grid and the curves' alphas."""
    from ..analysis import casestudy, theory as model

    scenario = world(page)
    casestudy.check_deployments(scenario, page.concept_deployments, "concept_deployments")
    model.alpha_eta_grid(page.alpha_min, page.alpha_max, page.alpha_step, page.eta_min, page.eta_max, page.eta_step)
    model.check_alphas(page.prelec_alphas, "prelec_alphas")
    model.check_alphas(page.frontier_alphas, "frontier_alphas")
    model.check_etas(page.frontier_etas, "frontier_etas")


def case_study(page) -> None:
    """02_case_study: the world and the search's criteria (:func:`hazardval.analysis.casestudy.find_case_study`)."""
    from ..analysis.casestudy import case_search_criteria

    case_search_criteria(world(page), page.shannon_objective, page.behavioral_objective, page.seeds,
                         sources=page.sources, max_shannon_fraction=page.max_shannon_fraction,
                         min_shannon_observations=page.min_shannon_observations, shannon_causes=page.shannon_causes,
                         min_behavioral_observations=page.min_behavioral_observations)


def stage(page) -> None:
    """A stage page (its sweep is checked when made): the degeneracy filter; on Stage 1, the regimes of
    Fig. 5(b), which need the Shannon reference and a Behavioral objective with beta = 1."""
    from ..analysis import frontier

    frontier.degeneracy_thresholds(min_entropy_reduction=page.min_entropy_reduction,
                                   min_max_distance=page.min_max_distance, max_noop_fraction=page.max_noop_fraction)
    if page.stage != "stage1":
        return
    frontier.regime_fractions(aggressive_risk_fraction=page.aggressive_risk_fraction,
                              conservative_risk_fraction=page.conservative_risk_fraction)
    objectives = [parse_objective(label) for label in page.sweep.stage.objectives]
    if not any(o.label in frontier.SHANNON_LABELS for o in objectives):
        raise InputError(f"parameter objectives must include the risk reference of Fig. 5(b), "
                         f"{' or '.join(frontier.SHANNON_LABELS)}")
    if not any(o.family == "behavioral" and dict(o.params).get("beta", 1.0) == 1.0 for o in objectives):
        raise InputError("parameter objectives must include a Behavioral objective with beta = 1, e.g. "
                         "behavioral(alpha=0.8,eta=2): Fig. 5(b) maps their regimes")


def report(page) -> None:
    """05_reproduction_report: the claims' margins and the control sweeps' seeds."""
    from ..analysis.claims import CLAIM_DEFAULTS, claim_thresholds
    from ..study.controls import check_control_seeds

    claim_thresholds(**{name: getattr(page, name) for name in CLAIM_DEFAULTS})  # the page has every margin
    check_control_seeds(page.stage1_seeds, page.stage2_seeds, names=("parameter stage1_seeds",
                                                                     "parameter stage2_seeds"))


def calibration(page) -> None:
    """06_calibration: the search's sizes (:func:`hazardval.study.calibration.calibrate`)."""
    from ..study.calibration import search_arguments

    search_arguments(page.budget, page.validate, page.seeds, page.batch, page.sampler_seed)


def your_objective(page) -> None:
    """08_your_objective: the objective file and the labels (loaded, then unregistered again)."""
    from .own_objective_page import check_values  # the page's module: its chart and words come with it

    check_values(page.values())
