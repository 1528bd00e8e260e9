"""Worlds: exact hazard counts, protected cells, seeding, and each structure's shape."""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest

import hazardval as hv

STRUCTURES = ("clustered", "frontier", "uniform", "gradient")


def manhattan(n, base):
    rows, cols = np.indices((n, n))
    return np.abs(rows - base[0]) + np.abs(cols - base[1])


def protected(n, base):
    r, c = base
    cells = [(r, c), (r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)]
    return [(i, j) for i, j in cells if 0 <= i < n and 0 <= j < n]


SCENARIOS = [
    dict(),
    dict(grid_size=7, density=0.3),
    dict(grid_size=9, base=(0, 0), density=0.2),
    dict(grid_size=8, base=(7, 3)),  # even grid, base on an edge
    dict(grid_size=5, density=0.8),  # every admissible cell (25 - 5 = 20)
    dict(grid_size=12, density=0.5, cluster_sigma=0.5),  # most weights ~0: the floor keeps counts exact
    dict(grid_size=3, density=4 / 9),  # the 4 corners
    dict(grid_size=15, density=0.0),
]


@pytest.mark.parametrize("structure", STRUCTURES)
@pytest.mark.parametrize("changes", SCENARIOS, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()) or "default")
def test_exact_count_and_protected_cells(structure, changes):
    scenario = hv.Scenario(structure=structure, **changes)
    n = scenario.grid_size
    expected = round(scenario.density * n * n)
    assert scenario.n_hazards == expected
    for seed in range(12):
        world = hv.make_world(scenario, seed)
        assert world.hazards.shape == (n, n) and world.hazards.dtype == bool
        assert world.hazards.sum() == expected
        for cell in protected(n, scenario.base):
            assert not world.hazards[cell]
            assert world.weights[cell] == 0.0
        assert world.base == scenario.base
        # every admissible cell may hold a hazard
        mask = np.ones((n, n), dtype=bool)
        for cell in protected(n, scenario.base):
            mask[cell] = False
        assert np.all(world.weights[mask] > 0.0)


@pytest.mark.jit_subset
def test_exact_count_tiny():
    for structure in STRUCTURES:
        scenario = hv.Scenario(grid_size=4, density=0.5, structure=structure)
        for seed in range(3):
            world = hv.make_world(scenario, seed)
            assert world.hazards.sum() == 8
            for cell in protected(4, scenario.base):
                assert not world.hazards[cell]
    full = hv.Scenario(grid_size=3, density=4 / 9, structure="uniform")
    assert hv.make_world(full, 0).hazards.tolist() == [[True, False, True], [False, False, False], [True, False, True]]


def test_centre_base_default():
    assert hv.Scenario().base == (7, 7)
    assert hv.Scenario(grid_size=8).base == (4, 4)
    assert hv.Scenario(base=[2, 3]).base == (2, 3)
    assert hv.Scenario(grid_size=9).replace(density=0.2).base == (4, 4)


def test_replace_grid_size_keeps_the_default_centre_base():
    assert hv.Scenario().replace(grid_size=9).base == hv.Scenario(grid_size=9).base == (4, 4)
    assert hv.Scenario().replace(grid_size=5).base == (2, 2)


@pytest.mark.parametrize("structure", STRUCTURES)
def test_seeded_determinism_and_variety(structure):
    scenario = hv.Scenario(structure=structure)
    worlds = [hv.make_world(scenario, seed) for seed in range(10)]
    again = [hv.make_world(scenario, seed) for seed in range(10)]
    for a, b in zip(worlds, again):
        assert np.array_equal(a.hazards, b.hazards)
        assert np.array_equal(a.weights, b.weights)
    maps = {w.hazards.tobytes() for w in worlds}
    assert len(maps) == 10  # different seeds give different worlds


def test_world_ignores_non_world_parameters_and_follows_world_ones():
    scenario = hv.Scenario(structure="clustered")
    same = scenario.replace(lethality=0.9, p_tp=0.8, p_fp=0.1, malfunction=0.2, horizon=3, deployments=7,
                            connectivity=8, prior=0.3)
    for seed in range(5):
        assert np.array_equal(hv.make_world(scenario, seed).hazards, hv.make_world(same, seed).hazards)
    for changes in (dict(structure="frontier"), dict(density=0.2), dict(cluster_sigma=2.5), dict(n_clusters=4)):
        other = scenario.replace(**changes)
        assert any(not np.array_equal(hv.make_world(scenario, s).hazards, hv.make_world(other, s).hazards)
                   for s in range(5)), changes


def test_world_lethality_map():
    lethality = np.linspace(0, 1, 49).reshape(7, 7)
    world = hv.make_world(hv.Scenario(grid_size=7, lethality=lethality), 0)
    assert np.array_equal(world.lethality, lethality)
    assert np.all(hv.make_world(hv.Scenario(grid_size=7), 0).lethality == 0.7)


# ----------------------------------------------------------------------------- weights, closed forms
def _admissible(n, base):
    mask = np.ones((n, n), dtype=bool)
    for cell in protected(n, base):
        mask[cell] = False
    return mask


@pytest.mark.parametrize("base", [None, (0, 0), (2, 9)])
def test_uniform_and_gradient_weights(base):
    for power in (0.0, 1.0, 2.0):
        scenario = hv.Scenario(grid_size=11, base=base, structure="gradient", gradient_power=power)
        mask = _admissible(11, scenario.base)
        weights = hv.make_world(scenario, 0).weights
        distance = manhattan(11, scenario.base).astype(float)
        np.testing.assert_allclose(weights[mask], distance[mask] ** power, rtol=1e-12)
    weights = hv.make_world(hv.Scenario(grid_size=11, base=base, structure="uniform"), 0).weights
    mask = _admissible(11, hv.Scenario(grid_size=11, base=base).base)
    assert np.all(weights[mask] == weights[mask][0]) and np.all(weights[~mask] == 0)


def test_frontier_weights_band():
    """A Gaussian band in Manhattan distance around the radius, checked against the
    standard library's normal density and the parabola of the log-weights (vertex at the
    radius, curvature -1 / width^2), not against a retyped formula."""
    for radius, width in ((None, 1.0), (3.0, 0.5), (6.0, 2.0)):
        scenario = hv.Scenario(grid_size=13, structure="frontier", frontier_radius=radius, frontier_width=width)
        band = statistics.NormalDist(mu=13 / 2 if radius is None else radius, sigma=width)
        mask = _admissible(13, scenario.base)
        weights = hv.make_world(scenario, 0).weights
        distance = manhattan(13, scenario.base)
        on_band = []
        for d in np.unique(distance[mask]):
            at_d = weights[mask & (distance == d)]
            assert np.all(at_d == at_d[0]), d  # the weight depends on the distance only
            relative = band.pdf(float(d)) / band.pdf(band.mean)  # 1 at the radius
            if relative > 1e-9:
                assert at_d[0] == pytest.approx(relative, rel=1e-9), (radius, width, d)
                on_band.append((float(d), math.log(at_d[0])))
            else:
                assert 0.0 < at_d[0] <= 1e-9, (radius, width, d)  # far cells keep a tiny positive weight
        d, log_weight = np.array(on_band).T
        curvature, slope, _ = np.polyfit(d, log_weight, 2)
        assert curvature == pytest.approx(-1 / (2 * width**2), rel=1e-6)
        assert -slope / (2 * curvature) == pytest.approx(band.mean, rel=1e-6)
        assert np.all(weights[~mask] == 0.0)


def test_clustered_weights_are_gaussian_blobs():
    """With one cluster the weight map is exp(-|x - centre|^2 / (2 sigma^2)) for some centre cell."""
    n, sigma = 9, 1.5
    rows, cols = np.indices((n, n))
    centres = set()
    for seed in range(30):
        scenario = hv.Scenario(grid_size=n, structure="clustered", n_clusters=1, cluster_sigma=sigma)
        weights = hv.make_world(scenario, seed).weights
        mask = _admissible(n, scenario.base)
        matches = []
        for cr in range(n):
            for cc in range(n):
                blob = np.exp(-((rows - cr) ** 2 + (cols - cc) ** 2) / (2 * sigma**2))
                blob = np.maximum(blob, 1e-12)
                if np.allclose(weights[mask], blob[mask], rtol=1e-9, atol=0):
                    matches.append((cr, cc))
        assert len(matches) == 1, seed
        centres.add(matches[0])
    assert len(centres) >= 15  # centres drawn over the grid


# ----------------------------------------------------------------------------- the sampler
def test_single_hazard_frequencies_follow_weights():
    """One hazard drawn with weights w: P(cell) = w / sum(w) (chi-square check over seeds)."""
    scenario = hv.Scenario(grid_size=5, structure="gradient", density=0.04)
    assert scenario.n_hazards == 1
    seeds = 6000
    counts = np.zeros((5, 5))
    for seed in range(seeds):
        counts += hv.make_world(scenario, seed).hazards
    weights = manhattan(5, scenario.base).astype(float)
    mask = _admissible(5, scenario.base)
    expected = seeds * weights[mask] / weights[mask].sum()
    chi2 = float((((counts[mask] - expected) ** 2) / expected).sum())
    df = mask.sum() - 1
    assert chi2 < df + 6 * math.sqrt(2 * df), chi2
    assert counts[~mask].sum() == 0


def test_uniform_marginals():
    scenario = hv.Scenario(grid_size=5, structure="uniform", density=0.2)
    seeds = 3000
    counts = sum(hv.make_world(scenario, seed).hazards.astype(int) for seed in range(seeds))
    mask = _admissible(5, scenario.base)
    p = 5 / mask.sum()
    sd = math.sqrt(seeds * p * (1 - p))
    assert np.all(np.abs(counts[mask] - seeds * p) < 5 * sd)


# ----------------------------------------------------------------------------- structures, qualitatively
def _stats(structure, seeds=150, **changes):
    scenario = hv.Scenario(structure=structure, **changes)
    n = scenario.grid_size
    distance = manhattan(n, scenario.base)
    mean_distance, band, nearest = [], [], []
    for seed in range(seeds):
        hazards = hv.make_world(scenario, seed).hazards
        d = distance[hazards]
        mean_distance.append(d.mean())
        band.append(np.mean(np.abs(d - scenario.effective_frontier_radius) <= 2))
        cells = np.argwhere(hazards)
        pair = np.abs(cells[:, None, :] - cells[None, :, :]).sum(-1) + 10**6 * np.eye(len(cells))
        nearest.append(pair.min(axis=1).mean())
    return np.mean(mean_distance), np.mean(band), np.mean(nearest)


def test_structures_have_their_shape():
    uniform = _stats("uniform")
    gradient = _stats("gradient")
    frontier = _stats("frontier")
    clustered = _stats("clustered")
    # gradient: deeper is more dangerous
    assert gradient[0] > uniform[0] + 0.5
    # frontier: hazards concentrated near Manhattan distance n / 2 from the base
    assert frontier[1] > 0.85 and uniform[1] < 0.65
    # clustered: hazards sit close together
    assert clustered[2] < uniform[2] - 0.5
    # a steeper gradient pushes hazards further out
    assert _stats("gradient", gradient_power=3.0)[0] > gradient[0] + 0.3


def test_equal_scenarios_share_their_random_keys():
    # 1 and 1.0, a scalar and the equal constant map, None and the resolved frontier radius.
    reference = hv.Scenario(lethality=1.0, density=0.1, prior=0.5)
    n = reference.grid_size
    same = [
        hv.Scenario(lethality=1, density=0.1, prior=0.5),
        hv.Scenario(lethality=np.ones((n, n)), density=0.1, prior=np.full((n, n), 0.5)),
        hv.Scenario(lethality=1.0, density=0.1, prior=0.5, frontier_radius=n / 2),
    ]
    for scenario in same:
        assert scenario.execution_key(3) == reference.execution_key(3)
        assert scenario.world_key(3) == reference.world_key(3)
    different_map = np.ones((n, n))
    different_map[0, 0] = 0.5
    assert hv.Scenario(lethality=different_map).execution_key(3) != reference.execution_key(3)
    assert hv.Scenario(lethality=0.9).world_key(3) == hv.Scenario(lethality=0.7).world_key(3)
