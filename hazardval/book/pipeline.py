"""The book's pipeline, declared in one place: read this file to see every notebook.

Each notebook, in the order :func:`hazardval.book.reproduce.reproduce_book` runs them, has

* its parameters: one frozen, typed object (a dataclass below, with its defaults), checked
  whole when it is made (:class:`hazardval.book.parameters.Page`): from ``-p`` in
  ``hazardval reproduce``, from the names papermill injected into its kernel
  (:meth:`~hazardval.book.parameters.Page.from_names`, the notebook's first cell), or in Python;
* its ``--quick`` values (what CI runs: few seeds, same code paths);
* the datasets it writes and reads, relative to its ``data_dir`` parameter: a page is rerun
  when what it reads changed, and a notebook that rewrites a dataset brings its readers along.

After the notebooks, the book is built from the executed pages in ``book/`` (:data:`BOOK_CONFIG`).

The notebooks' papermill parameter cells repeat these names, types and defaults for readers who
rerun one with ``papermill -p``; a test checks each cell against its class here.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Optional

from . import page_checks
from .parameters import Page


def _(value):
    """A default that is a list or a dict (each object gets its own copy)."""
    return field(default_factory=lambda: copy.deepcopy(value))


@dataclass(frozen=True)
class WorldParameters(Page, builds=page_checks.world):
    """The parameters of a notebook that runs one scenario (the theory and the case study)."""

    grid_size: int = 15
    structure: str = "clustered"
    density: float = 0.10
    lethality: float = 0.7
    horizon: int = 5
    deployments: int = 40
    scenario_options: dict = _({})  # any other Scenario setting


@dataclass(frozen=True)
class TheoryParameters(WorldParameters, notebook="01_theory", builds=page_checks.theory):
    # The world and run providing the belief are those above (our defaults unless changed)
    source_objective: str = "shannon"          # whose run provides the belief
    concept_seeds: list[int] = _(list(range(10)))    # searched for the decision where the objectives disagree most
    concept_deployments: Optional[int] = None         # None: all deployments

    # Objectives compared in the concept figure
    objectives: list[str] = _(["shannon", "risk_penalized(eta=2)", "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)"])
    top_k: int = 3

    # Prelec curves
    prelec_alphas: list[float] = _([0.3, 0.5, 0.65, 0.8, 1.0, 1.25, 1.5, 2.0])
    prelec_points: int = 101

    # Preference map and switching curve (alpha x eta grid)
    alpha_min: float = 0.2
    alpha_max: float = 2.5
    alpha_step: float = 0.05
    eta_min: float = 0.0
    eta_max: float = 8.0
    eta_step: float = 0.25

    # Transformed frontier
    frontier_alphas: list[float] = _([0.5, 0.8, 1.0, 1.5])
    frontier_etas: list[float] = _([0.5, 1.0, 2.0, 4.0])
    frontier_alpha: float = 0.8               # initially shown
    frontier_eta: float = 2.0                 # initial slider value

    data_dir: str = "data"


@dataclass(frozen=True)
class CaseStudyParameters(WorldParameters, notebook="02_case_study", builds=page_checks.case_study):
    horizon: int = 8

    shannon_objective: str = "shannon"
    behavioral_objective: str = "behavioral(alpha=0.8,eta=2)"
    seeds: list[int] = _(list(range(30)))
    sources: list[str] = _(["shannon"])              # whose runs provide the beliefs ("shannon", "behavioral" or any label)
    max_shannon_fraction: float = 0.25        # Shannon observes at most this fraction of its planned cells ...
    min_shannon_observations: int = 1       # ... and at least this many (1: the paper's "1/8")
    shannon_causes: list[str] = _(["hazard", "both"])
    min_behavioral_observations: Optional[int] = None # None: horizon - 1
    show_candidates: int = 10

    data_dir: str = "data"


@dataclass(frozen=True)
class SweepParameters(Page, builds=page_checks.stage):
    """The parameters of a sweep notebook (Stage 1 and Stage 2)."""

    # What the sweep runs (None: the paper's stage):
    seeds: Optional[int] = None  # seeds 0..N-1 per scenario (None: the paper's 100 in Stage 1, 50 in Stage 2)
    structures: Optional[list[str]] = None  # hazard structures, e.g. ["clustered"]
    densities: Optional[list[float]] = None  # hazard densities, e.g. [0.2]
    lethalities: Optional[list[float]] = None  # lethalities, e.g. [0.9]
    objectives: Optional[list[str]] = None  # objective labels, e.g. ["shannon", "risk_penalized"]
    extra_objectives: list[str] = _([])  # labels added to the paper's objectives (or to the objectives given)
    deployments: Optional[int] = None  # deployments per run (None: the paper's 40)
    scenario: dict = _({})  # any other Scenario setting, e.g. {"grid_size": 21, "horizon": 8} (empty: our defaults)
    profile: Optional[str] = None  # "defaults" or "calibrated" (None: the book's, hazardval.experiments.profiles.book_profile())
    limits: dict = _({})  # raised cost limits, e.g. {"memory": "16GiB", "sets": 20000000} (empty: the defaults)

    # How it runs (not part of the results):
    workers: Optional[int] = None  # local worker processes (None: all cores)
    scheduler: Optional[str] = None  # address of an existing dask scheduler, e.g. "tcp://127.0.0.1:8786" (None: run locally)
    data_dir: str = "data"  # folder for the dataset, relative to the book folder (created if missing)
    fresh: bool = False  # discard the checkpoint of an interrupted sweep instead of resuming from it
    progress: bool = False  # also show the sweep's progress bar in the notebook output

    # The analysis:
    n_boot: int = 2000  # bootstrap resamples of the confidence intervals (seeds resampled within each scenario)
    confidence: float = 0.95  # level of the percentile-bootstrap confidence intervals

    # Degenerate policies (paper sec. 6.2 names the criteria, not the numbers):
    min_entropy_reduction: float = 1.0  # mean entropy reduction below this (nats) -> near-zero exploration
    min_max_distance: float = 2.0  # mean farthest distance from the base below this (cells) -> near-base behaviour
    max_noop_fraction: float = 0.5  # more than this fraction of no-op deployments -> frequent no-ops


@dataclass(frozen=True)
class Stage1Parameters(SweepParameters, notebook="03_stage1", stage="stage1"):
    # Regimes of the Behavioral family (fraction of Shannon's mean hazard risk):
    aggressive_risk_fraction: float = 0.9  # hazard risk at least this fraction of Shannon's -> aggressive
    conservative_risk_fraction: float = 0.6  # hazard risk at most this fraction of Shannon's -> conservative


@dataclass(frozen=True)
class Stage2Parameters(SweepParameters, notebook="04_stage2", stage="stage2"):
    """Stage 2: the sweep parameters, no more."""


@dataclass(frozen=True)
class ReportParameters(Page, notebook="05_reproduction_report", builds=page_checks.report):
    data_dir: str = "data"  # folder holding stage1.nc and stage2.nc (relative to the book folder)
    # (The bootstrap, degeneracy and regime settings are read from what the Stage 1 and Stage 2
    # notebooks recorded in their datasets.)
    stage1_seeds: int = 30  # seeds of the Stage 1 sweep under each scenario control (Table S3 shows they decide)
    stage2_seeds: int = 10  # seeds of the Stage 2 sweep under each scenario control
    relabelings: int = 499  # random relabelings of the objectives behind each claim's permutation p-value
    workers: Optional[int] = None  # local worker processes of the control sweeps (default: all cores)

    # The claims' margins (see the criterion column):
    high_fraction: float = 0.95  # "high information / high risk": at least this fraction of the largest
    min_reduction: float = 0.10  # "reduces": by at least this fraction
    max_information_loss: float = 0.10  # "modest loss": at most this fraction
    repeated_frequency: float = 0.5  # "many scenarios", "frequently": at least this fraction of them
    nearby_fraction: float = 0.10  # "nearby": within this fraction in entropy reduction and in hazard risk
    lower_risk_fraction: float = 0.8  # "more conservative, lower-risk": at most this fraction of the baseline's risk
    ordering_fraction: float = 0.8  # "η controls", "especially with small α": at least this fraction of the grid ordered


@dataclass(frozen=True)
class CalibrationParameters(Page, notebook="06_calibration", builds=page_checks.calibration):
    budget: int = 512  # settings the search evaluates (our defaults, then a scrambled Sobol design)
    seeds: int = 100  # seeds per structure of the last successive-halving rung (Stage 1 has 100)
    batch: int = 32  # settings evaluated together, checkpointed after each batch (does not change the result)
    sampler_seed: int = 0  # seed of the scrambled Sobol design
    validate: int = 16  # the final rung's best settings evaluated again on fresh seeds
    stage1_seeds: Optional[int] = None  # unseen Stage 1 seeds (from 200) of the Table 2 comparison (None: 100)
    stage2_seeds: Optional[int] = None  # unseen Stage 2 seeds (from 200) of the Table 3 comparison (None: 50)
    case_seeds: int = 30  # seeds the held-out case-study search scans under each profile
    effects_seeds: int = 100  # unseen seeds per structure of each designed setting's Table 2
    delta_seeds: int = 100  # seeds per structure of the chance-constraint delta sweep
    robustness_settings: int = 4  # the readings that move Table 2 most whose pairs enter the design
    robustness_seeds_stage1: int = 50  # unseen seeds of the Stage 1 sweeps (all objectives) of each designed setting
    robustness_seeds_stage2: int = 20  # unseen seeds of the Stage 2 sweeps (all objectives, 36 scenarios) of each
    n_boot: int = 2000  # bootstrap resamples of the confidence intervals
    confidence: float = 0.95  # level of the percentile-bootstrap intervals
    data_dir: str = "data"  # folder for the datasets, relative to the book folder
    workers: Optional[int] = None  # local worker processes (None: all cores)
    scheduler: Optional[str] = None  # address of an existing dask scheduler (None: run locally)
    fresh: bool = False  # discard the checkpoint of an interrupted calibration instead of resuming
    progress: bool = True  # report progress inside the long cells (to the terminal running reproduce)


@dataclass(frozen=True)
class ExplorerParameters(Page, notebook="07_explorer"):
    data_dir: str = "data"  # folder holding stage1.nc and stage2.nc (relative to the book folder)
    alphas: Optional[list[float]] = _([0.3, 0.4, 0.5, 0.65, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 1.75, 2.0])  # the Behavioral sliders' alpha grid, denser than the Stage 1 sweep's (None: the sweep's)
    etas: Optional[list[float]] = _([0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0])  # its eta grid (None: the sweep's); the settings the sweep lacks are run on its worlds and seeds
    workers: Optional[int] = None  # local worker processes for the denser grid's runs (None: all cores)
    scheduler: Optional[str] = None  # address of an existing dask scheduler for those runs (None: run locally)
    n_boot: int = 2000  # bootstrap resamples of the confidence intervals
    confidence: float = 0.95  # level of the intervals


@dataclass(frozen=True)
class YourObjectiveParameters(Page, notebook="08_your_objective", builds=page_checks.your_objective):
    objective_file: Optional[str] = None  # a .py file that registers objectives with hazardval.register (None: the worked example hazardval/examples/quadratic_penalty.py)
    objectives: Optional[list[str]] = None  # the labels to study (None: the LABELS the file defines)

    # How it runs (not part of the results):
    workers: Optional[int] = None  # local worker processes (None: all cores); they load the file too
    scheduler: Optional[str] = None  # address of an existing dask scheduler; refused for objectives from a file (its workers do not load it)
    data_dir: str = "data"  # folder holding stage1.nc and stage2.nc (relative to the book folder)

    # The analysis:
    n_boot: int = 1000  # bootstrap resamples of the checks' intervals (seeds resampled within each scenario)
    confidence: float = 0.95  # level of the intervals


@dataclass(frozen=True)
class Notebook:
    """One notebook of the book: its parameters and ``--quick`` values, the datasets it writes and reads."""

    name: str
    parameters: type
    quick: dict = field(default_factory=dict)
    writes: tuple = ()
    reads: tuple = ()


PIPELINE = (
    Notebook("01_theory", TheoryParameters, writes=("theory.nc",)),
    Notebook("02_case_study", CaseStudyParameters, writes=("case_study.nc",)),  # a few seconds at its defaults
    Notebook("03_stage1", Stage1Parameters, quick={"seeds": 6}, writes=("stage1.nc",)),
    Notebook("04_stage2", Stage2Parameters, quick={"seeds": 3}, writes=("stage2.nc",)),
    Notebook("05_reproduction_report", ReportParameters, reads=("stage1.nc", "stage2.nc")),
    Notebook("06_calibration", CalibrationParameters,
             quick={"budget": 8, "seeds": 4, "batch": 4, "validate": 2, "stage1_seeds": 6, "stage2_seeds": 3,
                    "case_seeds": 10, "effects_seeds": 4, "delta_seeds": 4, "robustness_settings": 2,
                    "robustness_seeds_stage1": 3, "robustness_seeds_stage2": 2, "n_boot": 200},
             writes=("calibration.nc", "calibration_defaults_stage1.nc", "calibration_defaults_stage2.nc",
                     "calibration_calibrated_stage1.nc", "calibration_calibrated_stage2.nc", "calibration_effects.nc",
                     "claims_robustness.csv")),
    Notebook("07_explorer", ExplorerParameters, quick={"n_boot": 200}, reads=("stage1.nc", "stage2.nc"),
             writes=("explorer_stage1.nc",)),
    Notebook("08_your_objective", YourObjectiveParameters, quick={"n_boot": 200}, reads=("stage1.nc", "stage2.nc")),
)

#: The parameters ``hazardval reproduce --workers/--scheduler/--profile`` pass to every notebook that has them.
ENGINE_PARAMETERS = ("workers", "scheduler", "profile")

#: The last step: the book built (warnings are errors) from the executed pages in ``book/`` with this
#: configuration, then its PDF supplement typeset.
BOOK_CONFIG = "_config.yml"
