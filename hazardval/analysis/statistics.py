"""Statistics of sweep datasets: means with stratified bootstrap intervals, scenario and pooled means.

Also the small readers of a sweep the other analysis modules share (its objectives, its
number of scenarios, the scenario parameters it records); each raises
:class:`~hazardval.InputError` when the dataset lacks what it reads.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numba import njit

from ..errors import InputError
from ..experiments.cost import BOOTSTRAP_BLOCK_BYTES, BOOTSTRAP_WHOLE_BYTES
from ..experiments.schema import OBJECTIVE_DIM, SCENARIO_DIMS, scenario_parameters
from ..experiments.stages import SCENARIO_KEYS
from ..model.objectives import parse_objective
from ..model.scenario import READINGS, Scenario
from ..model.validation import check_int, check_real
from ..paper import COLUMN_TITLES, PAPER_COLUMNS, display_name


def objective_labels(dataset, objectives=None) -> list:
    """Canonical labels of ``objectives`` (default: every objective of ``dataset``, in its order).

    Raises when a requested objective is not in the dataset.
    """
    available = list(dataset[OBJECTIVE_DIM].values)
    if objectives is None:
        return available
    labels = [parse_objective(m).label for m in objectives]
    missing = [m for m in labels if m not in available]
    if missing:
        raise InputError(f"objectives must be in the dataset; missing {', '.join(missing)}")
    return labels


def n_scenarios(dataset) -> int:
    """Number of scenarios of a sweep (structures x densities x lethalities)."""
    return int(np.prod([dataset.sizes[d] for d in SCENARIO_DIMS]))


def recorded_parameters(dataset, *required) -> dict:
    """The shared scenario parameters a sweep records (``attrs['scenario_parameters']``).

    Parameters
    ----------
    dataset : xarray.Dataset
    *required : str
        Parameters that must be among them.

    Raises
    ------
    InputError
        The dataset records no parameters, or not one of ``required``.
    """
    if "scenario_parameters" not in dataset.attrs:
        raise InputError("dataset must record its scenario parameters (attrs['scenario_parameters'], as a sweep "
                             "writes them)")
    params = scenario_parameters(dataset)
    missing = [name for name in required if name not in params]
    if missing:
        raise InputError(f"dataset must record the scenario parameter(s) {', '.join(missing)} in "
                             "attrs['scenario_parameters']")
    return params


def recorded_scenario(dataset) -> Scenario:
    """The :class:`~hazardval.Scenario` of a sweep's shared settings.

    Built from the recorded parameters; every model setting must be recorded (none falls
    back to a default). A reading of :data:`hazardval.model.scenario.READINGS` a dataset
    does not record is at its default: datasets written before the readings existed ran
    them so (which is also why the random keys leave default readings out). The facets
    (structure, density, lethality) are the Scenario defaults; the dataset's coordinates
    hold the swept ones.
    """
    params = recorded_parameters(dataset, *(name for name in SCENARIO_KEYS if name not in READINGS))
    params = {**{name: default for name, (default, _) in READINGS.items()}, **params}
    unknown = sorted(set(params) - set(SCENARIO_KEYS))
    if unknown:
        raise InputError(f"dataset's scenario parameters must be Scenario settings ({', '.join(SCENARIO_KEYS)}); "
                             f"got {', '.join(unknown)}")
    return Scenario(**params)


def run_values(dataset, metric, label) -> np.ndarray:
    """One objective's runs of ``metric`` as a ``(scenario, seed)`` array, scenarios in dataset order."""
    data = dataset[metric].sel({OBJECTIVE_DIM: label})
    data = data.transpose(*SCENARIO_DIMS, "seed").values
    return data.reshape(-1, data.shape[-1])


def seed_resample_counts(n_boot, n_scenarios_, n_seeds, seed):
    """``counts[b, s * n_seeds + k]``: how often resample ``b`` drew seed ``k`` of scenario ``s``."""
    draws = np.random.default_rng(seed).integers(0, n_seeds, size=(n_boot, n_scenarios_, n_seeds))
    flat = ((np.arange(n_boot)[:, None, None] * n_scenarios_ + np.arange(n_scenarios_)[None, :, None]) * n_seeds
            + draws)
    return np.bincount(flat.ravel(), minlength=n_boot * n_scenarios_ * n_seeds).reshape(n_boot, -1).astype(float)


def _resampled_means(values, n_boot, n_scenarios_, n_seeds, seed, block_bytes=BOOTSTRAP_BLOCK_BYTES):
    """``(n_boot, columns)`` means of the stratified resamples of ``values`` (rows: scenario-major runs).

    Designs of at most ``BOOTSTRAP_WHOLE_BYTES`` of counts use the whole count matrix (the
    matrix product of earlier versions, bit for bit); larger ones stream the same draws in
    blocks and sum each resample in a fixed order, so their result does not depend on
    ``block_bytes`` (a BLAS product of a block of rows would: its summation order changes with
    the block's shape, which is why the larger ones cannot keep the earlier bits).
    """
    runs = n_scenarios_ * n_seeds
    if n_boot * runs * 8 <= BOOTSTRAP_WHOLE_BYTES:  # (Stage 2 at 50 seeds, 2,000 resamples: 28 MiB)
        return (seed_resample_counts(n_boot, n_scenarios_, n_seeds, seed) @ values) / runs
    return _streamed_means(values, n_boot, n_scenarios_, n_seeds, seed, block_bytes)


def _streamed_means(values, n_boot, n_scenarios_, n_seeds, seed, block_bytes):
    """The resampled means drawn ``block`` resamples at a time: the draws are those of one
    ``integers(0, n_seeds, size=(n_boot, n_scenarios_, n_seeds))`` call (the generator's stream
    does not depend on how it is cut), each resample summed run by run in draw order."""
    rng = np.random.default_rng(seed)
    block = max(1, block_bytes // (n_scenarios_ * n_seeds * 8))
    values = np.ascontiguousarray(values, dtype=np.float64)
    sums = np.empty((n_boot, values.shape[1]))
    for start in range(0, n_boot, block):
        draws = rng.integers(0, n_seeds, size=(min(block, n_boot - start), n_scenarios_, n_seeds))
        _draw_sums(draws, values, sums[start:start + len(draws)])
    return sums / (n_scenarios_ * n_seeds)


@njit(cache=True)
def _draw_sums(draws, values, out):
    """``out[b] = sum over (s, k) of values[s * n_seeds + draws[b, s, k]]``, in that order."""
    n_seeds = draws.shape[2]
    for b in range(draws.shape[0]):
        out[b, :] = 0.0
        for s in range(draws.shape[1]):
            for k in range(n_seeds):
                row = s * n_seeds + draws[b, s, k]
                for j in range(values.shape[1]):
                    out[b, j] += values[row, j]


def aggregate(dataset, objectives=None, metrics=PAPER_COLUMNS, *, confidence=0.95, n_boot=2000, seed=0):
    """Means over all runs (scenarios x seeds) per objective with bootstrap confidence intervals.

    The interval is a stratified percentile bootstrap: a sweep is a fixed design of
    scenarios (Stage 2: 36) with the same seeds in each, so every resample draws, within
    each scenario independently, as many seeds as it has, with replacement, and averages
    all the drawn runs. Differences between scenarios are part of the design, not
    sampling noise, and do not widen the interval; only the seed-to-seed variation within
    scenarios does. The same resamples (drawn from ``numpy.random.default_rng(seed)``)
    serve every objective and metric, so the objectives' intervals share their luck like the
    runs do (common random numbers). Memory stays bounded whatever the number of seeds: a
    design of more than 32 MiB of resample counts draws its resamples in blocks (the same
    draws) and sums each in a fixed order, independent of the block size.

    Parameters
    ----------
    dataset : xarray.Dataset
        A sweep dataset.
    objectives : list of str, optional
        Objective labels (default: all, in dataset order).
    metrics : sequence of str
        Columns, in order (default: the paper's).
    confidence : float, default 0.95
        Level of the percentile bootstrap interval.
    n_boot : int, default 2000
        Bootstrap resamples (of seeds within each scenario, see above).
    seed : int, default 0
        Seed of the resampling.

    Returns
    -------
    pandas.DataFrame
        Index: objective labels; columns: ``(metric, 'mean' | 'low' | 'high')``.
    """
    confidence = check_real("confidence", confidence, low=0.0, high=1.0, low_open=True, high_open=True)
    n_boot = check_int("n_boot", n_boot, low=1)
    labels = objective_labels(dataset, objectives)
    metrics = list(metrics)
    for metric in metrics:
        if metric not in dataset:
            raise InputError(f"metrics must be variables of the dataset; got {metric!r}")
    scenarios, n_seeds = n_scenarios(dataset), dataset.sizes["seed"]
    columns = [(label, metric) for label in labels for metric in metrics]
    values = np.column_stack([run_values(dataset, metric, label).ravel() for label, metric in columns])
    boot = _resampled_means(values, n_boot, scenarios, n_seeds, seed)  # (n_boot, column)
    tail = (1 - confidence) / 2
    low, high = np.quantile(boot, [tail, 1 - tail], axis=0)
    rows = {label: {} for label in labels}
    for j, (label, metric) in enumerate(columns):
        rows[label][(metric, "mean")] = values[:, j].mean()
        rows[label][(metric, "low")] = low[j]
        rows[label][(metric, "high")] = high[j]
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.columns = pd.MultiIndex.from_tuples(table.columns, names=["metric", "statistic"])
    table.index.name = "objective"
    return table


def format_table(table, digits=2):
    """A display table: one ``mean [low, high]`` string per metric, paper column titles."""
    out = pd.DataFrame(index=[display_name(m) for m in table.index])
    for metric in table.columns.get_level_values(0).unique():
        cols = table[metric]
        out[COLUMN_TITLES.get(metric, metric)] = [
            f"{m:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]" for m, lo, hi in zip(cols["mean"], cols["low"], cols["high"])
        ]
    out.index.name = "Method"
    return out


def scenario_means(dataset):
    """Means over seeds: one value per (scenario, objective)."""
    return dataset.mean("seed", keep_attrs=True)


def pooled(dataset):
    """Means over all runs (every scenario and seed) as a one-scenario, one-seed dataset.

    The analysis functions (:func:`~hazardval.analysis.degenerate`,
    :func:`~hazardval.analysis.frontier_membership`) then apply to the pooled means.
    """
    dims = (*SCENARIO_DIMS, "seed")
    means = dataset.mean(dims, keep_attrs=True)
    return means.expand_dims(structure=["pooled"], density=[np.nan], lethality=[np.nan], seed=[0]).transpose(
        *SCENARIO_DIMS, OBJECTIVE_DIM, "seed")
