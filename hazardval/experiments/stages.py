"""The paper's experiment stages (Table 1), defined once, as data.

A stage is scenario facets (structures x densities x lethalities, every other
scenario setting at its default unless overridden), an objective list, seeds and
deployments. :func:`stage` returns a :class:`Stage` with any facet overridden.
"""

from __future__ import annotations

import numbers
import sys
from dataclasses import dataclass, field, replace

from ..errors import InputError
from ..model.objectives import make_objective
from ..model.validation import check_int
from ..model.scenario import Scenario
from .profiles import profile_setting

FACETS = ("structures", "densities", "lethalities", "objectives", "seeds", "scenario")
#: Scenario keywords a stage's ``scenario`` may set (the three facets have their own lists).
SCENARIO_KEYS = tuple(f.name for f in Scenario.__dataclass_fields__.values()
                      if f.init and f.name not in ("structure", "density", "lethality"))

_ALPHAS_1 = (0.3, 0.5, 0.65, 0.8, 1.0, 1.25, 1.5, 2.0)
_ETAS_1 = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)

STAGE1_OBJECTIVES = tuple(
    [make_objective("shannon").label]
    + [make_objective("behavioral", alpha=a, eta=e).label for a in _ALPHAS_1 for e in _ETAS_1]
    + [make_objective("risk_penalized", eta=e).label for e in (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)]
    + [make_objective("chance_constrained", delta=d).label for d in (0.1, 0.2, 0.35, 0.5, 0.7)]
)

STAGE2_OBJECTIVES = tuple(
    [make_objective("shannon").label]
    + [make_objective("risk_penalized", eta=e).label for e in (1.0, 2.0, 4.0)]
    + [make_objective("chance_constrained", delta=d).label for d in (0.2, 0.35, 0.5)]
    + [make_objective("behavioral", alpha=a, eta=e).label for a in (0.5, 0.8, 1.0, 1.5) for e in (0.5, 1.0, 2.0)]
    + [make_objective("behavioral", alpha=0.5, eta=0.0).label]
)


@dataclass(frozen=True)
class Stage:
    """A sweep definition: the product of its facets, objectives and seeds."""

    name: str
    structures: tuple
    densities: tuple
    lethalities: tuple
    objectives: tuple  # objective labels (Objectives once validated)
    seeds: tuple
    scenario: dict = field(default_factory=dict)  # other Scenario keywords (grid_size, horizon, ...)
    profile: str = "defaults"  # the named reading of the paper's unstated settings the scenario starts from

    @property
    def n_scenarios(self) -> int:
        return len(self.structures) * len(self.densities) * len(self.lethalities)

    @property
    def n_runs(self) -> int:
        return self.n_scenarios * len(self.objectives) * len(self.seeds)

    def with_overrides(self, **changes) -> "Stage":
        """A copy with facets changed; ``seeds`` may be an int (``range(seeds)``)."""
        unknown = sorted(set(changes) - set(FACETS) - {"name", "profile"})
        if unknown:
            raise InputError(f"stage overrides must be among ({', '.join(FACETS)}); got {', '.join(unknown)}")
        seeds = changes.get("seeds")
        if isinstance(seeds, numbers.Integral) and not isinstance(seeds, bool):
            # A range, never a tuple: the count is checked against the cost limits before
            # anything of its size exists (10**10 seeds must be refused at once).
            changes["seeds"] = range(check_int("seeds", seeds, low=1, high=sys.maxsize))
        for key in ("structures", "densities", "lethalities", "objectives", "seeds"):
            if key in changes and not isinstance(changes[key], range):
                changes[key] = tuple(changes[key])
        if "scenario" in changes:
            check_scenario_keys(changes["scenario"])
            changes["scenario"] = {**self.scenario, **changes["scenario"]}
        return replace(self, **changes)


def check_scenario_keys(scenario) -> None:
    """A stage's ``scenario`` settings must be Scenario keywords other than the facets."""
    if not isinstance(scenario, dict):
        raise InputError(f"scenario must be a dict of Scenario settings; got {scenario!r}")
    unknown = sorted(set(scenario) - set(SCENARIO_KEYS))
    if unknown:
        hint = " (use the structures, densities and lethalities facets)" if set(unknown) & {"structure", "density", "lethality"} else ""
        raise InputError(f"scenario settings must be among ({', '.join(SCENARIO_KEYS)}){hint}; got {', '.join(unknown)}")


STAGES = {
    "stage1": Stage(
        name="stage1",
        structures=("clustered", "frontier"),
        densities=(0.10,),
        lethalities=(0.70,),
        objectives=STAGE1_OBJECTIVES,
        seeds=tuple(range(100)),
        scenario={"deployments": 40},
    ),
    "stage2": Stage(
        name="stage2",
        structures=("clustered", "frontier", "uniform", "gradient"),
        densities=(0.05, 0.10, 0.20),
        lethalities=(0.5, 0.7, 0.9),
        objectives=STAGE2_OBJECTIVES,
        seeds=tuple(range(50)),
        scenario={"deployments": 40},
    ),
}


def stage(name: str, *, profile: str = "defaults", **overrides) -> Stage:
    """The stage ``'stage1'`` or ``'stage2'`` under a profile, with optional facet overrides.

    ``profile`` (:func:`hazardval.experiments.profiles.profile`) sets the readings and shapes
    the scenario starts from; a ``scenario`` override is applied on top of it.
    """
    if name not in STAGES:
        raise InputError(f"stage must be one of {', '.join(map(repr, STAGES))}; got {name!r}")
    base = STAGES[name]
    if profile != "defaults":
        base = replace(base, scenario={**profile_setting(profile), **base.scenario}, profile=profile)
    return base.with_overrides(**overrides) if overrides else base
