"""The paper's claims (sec. 6.2, 7, abstract, conclusion), each a falsifiable test on our sweeps.

Every claim is one function of :class:`ClaimData` (the two sweeps, resampled once by
:func:`claim_data`) returning a :class:`Claim`: the paper's words, a quantitative
criterion with a stated margin, the share of methods or scenarios it needs (justified
from the wording) and the negative controls under which it must fail. Each criterion is
a statistic computed on the data and on stratified bootstrap resamples of the seeds
(:class:`Criterion`); it is decided on the statistic's confidence interval, never on a point
estimate:

* **holds** when the whole interval is on the claimed side of the margin;
* **does not hold** when the whole interval is on the other side;
* **undecidable** (``holds`` is None) when the interval straddles the margin, or the
  statistic is undefined (e.g. no hazard risk at all to compare, or every method
  degenerate).

A claim holds when all its tests hold, fails when one fails, and is undecidable
otherwise. :data:`CONTROLS` are settings in which a claim's mechanism is absent
(harmless hazards, a blind sensor, overwhelming malfunction); each claim names the ones
under which it must fail or be undecidable (:attr:`Claim.controls`).

Identities of the code (Behavioral valuation with alpha = 1 is the linear baselines) are
not claims: :func:`implementation_checks`. ::

    data = claim_data(stage1, stage2)
    records = evaluate_claims(data)            # every claim
    CLAIMS["linear_penalty_modest_loss"](data) # one
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
from dataclasses import dataclass, field
from typing import Callable, Mapping, NamedTuple

import numpy as np
import pandas as pd

from ..errors import InputError
from ..experiments.schema import OBJECTIVE_DIM
from ..model.objectives import make_objective, parse_objective
from ..model.validation import check_int, check_real
from .frontier import (DEGENERACY_DEFAULTS, degeneracy_thresholds, recorded_degeneracy, recorded_regimes,
                       regime_fractions)
from ..paper import PAPER_COLUMNS, PAPER_TABLES, STAGE_NAMES, display_name, paper_row
from .pareto import degenerate_mask, nondominated_mask
from .statistics import seed_resample_counts, n_scenarios, recorded_parameters, run_values

#: The margins of the criteria (each claim's ``criterion`` says how it uses them).
CLAIM_DEFAULTS = {
    "high_fraction": 0.95,  # "high information / high risk": within 5% of the largest
    "min_reduction": 0.10,  # "reduces": by at least 10%
    "max_information_loss": 0.10,  # "modest loss": at most 10%
    "repeated_frequency": 0.5,  # "many scenarios", "frequently": at least half of them
    "nearby_fraction": 0.10,  # "nearby": within 10% in entropy reduction and in hazard risk
    "lower_risk_fraction": 0.8,  # "more conservative, lower-risk": at most 80% of the baseline's hazard risk
    "ordering_fraction": 0.8,  # "η controls", "especially with small α": at least 80% of the grid's steps ordered
}

#: The bootstrap of the intervals: level, resamples (of seeds within each scenario) and seed.
BOOTSTRAP_DEFAULTS = {"confidence": 0.95, "n_boot": 1000, "seed": 0}

_AT_MOST_ONE = ("high_fraction", "min_reduction", "max_information_loss", "repeated_frequency", "nearby_fraction",
                "lower_risk_fraction", "ordering_fraction")

# The metrics the claims read.
_METRICS = ("entropy_reduction", "hazard_risk", "losses", "hazard_losses", "max_distance", "noops", "observations",
            "planned_observations")


# --------------------------------------------------------------------------- negative controls
@dataclass(frozen=True)
class Control:
    """A setting in which the mechanism some claims describe is absent.

    Attributes
    ----------
    key : str
    title : str
        A short name, for the matrix's column.
    absent : str
        What is missing in it, and why a claim resting on it must then fail.
    changes : Mapping
        The stage overrides that make it (:func:`hazardval.experiments.stage` keywords), the
        same for both stages.
    command : str
        The options of ``hazardval sweep`` that make it.
    degeneracy : Mapping or None
        The degeneracy thresholds its claims are read with (None: the recorded ones). The
        blind sensor's are off (:data:`DEGENERACY_OFF`): there every policy is degenerate,
        Shannon included, and the filter would blank the premise of every claim instead of
        deciding it.
    """

    key: str
    title: str
    absent: str
    changes: Mapping
    command: str
    degeneracy: Mapping = None


#: Degeneracy thresholds that mark nothing degenerate (the filter off).
DEGENERACY_OFF = types.MappingProxyType({"min_entropy_reduction": 0.0, "min_max_distance": 0.0,
                                         "max_noop_fraction": 1.0})


#: The negative controls, by key.
CONTROLS = {c.key: c for c in (
    Control("harmless", "harmless hazards (lethality 0)",
            "hazards never destroy the robot, so no path is riskier than another: there is no information-risk "
            "trade-off, no hazard loss and nothing for risk awareness to avoid",
            {"lethalities": (0.0,)}, "--lethalities 0"),
    Control("blind", "blind sensor (p_TP = 0.06)",
            "with p_TP = 0.06 against p_FP = 0.05 an observation barely moves the belief: no objective can gain "
            "information, so every policy is degenerate",
            {"scenario": {"p_tp": 0.06}}, "--set p_tp=0.06", DEGENERACY_OFF),
    Control("malfunction", "overwhelming malfunction (0.5 per step)",
            "a malfunction ends almost every deployment whatever the path, so avoiding hazards cannot avoid "
            "failures",
            {"scenario": {"malfunction": 0.5}}, "--set malfunction=0.5"),
)}


# --------------------------------------------------------------------------- tests and claims
@dataclass(frozen=True)
class Criterion:
    """One quantitative criterion of a claim: a statistic, its interval, and the margin it must clear.

    Attributes
    ----------
    name : str
        What the statistic is.
    estimate, low, high : float
        Its value on the data and its bootstrap interval (NaN when undefined).
    side : {'>=', '<='}
        On which side of ``threshold`` the claim puts it.
    threshold : float
        The margin.
    premise : bool
        Whether the claim's premise holds on the data (the Shannon reference explores and
        meets some hazard risk); without it the test is not asked (``premise absent``).
    """

    name: str
    estimate: float
    low: float
    high: float
    side: str
    threshold: float
    premise: bool = True

    @property
    def holds(self):
        """True (interval on the claimed side), False (on the other side) or None (straddles, undefined)."""
        if not self.premise or not all(math.isfinite(v) for v in (self.estimate, self.low, self.high)):
            return None
        if self.side == ">=":
            return True if self.low >= self.threshold else False if self.high < self.threshold else None
        return True if self.high <= self.threshold else False if self.low > self.threshold else None

    @property
    def clears(self):
        """Whether the estimate alone is on the claimed side of the margin (None: undefined, premise absent).

        The permutation null (:mod:`hazardval.analysis.nulls`) reads this on relabeled data.
        """
        if not self.premise or not math.isfinite(self.estimate):
            return None
        return self.estimate >= self.threshold if self.side == ">=" else self.estimate <= self.threshold

    @property
    def verdict(self) -> str:
        """``holds``, ``does not hold``, ``undecidable`` or ``premise absent``."""
        return PREMISE_ABSENT if not self.premise else _VERDICTS[self.holds]

    def text(self) -> str:
        """``name = estimate [low, high] (needs side threshold): verdict``."""
        return (f"{self.name} = {self.estimate:.3g} [{self.low:.3g}, {self.high:.3g}] (needs {self.side} "
                f"{self.threshold:g}): {self.verdict}")


_VERDICTS = {True: "holds", False: "does not hold", None: "undecidable"}
#: The verdict of a claim whose premise the data lack (apart from "undecidable": nothing was asked).
PREMISE_ABSENT = "premise absent"


def combined(tests):
    """A claim's verdict from its tests: all hold -> True, one fails -> False, else None."""
    verdicts = [t.holds for t in tests]
    if any(v is False for v in verdicts):
        return False
    return True if verdicts and all(v is True for v in verdicts) else None


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, tested on our sweeps.

    Attributes
    ----------
    key : str
        Its name in :data:`CLAIMS`.
    statement : str
        The claim, in the paper's words as near as one line allows.
    where : str
        Where the paper makes it.
    quote : str
        The paper's sentence making it.
    criterion : str
        The quantitative test, with its margins.
    fraction : str
        How many methods or scenarios it needs, and the paper's words that say so.
    controls : tuple of str
        Keys of :data:`CONTROLS` under which it must fail or be undecidable.
    null : str
        Its null model (:data:`NULL_MODELS`): ``"relabel"`` (a claim about *which* objective does
        what must beat random relabelings of the objectives) or ``"identical"`` (a claim about
        the *set* of operating points must fail when every objective's runs are Shannon's).
    ours : str
        Our numbers (the tests' estimates and intervals).
    paper : str
        The paper's numbers, where it reports any.
    holds : bool or None
        True, False, or None when undecidable (:func:`combined` of ``tests``).
    tests : tuple of Criterion
    evidence : Mapping[str, float]
        Each test's estimate by name (read-only).
    """

    key: str
    statement: str
    where: str
    quote: str
    criterion: str
    fraction: str
    controls: tuple
    ours: str
    paper: str
    holds: object
    tests: tuple = ()
    evidence: Mapping[str, float] = field(default_factory=dict, hash=False)
    null: str = "relabel"

    def __post_init__(self):
        object.__setattr__(self, "holds", None if self.holds is None else bool(self.holds))
        object.__setattr__(self, "tests", tuple(self.tests))
        object.__setattr__(self, "evidence",
                           types.MappingProxyType({str(k): float(v) for k, v in dict(self.evidence).items()}))

    @property
    def premise(self) -> bool:
        """Whether the claim's premise holds on the data (every test was asked)."""
        return all(t.premise for t in self.tests)

    @property
    def verdict(self) -> str:
        """``"holds"``, ``"does not hold"``, ``"undecidable"`` or ``"premise absent"``."""
        if self.holds is None and not self.premise:
            return PREMISE_ABSENT
        return _VERDICTS[self.holds]

    @property
    def clears(self):
        """Whether every test's estimate alone clears its margin (None when a test is undefined)."""
        found = [t.clears for t in self.tests]
        if any(v is False for v in found):
            return False
        return True if found and all(v is True for v in found) else None


class Finding(NamedTuple):
    """What a claim function computes; the registration adds the claim's fixed text."""

    criterion: str
    tests: tuple
    paper: str


# --------------------------------------------------------------------------- resampled means
class MissingObjective(InputError):
    """A claim needs an objective the sweep lacks: its premise is absent."""

    def __init__(self, label):
        super().__init__(f"the sweep lacks {label}")
        self.label = label


class _Resampled:
    """The means of one sweep on the data (row 0) and on bootstrap resamples (rows 1..n_boot).

    The resamples are stratified: within every scenario, as many seeds as it has, drawn
    with replacement, the same draws for every method and metric (common random numbers),
    as in :func:`hazardval.analysis.aggregate`. Build it with :meth:`of`; the data-level
    controls (:mod:`hazardval.analysis.nulls`) build it again from transformed runs with
    :meth:`transformed`.

    Attributes
    ----------
    labels : list of str
    runs : dict
        ``{metric: array (scenarios, seeds, methods)}``: the runs.
    weights : numpy.ndarray
        ``(1 + n_boot, scenarios, seeds)``: how often each run enters each row (row 0: once).
    scenario : dict
        ``{metric: array (1 + n_boot, scenarios, methods)}``: means over seeds.
    pooled : dict
        ``{metric: array (1 + n_boot, methods)}``: means over all runs.
    """

    def __init__(self, labels, runs, weights, deployments, degeneracy, kinds=None, selections=None):
        self.labels = list(labels)
        self.kinds = [parse_objective(m) for m in self.labels] if kinds is None else kinds
        self.selections = {} if selections is None else selections  # by predicate: the labels do not move
        self.cache = {}  # statistics several claims share (the frontiers), computed once
        self.runs, self.weights = runs, weights
        self.deployments, self.degeneracy = deployments, degeneracy
        seeds = weights.shape[-1]
        self.scenario = {metric: np.einsum("bsk,skm->bsm", weights, values) / seeds for metric, values in runs.items()}
        self.pooled = {metric: values.mean(axis=1) for metric, values in self.scenario.items()}
        self.degenerate_scenario = self._degenerate(self.scenario)
        self.degenerate = self._degenerate(self.pooled)

    def _degenerate(self, means):
        return degenerate_mask(means["entropy_reduction"], means["max_distance"], means["noops"] / self.deployments,
                               self.degeneracy)

    @classmethod
    def of(cls, dataset, n_boot, seed, degeneracy):
        """The means of ``dataset`` and of ``n_boot`` resamples drawn from ``numpy.random.default_rng(seed)``."""
        labels = [str(m) for m in dataset[OBJECTIVE_DIM].values]
        scenarios, seeds = n_scenarios(dataset), dataset.sizes["seed"]
        counts = seed_resample_counts(n_boot, scenarios, seeds, seed).reshape(n_boot, scenarios, seeds)
        weights = np.concatenate([np.ones((1, scenarios, seeds)), counts])
        runs = {metric: np.stack([run_values(dataset, metric, label) for label in labels], axis=-1)
                for metric in _METRICS if metric in dataset}
        deployments = float(recorded_parameters(dataset, "deployments")["deployments"])
        return cls(labels, runs, weights, deployments, degeneracy)

    def transformed(self, transform, *, rows=None, degeneracy=None):
        """The same means of runs ``transform(runs array (scenarios, seeds, methods))``, every metric alike.

        ``rows`` keeps only these rows of the weights (``slice(0, 1)``: the data alone);
        ``degeneracy`` replaces the degeneracy thresholds.
        """
        weights = self.weights if rows is None else self.weights[rows]
        return _Resampled(self.labels, {metric: transform(values) for metric, values in self.runs.items()}, weights,
                          self.deployments, self.degeneracy if degeneracy is None else degeneracy, self.kinds,
                          self.selections)

    def cached(self, key, compute):
        """``compute()``, once per ``key`` for these means."""
        if key not in self.cache:
            self.cache[key] = compute()
        return self.cache[key]

    def index(self, label):
        """The position of objective ``label``; :class:`MissingObjective` when the sweep lacks it."""
        try:
            return self.labels.index(label)
        except ValueError:
            raise MissingObjective(label) from None

    def select(self, predicate, *, required=True):
        """Indices of the methods whose parsed objective satisfies ``predicate``.

        With ``required``, none is :class:`MissingObjective` (the claim asking needs them).
        """
        if predicate not in self.selections:
            self.selections[predicate] = [i for i, m in enumerate(self.kinds) if predicate(m)]
        found = list(self.selections[predicate])
        if required and not found:
            raise MissingObjective(getattr(predicate, "__doc__", None) and predicate.__doc__.split(":")[0].strip()
                                   or "the objectives this claim reads")
        return found


@dataclass(frozen=True, eq=False)
class ClaimData:
    """What the claims read: the two sweeps and their resampled means, computed once.

    Build it with :func:`claim_data`, which checks the inputs.

    Attributes
    ----------
    stage1, stage2 : xarray.Dataset
    means1, means2 : _Resampled
        Means of each sweep on the data and on the bootstrap resamples.
    thresholds : Mapping[str, float]
        :data:`CLAIM_DEFAULTS` with the caller's margins.
    regimes : Mapping[str, float]
        The regime fractions (:func:`~hazardval.analysis.regime_fractions`).
    confidence : float
        Level of the intervals.
    """

    stage1: object
    stage2: object
    means1: _Resampled
    means2: _Resampled
    thresholds: Mapping[str, float]
    regimes: Mapping[str, float]
    confidence: float

    def test(self, name, values, side, threshold) -> Criterion:
        """A :class:`Criterion` of the statistic ``values`` (row 0: the data; the rest: the resamples)."""
        values = np.asarray(values, dtype=float)
        boot = values[1:]
        tail = (1 - self.confidence) / 2
        low = high = math.nan
        # A statistic undefined in more resamples than a tail holds has no interval.
        if boot.size and np.isfinite(values[0]) and np.mean(~np.isfinite(boot)) <= tail:
            low, high = np.nanquantile(boot, [tail, 1 - tail])
        return Criterion(name, float(values[0]), float(low), float(high), side, float(threshold))

    def premise(self, stages) -> bool:
        """Whether the Shannon reference explores and meets some hazard risk, on the data, in each of ``stages``."""
        return all(_premise_holds(self.means1 if st == "stage1" else self.means2)[0] for st in stages)

    def replaced(self, means1, means2) -> "ClaimData":
        """The same claim data on other means (a data-level control, :mod:`hazardval.analysis.nulls`)."""
        return dataclasses.replace(self, means1=means1, means2=means2)


def input_problems(stage1, stage2) -> list:
    """One line per problem of the two sweeps as the claims' input: a stage's table objective it lacks,
    a sweep of the other stage, or seeds that differ between the stages' sweeps."""
    lines = []
    for stage, ds in (("stage1", stage1), ("stage2", stage2)):
        recorded = ds.attrs.get("stage")
        if recorded is not None and recorded != stage:
            lines.append(f"the {stage} dataset is a {recorded} sweep; the claims of {stage} read it as {stage}")
        labels = {str(m) for m in ds[OBJECTIVE_DIM].values}
        missing = [m for m in PAPER_TABLES[stage] if m not in labels]
        if missing:
            lines.append(f"{stage} lacks {', '.join(missing)}: the claims that need them have their premise absent")
    seeds1, seeds2 = (list(map(int, ds["seed"].values)) for ds in (stage1, stage2))
    if seeds1[:len(seeds2)] != seeds2[:len(seeds1)]:
        lines.append(f"the stages' seeds differ (stage1 from {seeds1[0]}, stage2 from {seeds2[0]}): their sweeps are "
                     "not the same worlds; the claims reading both stages pool them as given")
    return lines


def claim_thresholds(**thresholds) -> dict:
    """The checked margins: :data:`CLAIM_DEFAULTS` with ``thresholds`` applied."""
    unknown = set(thresholds) - set(CLAIM_DEFAULTS)
    if unknown:
        raise InputError(f"claim thresholds must be among ({', '.join(CLAIM_DEFAULTS)}); got "
                             f"{', '.join(sorted(unknown))}")
    merged = {**CLAIM_DEFAULTS, **thresholds}
    return {name: check_real(name, value, low=0.0, high=1.0 if name in _AT_MOST_ONE else None)
            for name, value in merged.items()}


def claim_data(stage1, stage2, *, degeneracy=None, regimes=None, confidence=BOOTSTRAP_DEFAULTS["confidence"],
               n_boot=BOOTSTRAP_DEFAULTS["n_boot"], seed=BOOTSTRAP_DEFAULTS["seed"], **thresholds) -> ClaimData:
    """Check the inputs of the claims and resample the sweeps' means once.

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The Stage 1 and Stage 2 sweeps (any seeds, at least 2); each must hold the methods
        of the paper's table of its stage.
    degeneracy : dict, optional
        Thresholds of :func:`hazardval.analysis.degenerate` for both stages (default: the
        thresholds each stage recorded).
    regimes : dict, optional
        Fractions of :func:`hazardval.analysis.behavioral_regimes` (default: what Stage 1 recorded).
    confidence, n_boot, seed
        The intervals' level, bootstrap resamples and resampling seed (:data:`BOOTSTRAP_DEFAULTS`).
    **thresholds
        The margins (:data:`CLAIM_DEFAULTS`).
    """
    criteria = claim_thresholds(**thresholds)
    confidence = check_real("confidence", confidence, low=0.0, high=1.0, low_open=True, high_open=True)
    n_boot = check_int("n_boot", n_boot, low=1)
    seed = check_int("seed", seed, low=0)
    means = [_Resampled.of(ds, n_boot, seed, degeneracy_thresholds(degeneracy if degeneracy is not None
                                                                else recorded_degeneracy(ds)))
             for ds in (stage1, stage2)]
    return ClaimData(stage1=stage1, stage2=stage2, means1=means[0], means2=means[1],
                     thresholds=types.MappingProxyType(criteria),
                     regimes=types.MappingProxyType(regime_fractions(regimes if regimes is not None
                                                                     else recorded_regimes(stage1))),
                     confidence=confidence)


#: Every claim, in the paper's order: key -> function of :class:`ClaimData` returning a :class:`Claim`.
CLAIMS: dict[str, Callable[[ClaimData], Claim]] = {}
#: Each claim's statement (``{key: statement}``), known without data (the headline names claims by it).
STATEMENTS: dict[str, str] = {}


#: The null models of the claims: what the data would look like if valuation did not matter.
NULL_MODELS = {
    "relabel": "random relabelings of the objective axis (the same permutation for every metric, scenario and "
               "seed): the claim must hold in few of them",
    "identical": "every objective's runs replaced by Shannon's: a claim about the set of operating points must "
                 "fail there outright",
}


def register_claim(key, statement, where, quote, fraction, controls, *, stages=("stage1",), null="relabel"):
    """Register a claim function under ``key`` with the claim's fixed text.

    ``stages`` are the sweeps whose premise it needs (:meth:`ClaimData.premise`), ``null`` its
    null model (:data:`NULL_MODELS`).
    """
    unknown = [c for c in controls if c not in CONTROLS]
    if not controls or unknown or null not in NULL_MODELS:
        raise InputError(f"claim {key!r} must name controls among ({', '.join(CONTROLS)}) and a null model among "
                         f"({', '.join(NULL_MODELS)}); got {controls!r}, {null!r}")

    STATEMENTS[key] = statement

    def register(test):
        @functools.wraps(test)
        def evaluate(data: ClaimData) -> Claim:
            try:
                found = test(data)
                premise = data.premise(stages)
            except MissingObjective as missing:
                found = Finding("not asked", (Criterion(f"needs {missing.label}", math.nan, math.nan, math.nan, ">=",
                                                          math.nan, premise=False),), "")
                premise = False
            tests = found.tests
            if not premise:
                tests = tuple(dataclasses.replace(t, premise=False) for t in tests)
            return Claim(key, statement, where, quote, found.criterion, fraction, tuple(controls),
                         "; ".join(t.text() for t in tests), found.paper, combined(tests),
                         tests, {t.name: t.estimate for t in tests}, null)

        if key in CLAIMS:
            raise InputError(f"claim key must be new; {key!r} is registered")
        CLAIMS[key] = evaluate
        return evaluate
    return register


# --------------------------------------------------------------------------- statistics shared by claims
SHANNON = "shannon"


def nonlinear_behavioral(m):
    """nonlinear risk-augmented Behavioral settings: nonlinear weighting (alpha != 1, eta > 0, beta = 1).

    With alpha = 1 the weighting is the identity and the objective is risk-penalized
    Shannon itself (sec. 4.3), so those settings are the linear baseline, not Behavioral evidence.
    """
    return m.family == "behavioral" and m.get("alpha") != 1 and m.get("eta") > 0 and m.get("beta") == 1


def _risk_penalized(m):
    """risk-penalized Shannon: any of its settings."""
    return m.family == "risk_penalized"


def chance_constrained(m):
    """chance-constrained Shannon: any of its settings."""
    return m.family == "chance_constrained"


def _risk_aware(m):
    """risk-aware settings: risk-penalized and chance-constrained Shannon, and nonlinear risk-augmented Behavioral."""
    return m.family in ("risk_penalized", "chance_constrained") or nonlinear_behavioral(m)


def _premise_holds(means):
    """Per row (data, resamples): Shannon non-degenerate with some hazard risk."""
    s = means.index(SHANNON)
    return ~means.degenerate[:, s] & (means.pooled["hazard_risk"][:, s] > 0)


def shannon_premise(means, array):
    """``array`` (leading axis: resamples), NaN where Shannon is degenerate or has no hazard risk.

    Without exploration by the risk-neutral reference, or without any hazard risk, there
    is no information-risk trade-off for the claim to be about: on the data, the claim's
    premise is absent; in a resample, the statistic is undefined.
    """
    array = np.array(array, dtype=float)
    array[~_premise_holds(means)] = np.nan
    return array


def safe_ratio(a, b):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(b > 0, a / np.where(b > 0, b, 1.0), np.nan)


def _masked_max(values, mask):
    """Max over the methods axis of ``values`` where ``mask``; NaN where nothing is masked in."""
    out = np.where(mask, values, -np.inf).max(axis=-1)
    return np.where(np.isfinite(out), out, np.nan)


def _pooled_frontier(means):
    return means.cached("pooled frontier", lambda: nondominated_mask(
        means.pooled["entropy_reduction"], means.pooled["hazard_risk"], ~means.degenerate))


#: Relative tolerance of "the same point": identical runs summed in another order differ in the last bits.
SAME_POINT_RTOL = 1e-9


def _same_point(gain, risk):
    """``(..., methods, methods)``: whether two methods have the same (entropy reduction, hazard risk) point."""
    def close(x):
        return np.abs(x[..., :, None] - x[..., None, :]) <= SAME_POINT_RTOL * np.maximum(np.abs(x[..., :, None]),
                                                                                      np.abs(x[..., None, :]))
    return close(gain) & close(risk)


def own_points(gain, risk, indices, ignore=()):
    """Whether each method of ``indices`` has a point of its own: no method outside ``indices`` has the same one.

    The frontier keeps ties, so a setting whose runs are another family's (every objective
    identical, or Beh. risk (α=1, η) beside risk-penalized Shannon (η)) is on it whenever
    that family is; it contributes no operating point of its own, and is not counted for
    its label.

    Parameters
    ----------
    gain, risk : numpy.ndarray
        Points along the last axis (methods).
    indices : list of int
        The methods of the label the claim is about.
    ignore : list of int
        Methods never compared with: the α = 1 twins of the baselines (their runs are the
        baselines' by construction, an implementation check).

    Returns
    -------
    numpy.ndarray of bool
        The shape of ``gain[..., indices]``.
    """
    others = np.setdiff1d(np.arange(gain.shape[-1]), np.union1d(indices, list(ignore)))
    same = _same_point(gain, risk)[..., indices, :][..., others]
    return ~same.any(axis=-1)


def distinct_points(gain, risk, members):
    """How many distinct (entropy reduction, hazard risk) points the ``members`` (a mask, last axis) hold."""
    same = _same_point(gain, risk) & members[..., None, :]
    earlier = np.tril(np.ones(same.shape[-2:], dtype=bool), k=-1)
    return (members & ~(same & earlier).any(axis=-1)).sum(axis=-1)


def _twins(means):
    """Beh. (α=1, β=1) settings: the linear baselines themselves (sec. 4.3)."""
    return means.select(lambda m: m.family == "behavioral" and m.get("alpha") == 1 and m.get("beta") == 1,
                        required=False)


def cached_own_points(means, gain, risk, indices):
    ignore = [i for i in _twins(means) if i not in indices]
    key = ("own", gain.ndim, tuple(indices))
    return means.cached(key, lambda: own_points(gain, risk, indices, ignore=ignore))


def own_pooled_frontier(means, indices):
    """Pooled frontier membership of ``indices``, with a point of their own (:func:`own_points`)."""
    gain, risk = means.pooled["entropy_reduction"], means.pooled["hazard_risk"]
    return _pooled_frontier(means)[:, indices] & cached_own_points(means, gain, risk, indices)


def _scenario_frontier(means, indices=None):
    """``(1 + n_boot, scenarios, methods)`` frontier membership; for ``indices``, with points of their own."""
    gain, risk = means.scenario["entropy_reduction"], means.scenario["hazard_risk"]
    front = means.cached("scenario frontier", lambda: nondominated_mask(gain, risk, ~means.degenerate_scenario))
    return front if indices is None else front[..., indices] & cached_own_points(means, gain, risk, indices)


def _frontier_frequency(means, indices):
    """``(1 + n_boot, len(indices))``: the share of scenarios in which each is on the frontier with its own point."""
    return _scenario_frontier(means, indices).mean(axis=1)


# --------------------------------------------------------------------------- Stage 1 (sec. 7.1)
_S1_SENTENCE = ("Shannon occupies the high-information/high-risk region, while a linear risk penalty reduces hazard "
                "exposure with modest loss in entropy reduction.")


def _high_information_high_risk(data, means, stage):
    """Tests: Shannon's entropy reduction and hazard risk, each as a fraction of the largest non-degenerate one's."""
    t, s = data.thresholds, means.index(SHANNON)
    ok = ~means.degenerate
    gain, risk = means.pooled["entropy_reduction"], means.pooled["hazard_risk"]
    info = shannon_premise(means, safe_ratio(gain[:, s], _masked_max(gain, ok)))
    high = shannon_premise(means, safe_ratio(risk[:, s], _masked_max(risk, ok)))
    rows = [means.index(m) for m in PAPER_TABLES[stage] if m != SHANNON]
    region = shannon_premise(means, safe_ratio(risk[:, rows].max(axis=1), risk[:, s]))
    name = STAGE_NAMES[stage][0]
    return (data.test(f"{name}: Shannon's entropy reduction / the largest non-degenerate method's", info, ">=",
                      t["high_fraction"]),
            data.test(f"{name}: Shannon's hazard risk / the largest non-degenerate method's", high, ">=",
                      t["high_fraction"]),
            data.test(f"{name}: the largest hazard risk of the table's risk-aware rows / Shannon's", region, "<=",
                      1 - t["min_reduction"]),
            # "High" is relative, but never less than the information the degeneracy rule calls exploring (the
            # rule's default threshold, whatever filter the data are read with: off under the blind control).
            data.test(f"{name}: Shannon's entropy reduction (nats)", shannon_premise(means, gain[:, s]), ">=",
                      DEGENERACY_DEFAULTS["min_entropy_reduction"]))


def _paper_fraction_of_max(stage, column):
    rows = PAPER_TABLES[stage]
    return paper_row(stage, SHANNON)[column] / max(paper_row(stage, m)[column] for m in rows)


@register_claim("valuation_reshapes_frontier",
        "Valuation alone reshapes the frontier: no single dominant objective, but a set of operating points",
        "abstract, sec. 7.1, fig. stage1_pareto",
        "The frontier shows that hazardous exploration does not yield a single dominant objective, but a set of "
        "mission-dependent operating points.",
        "≥ 3 distinct points on the frontier ('a set of ... operating points', not 'a single dominant objective'), "
        "spanning "
        "at least a factor 2 in hazard risk ('from high-information/high-risk Shannon behavior toward intermediate "
        "and conservative risk-aware regimes', Fig. 5's caption); distinct points, since the frontier keeps ties",
        ("harmless", "blind"), null="identical")
def valuation_reshapes_frontier(data: ClaimData) -> Finding:
    """Claim 1: the pooled Stage 1 frontier holds several distinct points over a wide range of hazard risk."""
    means = data.means1
    front = _pooled_frontier(means)
    risk = means.pooled["hazard_risk"]
    count = shannon_premise(means, distinct_points(means.pooled["entropy_reduction"], risk, front))
    highest = _masked_max(risk, front)
    lowest = -_masked_max(-risk, front)
    span = shannon_premise(means, safe_ratio(highest, lowest))
    rows = PAPER_TABLES["stage1"]
    paper_span = (max(paper_row("stage1", m)["hazard_risk"] for m in rows)
                  / min(paper_row("stage1", m)["hazard_risk"] for m in rows))
    return Finding(
        "Stage 1 (pooled means): ≥ 3 distinct points on the non-degenerate frontier, the riskiest of them with ≥ 2 "
        "times the hazard risk of the safest",
        (data.test("distinct points on the frontier", count, ">=", 3),
         data.test("hazard risk of the riskiest frontier method / the safest's", span, ">=", 2)),
        f"Table 2's rows span a factor {paper_span:.1f} in hazard risk; the frontier is shown in fig. stage1_pareto")


@register_claim("shannon_high_information_high_risk", "Shannon occupies the high-information/high-risk region",
        "sec. 7.1, fig. stage1_pareto", _S1_SENTENCE,
        "one method: the sentence is about Shannon alone; 'high' is relative to the other methods of the sweep",
        ("harmless", "blind"))
def shannon_high_information_high_risk(data: ClaimData) -> Finding:
    """Claim 2: Shannon's entropy reduction and hazard risk are near the largest of Stage 1's methods."""
    t = data.thresholds
    return Finding(
        f"Stage 1 (pooled means): Shannon non-degenerate, with entropy reduction and hazard risk each ≥ "
        f"{t['high_fraction']:.0%} of the largest of any non-degenerate method, every risk-aware row of its table at "
        f"hazard risk ≤ {1 - t['min_reduction']:.0%} of Shannon's (a region of its own), and Shannon's entropy "
        f"reduction ≥ {DEGENERACY_DEFAULTS['min_entropy_reduction']:g} nat (exploring, whatever the filter)",
        _high_information_high_risk(data, data.means1, "stage1"),
        f"Table 2: Shannon's entropy {_paper_fraction_of_max('stage1', 'entropy_reduction'):.0%} and hazard risk "
        f"{_paper_fraction_of_max('stage1', 'hazard_risk'):.0%} of the largest row's")


@register_claim("linear_penalty_modest_loss",
        "A linear risk penalty reduces hazard exposure with modest loss in entropy reduction", "sec. 7.1, Table 2",
        _S1_SENTENCE,
        "one setting: 'a linear risk penalty' is the risk-penalized row the paper reports (η = 2, Table 2)",
        ("harmless", "blind"))
def linear_penalty_modest_loss(data: ClaimData) -> Finding:
    """Claim 3: risk-penalized Shannon (eta=2) cuts Shannon's hazard risk and loses little entropy (Stage 1)."""
    t, means = data.thresholds, data.means1
    s, rp = means.index(SHANNON), means.index("risk_penalized(eta=2)")
    gain, risk = means.pooled["entropy_reduction"], means.pooled["hazard_risk"]
    ok = ~means.degenerate[:, rp]
    cut = shannon_premise(means, np.where(ok, 1 - safe_ratio(risk[:, rp], risk[:, s]), np.nan))
    loss = shannon_premise(means, np.where(ok, 1 - safe_ratio(gain[:, rp], gain[:, s]), np.nan))
    paper, pp = paper_row("stage1", SHANNON), paper_row("stage1", "risk_penalized(eta=2)")
    return Finding(
        f"Stage 1, risk-penalized Shannon (η=2) vs Shannon, both non-degenerate: hazard risk lower by ≥ "
        f"{t['min_reduction']:.0%} and entropy reduction lower by ≤ {t['max_information_loss']:.0%}",
        (data.test("hazard risk reduction, 1 − risk-pen. (η=2) / Shannon", cut, ">=", t["min_reduction"]),
         data.test("entropy reduction loss, 1 − risk-pen. (η=2) / Shannon", loss, "<=", t["max_information_loss"])),
        f"hazard risk {1 - pp['hazard_risk'] / paper['hazard_risk']:.1%} lower, entropy "
        f"{1 - pp['entropy_reduction'] / paper['entropy_reduction']:.1%} lower")


def regime_counts(data, means, indices):
    """Per resample: how many of ``indices`` are intermediate and conservative, non-degenerate and on the frontier."""
    s = means.index(SHANNON)
    risk = means.pooled["hazard_risk"]
    fraction = safe_ratio(risk[:, indices], risk[:, [s]])
    front = own_pooled_frontier(means, indices)
    conservative = front & (fraction <= data.regimes["conservative_risk_fraction"])
    intermediate = front & (fraction > data.regimes["conservative_risk_fraction"]) & (
        fraction < data.regimes["aggressive_risk_fraction"])
    return (shannon_premise(means, intermediate.sum(axis=1)), shannon_premise(means, conservative.sum(axis=1)),
            front, fraction)


@register_claim("behavioral_nonlinear_regimes",
        "Behavioral valuation adds nonlinear intermediate and conservative regimes along the frontier",
        "sec. 7.1, figs. stage1_pareto and alpha_eta_efficiency",
        "Risk-augmented Behavioral valuation adds nonlinear intermediate and conservative regimes along this frontier.",
        "≥ 2 settings per regime: a 'regime' is a region of the (α, η) grid ('the (α,η) sweep organizes Behavioral "
        "valuation into aggressive, intermediate, conservative, and suppressed-exploration regimes'), not one point",
        ("harmless", "blind"))
def behavioral_nonlinear_regimes(data: ClaimData) -> Finding:
    """Claim 4: several nonlinear Behavioral settings are intermediate, several conservative, all on the frontier."""
    means, r = data.means1, data.regimes
    indices = means.select(nonlinear_behavioral)
    inter, cons, _, _ = regime_counts(data, means, indices)
    return Finding(
        f"Stage 1 (pooled means): of the {len(indices)} nonlinear Behavioral settings (α ≠ 1, η > 0), ≥ 2 are on the "
        f"non-degenerate frontier with hazard risk between {r['conservative_risk_fraction']:.0%} and "
        f"{r['aggressive_risk_fraction']:.0%} of Shannon's (intermediate), and ≥ 2 on it at ≤ "
        f"{r['conservative_risk_fraction']:.0%} (conservative)",
        (data.test("intermediate nonlinear Behavioral settings on the frontier", inter, ">=", 2),
         data.test("conservative nonlinear Behavioral settings on the frontier", cons, ">=", 2)),
        "regimes shown in fig. alpha_eta_efficiency (no numbers given)")


@register_claim("behavioral_beyond_linear_penalty",
        "Behavioral valuation exposes conservative operating points a single linear risk penalty may not capture",
        "sec. 7.1 (after Table 2)",
        "Behavioral valuation is therefore not intended to dominate this baseline universally, but to expose "
        "nonlinear intermediate and conservative regimes that a single linear risk penalty may not capture.",
        "≥ 2 settings: the sentence speaks of 'regimes' (plural) that the whole linear family misses",
        ("harmless", "blind"))
def behavioral_beyond_linear_penalty(data: ClaimData) -> Finding:
    """Claim 5: nonlinear Behavioral frontier points with less hazard risk than every linear penalty reaches."""
    t, means = data.thresholds, data.means1
    indices = means.select(nonlinear_behavioral)
    linear = means.select(_risk_penalized)
    risk = means.pooled["hazard_risk"]
    ok_linear = ~means.degenerate[:, linear]
    # No non-degenerate linear penalty in a resample: it reaches no risk level at all.
    lowest = np.where(ok_linear, risk[:, linear], np.inf).min(axis=1)
    front = own_pooled_frontier(means, indices)
    below = front & (risk[:, indices] <= (1 - t["min_reduction"]) * lowest[:, None])
    count = shannon_premise(means, below.sum(axis=1))
    pb, pr = (paper_row("stage1", m)["hazard_risk"] for m in ("behavioral(alpha=0.8,eta=2)", "risk_penalized(eta=2)"))
    return Finding(
        f"Stage 1 (pooled means): ≥ 2 nonlinear Behavioral settings on the non-degenerate frontier with hazard risk ≤ "
        f"{1 - t['min_reduction']:.0%} of the lowest of any non-degenerate risk-penalized Shannon setting "
        f"({len(linear)} in the sweep)",
        (data.test("nonlinear Behavioral frontier settings below every linear penalty's hazard risk", count, ">=", 2),),
        f"Beh. risk (α=0.8, η=2) hazard risk {pb:.2f} vs risk-pen. (η=2) {pr:.2f} (the only risk-penalized row)")


S1_ROWS = [m for m in PAPER_TABLES["stage1"] if m != SHANNON]
S2_ROWS = [m for m in PAPER_TABLES["stage2"] if m != SHANNON]


@register_claim("risk_aware_fewer_hazard_losses", "Risk-aware objectives reduce hazard exposure and robot losses",
        "abstract, sec. 7.1, Tables 2-3",
        "Shannon information planning remains a strong raw-information baseline, while risk-aware objectives can "
        "reduce hazard exposure and robot losses by avoiding failures that truncate future sensing.",
        "every risk-aware row of Tables 2 and 3 (7 rows): the sentence speaks of risk-aware objectives in general, "
        "and the paper's tables show it for each of them",
        ("harmless", "malfunction"), stages=("stage1", "stage2"))
def risk_aware_fewer_hazard_losses(data: ClaimData) -> Finding:
    """Claim 6: every risk-aware row of Tables 2 and 3 has clearly fewer hazard and total losses than Shannon."""
    t = data.thresholds
    worst = {}
    for metric in ("hazard_losses", "losses"):
        ratios = []
        for means, rows in ((data.means1, S1_ROWS), (data.means2, S2_ROWS)):
            s = means.index(SHANNON)
            values = means.pooled[metric]
            ratio = np.stack([safe_ratio(values[:, means.index(m)], values[:, s]) for m in rows], axis=1)
            ratio[means.degenerate[:, [means.index(m) for m in rows]]] = np.nan  # "can reduce" while exploring
            ratios.append(shannon_premise(means, ratio.max(axis=1)))
        worst[metric] = np.maximum(*ratios)  # NaN in either stage stays NaN
    paper = "; ".join(
        f"{STAGE_NAMES[st][1]}: hazard losses ≤ "
        f"{max(paper_row(st, m)['hazard_losses'] for m in rows) / paper_row(st, SHANNON)['hazard_losses']:.0%}, "
        f"losses ≤ {max(paper_row(st, m)['losses'] for m in rows) / paper_row(st, SHANNON)['losses']:.0%} of Shannon's"
        for st, rows in (("stage1", S1_ROWS), ("stage2", S2_ROWS)))
    return Finding(
        f"Stages 1 and 2 (pooled means): every risk-aware row of the paper's tables is non-degenerate with mean hazard "
        f"losses and mean losses each ≤ {1 - t['min_reduction']:.0%} of Shannon's",
        (data.test("largest hazard losses / Shannon's over the rows", worst["hazard_losses"], "<=",
                   1 - t["min_reduction"]),
         data.test("largest losses / Shannon's over the rows", worst["losses"], "<=", 1 - t["min_reduction"])),
        paper)


@register_claim("risk_awareness_preserves_information",
        "Risk awareness can preserve realized information gain by avoiding premature failure",
        "abstract, sec. 7.1, conclusion",
        "Large-scale experiments showed that valuation reshapes the information-risk frontier, that risk awareness can "
        "preserve realized information gain by avoiding premature failure, and that Behavioral valuation provides "
        "Pareto-competitive aggressive, intermediate, and conservative operating regimes alongside strong "
        "Shannon-based baselines.",
        "≥ 2 risk-aware settings: the sentence is about risk awareness, not one tuned setting, and one of the "
        "sweep's dozens of risk-aware settings could match Shannon by luck",
        ("harmless", "malfunction"))
def risk_awareness_preserves_information(data: ClaimData) -> Finding:
    """Claim 7: several risk-aware settings keep Shannon's entropy reduction while failing clearly less."""
    t, means = data.thresholds, data.means1
    s = means.index(SHANNON)
    aware = means.select(_risk_aware)
    gain, losses = means.pooled["entropy_reduction"], means.pooled["losses"]
    keeps = safe_ratio(gain[:, aware], gain[:, [s]]) >= t["high_fraction"]
    fewer = safe_ratio(losses[:, aware], losses[:, [s]]) <= 1 - t["min_reduction"]
    count = shannon_premise(means, (keeps & fewer & ~means.degenerate[:, aware]).sum(axis=1))
    return Finding(
        f"Stage 1 (pooled means): ≥ 2 of the {len(aware)} risk-aware settings (risk-penalized, chance-constrained, "
        f"nonlinear Behavioral) are non-degenerate with entropy reduction ≥ {t['high_fraction']:.0%} of Shannon's and "
        f"losses ≤ {1 - t['min_reduction']:.0%} of Shannon's",
        (data.test("risk-aware settings that keep Shannon's information with fewer losses", count, ">=", 2),),
        _paper_keeps_information("stage1") + "; " + _paper_keeps_information("stage2"))


def _paper_keeps_information(stage):
    ref = paper_row(stage, SHANNON)
    t = CLAIM_DEFAULTS
    rows = [m for m in PAPER_TABLES[stage] if m != SHANNON
            and paper_row(stage, m)["entropy_reduction"] >= t["high_fraction"] * ref["entropy_reduction"]
            and paper_row(stage, m)["losses"] <= (1 - t["min_reduction"]) * ref["losses"]]
    return f"{STAGE_NAMES[stage][1]}: " + (", ".join(display_name(m) for m in rows) or "no row")


# --------------------------------------------------------------------------- Stage 2 (sec. 7.2)
_STAGE2_CAPTION = ("Risk-augmented Behavioral settings repeatedly appear on the filtered nondegenerate frontier, while "
                   "risk-penalized Shannon remains a strong baseline.")
_STAGE2_TEXT = ("shows that several risk-augmented Behavioral settings appear on the frontier across many Stage 2 "
                "scenarios, while risk-penalized Shannon also appears frequently.")
_STAGE2_TRENDS = ("Table 3 reports aggregate trends consistent with this analysis: Shannon achieves high entropy reduction "
                  "with high hazard exposure, risk-penalized Shannon remains a strong high-information risk-aware "
                  "baseline, and risk-augmented Behavioral valuation contributes both nearby high-information points "
                  "and more conservative lower-risk regimes.")


@register_claim("behavioral_repeatedly_on_frontier",
        "Several risk-augmented Behavioral settings appear on the frontier across many Stage 2 scenarios",
        "sec. 7.2, fig. stage2_nondominated", _STAGE2_CAPTION + " (the caption of Fig. 6); the text: “" + _STAGE2_TEXT
        + "”",
        "≥ 3 nonlinear Behavioral settings ('several'), each in ≥ half of the scenarios ('many scenarios'), with a "
        "point of its own; and their share of the frontier at least the share of the non-degenerate settings they "
        "are (what their labels alone would give)",
        ("harmless", "blind"), stages=("stage2",))
def behavioral_repeatedly_on_frontier(data: ClaimData) -> Finding:
    """Claim 9: several nonlinear Behavioral settings are on the Stage 2 frontier often, beyond their share."""
    t, means = data.thresholds, data.means2
    indices = means.select(nonlinear_behavioral)
    frequent = _frontier_frequency(means, indices) >= t["repeated_frequency"]
    count = shannon_premise(means, frequent.sum(axis=1))
    theirs = _scenario_frontier(means, indices).sum(axis=(1, 2))
    every = _scenario_frontier(means).sum(axis=(1, 2))
    alive = ~means.degenerate_scenario
    share = safe_ratio(alive[..., indices].sum(axis=(1, 2)).astype(float), alive.sum(axis=(1, 2)).astype(float))
    enrichment = shannon_premise(means, safe_ratio(safe_ratio(theirs.astype(float), every.astype(float)), share))
    return Finding(
        f"Stage 2 (means over seeds per scenario): ≥ 3 of the {len(indices)} nonlinear Behavioral settings are on the "
        f"scenario's non-degenerate frontier with a point of their own in ≥ {t['repeated_frequency']:.0%} of the "
        f"{means.scenario['noops'].shape[1]} scenarios, and their share of the frontier's places ≥ their share of the "
        "non-degenerate settings",
        (data.test("nonlinear Behavioral settings frequently on the frontier", count, ">=", 3),
         data.test("their share of the frontier / their share of the non-degenerate settings", enrichment, ">=", 1)),
        "shown in fig. stage2_nondominated (no numbers given)")


@register_claim("risk_penalized_strong_baseline",
        "Risk-penalized Shannon remains a strong high-information risk-aware baseline",
        "sec. 7.2, fig. stage2_nondominated, Table 3", _STAGE2_CAPTION + " Also: “" + _STAGE2_TRENDS + "”",
        "one setting: the sentence names risk-penalized Shannon as one baseline (≥ 1 of its settings)",
        ("harmless", "blind"), stages=("stage2",))
def risk_penalized_strong_baseline(data: ClaimData) -> Finding:
    """Claim 10: a risk-penalized setting is often on the frontier, keeps information and cuts risk (Stage 2)."""
    t, means = data.thresholds, data.means2
    s = means.index(SHANNON)
    linear = means.select(_risk_penalized)
    frequent = _frontier_frequency(means, linear) >= t["repeated_frequency"]
    gain, risk = means.pooled["entropy_reduction"], means.pooled["hazard_risk"]
    high = safe_ratio(gain[:, linear], gain[:, [s]]) >= 1 - t["max_information_loss"]
    aware = safe_ratio(risk[:, linear], risk[:, [s]]) <= 1 - t["min_reduction"]
    count = shannon_premise(means, (frequent & high & aware).sum(axis=1))
    return Finding(
        f"Stage 2: ≥ 1 risk-penalized Shannon setting on the frontier in ≥ {t['repeated_frequency']:.0%} of the "
        f"scenarios, with pooled entropy reduction ≥ {1 - t['max_information_loss']:.0%} of Shannon's "
        f"(high-information) and hazard risk ≤ {1 - t['min_reduction']:.0%} of Shannon's (risk-aware)",
        (data.test("risk-penalized settings that are frequent, high-information and risk-aware", count, ">=", 1),),
        "shown in fig. stage2_nondominated (no numbers given)")


@register_claim("stage2_shannon_high_information_high_risk",
        "Stage 2: Shannon achieves high entropy reduction with high hazard exposure", "sec. 7.2, Table 3",
        _STAGE2_TRENDS, "one method: the sentence is about Shannon alone", ("harmless", "blind"), stages=("stage2",))
def stage2_shannon_high_information_high_risk(data: ClaimData) -> Finding:
    """Claim 11: Shannon's entropy reduction and hazard risk are near the largest of Stage 2's methods."""
    t = data.thresholds
    return Finding(
        f"Stage 2 (pooled means): Shannon non-degenerate, with entropy reduction and hazard risk each ≥ "
        f"{t['high_fraction']:.0%} of the largest of any non-degenerate method, every risk-aware row of its table at "
        f"hazard risk ≤ {1 - t['min_reduction']:.0%} of Shannon's (a region of its own), and Shannon's entropy "
        f"reduction ≥ {DEGENERACY_DEFAULTS['min_entropy_reduction']:g} nat (exploring, whatever the filter)",
        _high_information_high_risk(data, data.means2, "stage2"),
        f"Table 3: Shannon's entropy {_paper_fraction_of_max('stage2', 'entropy_reduction'):.0%} and hazard risk "
        f"{_paper_fraction_of_max('stage2', 'hazard_risk'):.0%} of the largest row's")


def _near_baseline(data, means):
    """Per resample, per nonlinear Behavioral setting: entropy and hazard risk ratios to risk-pen. (eta=2)'s."""
    indices = means.select(nonlinear_behavioral)
    rp = means.index("risk_penalized(eta=2)")
    gain, risk = means.pooled["entropy_reduction"], means.pooled["hazard_risk"]
    ok = ~means.degenerate[:, indices] & ~means.degenerate[:, [rp]] & cached_own_points(means, gain, risk, indices)
    return indices, safe_ratio(gain[:, indices], gain[:, [rp]]), safe_ratio(risk[:, indices], risk[:, [rp]]), ok


@register_claim("stage2_behavioral_nearby",
        "Stage 2: Behavioral valuation contributes nearby high-information points", "sec. 7.2, Table 3",
        _STAGE2_TRENDS,
        "≥ 2 nonlinear Behavioral settings ('points', plural); Beh. risk (α=1, η=2), the paper's row, is excluded: it "
        "is risk-penalized Shannon (η=2) itself (an implementation check), so comparing it says nothing; each with a "
        "point of its own (not the baseline's)",
        ("harmless", "blind"), stages=("stage2",))
def stage2_behavioral_nearby(data: ClaimData) -> Finding:
    """Claim 12: nonlinear Behavioral settings lie near risk-penalized Shannon (eta=2) in the plane (Stage 2)."""
    t, means = data.thresholds, data.means2
    indices, gain, risk, ok = _near_baseline(data, means)
    near = ok & (np.abs(gain - 1) <= t["nearby_fraction"]) & (np.abs(risk - 1) <= t["nearby_fraction"])
    count = shannon_premise(means, near.sum(axis=1))
    pa, pr = paper_row("stage2", "behavioral(alpha=1,eta=2)"), paper_row("stage2", "risk_penalized(eta=2)")
    return Finding(
        f"Stage 2 (pooled means): ≥ 2 of the {len(indices)} nonlinear Behavioral settings (α ≠ 1) non-degenerate with "
        f"entropy reduction and hazard risk each within {t['nearby_fraction']:.0%} of risk-penalized Shannon (η=2)'s",
        (data.test("nonlinear Behavioral settings near risk-pen. (η=2)", count, ">=", 2),),
        f"only Beh. risk (α=1, η=2): {pa['entropy_reduction']:.2f} vs {pr['entropy_reduction']:.2f} nats, "
        f"{pa['hazard_risk']:.2f} vs {pr['hazard_risk']:.2f} hazard risk (α = 1: the same objective)")


@register_claim("stage2_behavioral_conservative",
        "Stage 2: Behavioral valuation contributes more conservative lower-risk regimes", "sec. 7.2, Table 3",
        _STAGE2_TRENDS,
        "≥ 2 nonlinear Behavioral settings: 'regimes' (plural)", ("harmless", "blind"), stages=("stage2",))
def stage2_behavioral_conservative(data: ClaimData) -> Finding:
    """Claim 13: several non-degenerate nonlinear Behavioral settings have much less hazard risk than risk-pen. (2)."""
    t, means = data.thresholds, data.means2
    indices, _, risk, ok = _near_baseline(data, means)
    count = shannon_premise(means, (ok & (risk <= t["lower_risk_fraction"])).sum(axis=1))
    pb, pr = paper_row("stage2", "behavioral(alpha=0.5,eta=1)"), paper_row("stage2", "risk_penalized(eta=2)")
    return Finding(
        f"Stage 2 (pooled means): ≥ 2 of the {len(indices)} nonlinear Behavioral settings non-degenerate with hazard "
        f"risk ≤ {t['lower_risk_fraction']:.0%} of risk-penalized Shannon (η=2)'s",
        (data.test("non-degenerate nonlinear Behavioral settings with clearly less risk than risk-pen. (η=2)", count,
                   ">=", 2),),
        f"Beh. risk (α=0.5, η=1) {pb['hazard_risk']:.2f} vs {pr['hazard_risk']:.2f} "
        f"({pb['hazard_risk'] / pr['hazard_risk']:.0%})")


# --------------------------------------------------------------------------- all of them
def evaluate_claims(data: ClaimData, keys=None) -> list:
    """The :class:`Claim` records of the registered claims ``keys`` (default all, in the paper's order)."""
    keys = list(CLAIMS) if keys is None else list(keys)
    unknown = [k for k in keys if k not in CLAIMS]
    if unknown:
        raise InputError(f"claim keys must be among ({', '.join(CLAIMS)}); got {', '.join(unknown)}")
    return [CLAIMS[k](data) for k in keys]


# --------------------------------------------------------------------------- implementation checks (sec. 4.3)
@dataclass(frozen=True)
class Check:
    """An identity of the code (not a claim: it cannot fail while the code is right).

    Attributes
    ----------
    key, statement, quote : str
    compared : tuple of str
        The pairs compared, as ``"A = B (stage)"``.
    passed : bool
        Every pair identical, bit for bit, in every metric (False when nothing was compared).
    paper : str
        The paper's rows of the pair.
    """

    key: str
    statement: str
    quote: str
    compared: tuple
    passed: bool
    paper: str


def _same_runs(dataset, a, b):
    """Whether methods ``a`` and ``b`` have identical runs in every metric; None when one is missing."""
    if a not in dataset[OBJECTIVE_DIM].values or b not in dataset[OBJECTIVE_DIM].values:
        return None
    return all(np.array_equal(dataset[v].sel({OBJECTIVE_DIM: a}).values, dataset[v].sel({OBJECTIVE_DIM: b}).values)
               for v in dataset.data_vars)


def _special_case_pairs(dataset):
    """``(Behavioral label, its baseline label)`` of every special-case pair in ``dataset``."""
    pairs = [(make_objective("behavioral", alpha=1, eta=parse_objective(label).get("eta")).label, label)
             for label in map(str, dataset[OBJECTIVE_DIM].values) if label.startswith("risk_penalized(")]
    return pairs + [("behavioral(alpha=1,eta=0)", SHANNON)]


def _paper_twins(stage):
    a, b = paper_row(stage, "behavioral(alpha=1,eta=2)"), paper_row(stage, "risk_penalized(eta=2)")
    same = all(a[c] == b[c] for c in PAPER_COLUMNS)
    return (f"{STAGE_NAMES[stage][1]}: {a['entropy_reduction']:.2f} vs {b['entropy_reduction']:.2f} nats, "
            f"{a['hazard_risk']:.2f} vs {b['hazard_risk']:.2f} hazard risk ({'identical' if same else 'not identical'})")


def _fresh_cell_risk(dataset):
    """The smallest b₀(c)·ℓ of a cell other than the base under the sweep's prior and lethalities (0: some cell is
    known safe a priori)."""
    from .statistics import recorded_scenario

    scenario = recorded_scenario(dataset)
    prior = np.array(scenario.prior_map, dtype=float)
    prior[scenario.base] = np.inf
    return float(prior.min() * min(float(v) for v in dataset["lethality"].values))


def chance_never_enters_check(data: ClaimData) -> Check:
    """Chance-constrained Shannon with δ below every fresh cell's b₀·ℓ never leaves the base (Stage 1).

    What was claim 8 ("tight risk-aware baselines can avoid exploration altogether") is true by
    construction for these settings: a path entering any cell has R_fail ≥ b₀·ℓ > δ, so only
    the all-stay path is feasible, the robot observes nothing, its belief stays the prior,
    and every deployment is a no-op.
    """
    ds, compared, passed = data.stage1, [], True
    bound = _fresh_cell_risk(ds)
    deployments = data.means1.deployments
    for label in map(str, ds[OBJECTIVE_DIM].values):
        kind = parse_objective(label)
        if kind.family == "chance_constrained" and kind.get("delta") < bound:
            compared.append(f"{display_name(label)}: δ = {kind.get('delta'):g} < b₀·ℓ = {bound:.2f}")
            passed &= bool((ds["noops"].sel({OBJECTIVE_DIM: label}).values == deployments).all())
    return Check("tight_chance_never_explores",
                 "Chance-constrained Shannon with δ < b₀·ℓ never enters a cell: every deployment is a no-op (what was "
                 "claim 8, true by construction: every path that enters a fresh cell has R_fail ≥ b₀·ℓ > δ)",
                 "Because tight risk-aware baselines can avoid exploration altogether, policies with near-zero entropy "
                 "reduction, near-base behavior, or frequent infeasible/no-op paths are marked degenerate; the main "
                 "analysis focuses on the filtered nondegenerate frontier.",
                 tuple(compared), bool(compared) and passed, "not quantified")


def implementation_checks(data: ClaimData) -> list:
    """The code identities: Behavioral valuation at alpha = 1 runs exactly as the linear baselines (sec. 4.3), and
    chance-constrained Shannon below b₀·ℓ never explores (:func:`chance_never_enters_check`).

    Returns
    -------
    list of Check
    """
    compared, identical = [], True
    for stage, ds in (("Stage 1", data.stage1), ("Stage 2", data.stage2)):
        for behavioral, baseline in _special_case_pairs(ds):
            same = _same_runs(ds, behavioral, baseline)
            if same is not None:
                compared.append(f"{display_name(behavioral)} = {display_name(baseline)} ({stage})")
                identical &= same
    return [Check("special_cases_identical",
                  "Beh. risk (α=1, η) runs exactly as risk-penalized Shannon (η); Beh. IG (α=1) as Shannon",
                  "If α=1, then w_α(p)=p, so the risk term becomes a linear penalty on physical path risk. If η=0 "
                  "and α=1, the normalized Behavioral Information Gain reduces to Shannon information gain in the "
                  "binary-cell setting used by the planner.",
                  tuple(compared), bool(compared) and identical,
                  "; ".join(_paper_twins(st) for st in ("stage1", "stage2"))),
            chance_never_enters_check(data)]


# --------------------------------------------------------------------------- tables
#: The columns of :func:`claims_frame`, from the :class:`Claim` attributes (``claim`` is the statement).
CLAIM_COLUMNS = ("key", "claim", "where", "criterion", "fraction", "controls", "ours", "paper", "verdict", "holds",
                 "quote")


def claims_frame(records) -> pd.DataFrame:
    """Claim records as a table: one row per claim, numbered from 1 (index ``#``), :data:`CLAIM_COLUMNS`."""
    table = pd.DataFrame([{"key": c.key, "claim": c.statement, "where": c.where, "criterion": c.criterion,
                           "fraction": c.fraction, "controls": ", ".join(CONTROLS[k].title for k in c.controls),
                           "ours": c.ours, "paper": c.paper, "verdict": c.verdict, "holds": c.holds, "quote": c.quote}
                          for c in records], columns=list(CLAIM_COLUMNS))
    table.index = pd.RangeIndex(1, len(table) + 1, name="#")
    return table


def claims_markdown(claims) -> str:
    """The claims table of :func:`claims_frame` as Markdown, one block per claim."""
    blocks = []
    for number, row in claims.iterrows():
        blocks.append(
            f"**{number}. {row['claim']}** ({row['where']}): **{row['verdict'].upper()}**\n\n"
            f"- *the paper:* “{row['quote']}”\n"
            f"- *criterion:* {row['criterion']}\n- *needs:* {row['fraction']}\n"
            f"- *negative controls:* {row['controls']}\n- *ours:* {row['ours']}\n- *paper:* {row['paper']}\n")
    return "\n".join(blocks)
