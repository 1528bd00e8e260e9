"""What the data would look like if valuation did not matter: the claims' null models and data-level controls.

Three transformations of a sweep's runs, each applied to both stages of a
:class:`~hazardval.analysis.claims.ClaimData` (:func:`identical_objectives`,
:func:`relabeled`, :func:`seed_shuffled`):

* **identical objectives**: every objective's runs replaced by Shannon's, so that all policies
  are the same; a claim about the set of operating points (``null="identical"``) must fail
  there outright, and every other claim too;
* **relabelings**: the objective axis permuted at random, the same permutation for every
  metric, scenario and seed (each stage its own); a claim about *which* objective does what
  (``null="relabel"``) must hold in few of them. Its p-value is
  ``(1 + #{relabelings whose estimates clear every margin}) / (1 + n)`` over ``n`` relabelings
  drawn from ``numpy.random.default_rng(seed)`` (Monte Carlo: the exact test would enumerate
  68! orders), decided with Holm's step-down rule over the claims (:func:`holm`);
* **seed shuffle**: within each scenario, each objective's seeds permuted independently, which
  keeps every mean and breaks the common random numbers (the same world and luck for every
  objective): a claim whose interval rests on the pairing turns undecidable, and a claim about
  paired runs (the Fig. 4 case) fails.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.validation import check_int, check_real
from .claims import CLAIMS, PREMISE_ABSENT, ClaimData, MissingObjective, evaluate_claims

#: The null models' defaults: relabelings drawn, the generator's seed, the family-wise level. 499 relabelings
#: give p-values down to 1/500 = 0.002, so Holm can reject up to 25 claims that no relabeling matches at 0.05.
NULL_DEFAULTS = {"n_relabelings": 499, "seed": 0, "alpha": 0.05}


def _both(data: ClaimData, transform1, transform2, *, rows=None) -> ClaimData:
    return data.replaced(data.means1.transformed(transform1, rows=rows), data.means2.transformed(transform2, rows=rows))


def identical_objectives(data: ClaimData) -> ClaimData:
    """``data`` with every objective's runs replaced by Shannon's, in both stages (all bootstrap rows kept)."""
    def shannon(means):
        column = [means.index("shannon")] * len(means.labels)
        return lambda values: values[..., column]

    return _both(data, shannon(data.means1), shannon(data.means2))


def relabeled(data: ClaimData, rng, *, rows=slice(0, 1)) -> ClaimData:
    """``data`` with each stage's objective axis permuted by ``rng`` (default: the data row only, no resamples)."""
    order1, order2 = rng.permutation(len(data.means1.labels)), rng.permutation(len(data.means2.labels))
    return _both(data, lambda values: values[..., order1], lambda values: values[..., order2], rows=rows)


def _shuffle_seeds(values, orders):
    scenarios, seeds, methods = values.shape
    return values[np.arange(scenarios)[:, None, None], orders, np.arange(methods)[None, None, :]]


def seed_shuffled(data: ClaimData, rng) -> ClaimData:
    """``data`` with each objective's seeds permuted independently within each scenario (means kept, pairing broken)."""
    def orders(means):
        scenarios, seeds, methods = next(iter(means.runs.values())).shape
        keys = rng.random((scenarios, seeds, methods))
        found = np.argsort(keys, axis=1)
        return lambda values: _shuffle_seeds(values, found)

    return _both(data, orders(data.means1), orders(data.means2))


def relabeling_counts(data: ClaimData, n_relabelings=NULL_DEFAULTS["n_relabelings"],
                      seed=NULL_DEFAULTS["seed"]) -> dict:
    """For each claim, in how many of ``n_relabelings`` random relabelings its estimates clear every margin.

    Parameters
    ----------
    data : ClaimData
    n_relabelings : int
        Relabelings drawn (each stage permuted independently).
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    dict
        ``{claim key: count}``.
    """
    n_relabelings = check_int("n_relabelings", n_relabelings, low=1)
    rng = np.random.default_rng(check_int("seed", seed, low=0))
    counts = dict.fromkeys(CLAIMS, 0)
    for _ in range(n_relabelings):
        for claim in evaluate_claims(relabeled(data, rng)):
            counts[claim.key] += claim.clears is True
    return counts


def p_value(count, n_relabelings) -> float:
    """The Monte-Carlo permutation p-value ``(1 + count) / (1 + n)`` (never 0)."""
    return (1 + count) / (1 + n_relabelings)


def holm(p_values: dict, alpha=NULL_DEFAULTS["alpha"]) -> dict:
    """Holm's step-down rule: ``{key: (adjusted p, rejected)}`` at family-wise level ``alpha``.

    The smallest p-value is compared with ``alpha / m``, the next with ``alpha / (m - 1)``,
    and so on until one is not below its bound; the adjusted p-value is
    ``max_{j <= i} min(1, (m - j) p_(j))`` (0-based ``j``).
    """
    alpha = check_real("alpha", alpha, low=0.0, high=1.0, low_open=True, high_open=True)
    order = sorted(p_values, key=lambda k: (p_values[k], k))
    m, running, out = len(order), 0.0, {}
    for rank, key in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p_values[key]))
        out[key] = (running, running <= alpha)
    return out


@dataclass(frozen=True)
class NullResult:
    """One claim against its null model.

    Attributes
    ----------
    key : str
    null : str
        ``"relabel"`` or ``"identical"`` (:data:`~hazardval.analysis.claims.NULL_MODELS`).
    relabelings_clearing : int
        Relabelings whose estimates clear every margin.
    n_relabelings : int
    p_value : float
        The permutation p-value (for a claim about the set, reported but not used: its null is
        the identical control).
    adjusted_p : float
        Holm-adjusted over the claims with the relabeling null (NaN for the others).
    identical_verdict : str
        The claim's verdict when every objective's runs are Shannon's.
    beats_null : bool
        Relabeling null: Holm rejects it; identical null: the claim does not hold there.
    """

    key: str
    null: str
    relabelings_clearing: int
    n_relabelings: int
    p_value: float
    adjusted_p: float
    identical_verdict: str
    beats_null: bool


def null_results(data: ClaimData, *, n_relabelings=NULL_DEFAULTS["n_relabelings"], seed=NULL_DEFAULTS["seed"],
                 alpha=NULL_DEFAULTS["alpha"]) -> dict:
    """Every claim of ``data`` against its null model: ``{key: NullResult}`` in the claims' order."""
    records = evaluate_claims(data)
    try:
        identical = {c.key: c.verdict for c in evaluate_claims(identical_objectives(data))}
    except MissingObjective:  # no Shannon to copy: the control's premise is absent
        identical = {c.key: PREMISE_ABSENT for c in records}
    counts = relabeling_counts(data, n_relabelings, seed)
    p = {c.key: p_value(counts[c.key], n_relabelings) for c in records}
    adjusted = holm({c.key: p[c.key] for c in records if c.null == "relabel"}, alpha)
    out = {}
    for c in records:
        adj, rejected = adjusted.get(c.key, (float("nan"), False))
        beats = rejected if c.null == "relabel" else identical[c.key] == "does not hold"
        out[c.key] = NullResult(c.key, c.null, counts[c.key], n_relabelings, p[c.key], adj, identical[c.key], beats)
    return out
