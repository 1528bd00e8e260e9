"""Entropies, Prelec weighting, Bayes update, information gains and path risks.

Closed forms and hand computations first, then the package against the naive
reference of ``tests/naive.py`` on random inputs.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hazardval as hv

import naive

ALPHAS = (0.3, 0.5, 0.65, 0.8, 1.0, 1.25, 1.5, 2.0)

probabilities = st.one_of(
    st.sampled_from([0.0, 1.0, 0.5, 1e-12, 1 - 1e-12, 0.05, 0.95]),
    st.floats(0.0, 1.0, allow_nan=False),
)
alphas = st.one_of(st.sampled_from(ALPHAS), st.floats(0.1, 4.0))
betas = st.one_of(st.just(1.0), st.floats(0.2, 4.0))


@st.composite
def sensors(draw):
    p_fp = draw(st.floats(0.0, 0.45))
    p_tp = draw(st.floats(min(p_fp + 0.05, 1.0), 1.0))
    return p_tp, p_fp


# ----------------------------------------------------------------------------- entropy
@pytest.mark.jit_subset
def test_shannon_entropy_closed_forms():
    assert hv.shannon_entropy(0.5) == pytest.approx(math.log(2), abs=1e-15)
    assert hv.shannon_entropy(0.0) == 0.0
    assert hv.shannon_entropy(1.0) == 0.0
    # H(1/4) = log 4 - (3/4) log 3
    assert hv.shannon_entropy(0.25) == pytest.approx(math.log(4) - 0.75 * math.log(3), abs=1e-15)
    q = np.array([0.1, 0.3, 0.7, 0.9])
    np.testing.assert_allclose(hv.shannon_entropy(q), hv.shannon_entropy(1 - q), rtol=0, atol=1e-15)
    assert hv.shannon_entropy(np.zeros((2, 3))).shape == (2, 3)


@given(q=probabilities)
@settings(max_examples=150)
def test_shannon_entropy_matches_naive(q):
    assert hv.shannon_entropy(q) == pytest.approx(naive.entropy(q), abs=1e-14)


# ----------------------------------------------------------------------------- Prelec
@pytest.mark.jit_subset
@pytest.mark.parametrize("alpha", ALPHAS + (0.1, 3.0, 7.0))
def test_prelec_fixed_point_is_one_over_e(alpha):
    # (-log(1/e))^alpha = 1 for every alpha, so w(1/e) = exp(-1) at beta = 1.
    assert hv.prelec_weight(math.exp(-1.0), alpha) == pytest.approx(math.exp(-1.0), rel=1e-14)


@pytest.mark.jit_subset
@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("beta", (0.5, 1.0, 2.0))
def test_prelec_endpoints(alpha, beta):
    assert hv.prelec_weight(0.0, alpha, beta) == 0.0
    assert hv.prelec_weight(1.0, alpha, beta) == 1.0


@pytest.mark.jit_subset
def test_prelec_hand_values():
    # w_{2,1}(e^-2) = exp(-(2)^2) = e^-4 ; w_{0.5,1}(e^-4) = exp(-2) ; w_{1,3}(p) = p^3
    assert hv.prelec_weight(math.exp(-2.0), 2.0) == pytest.approx(math.exp(-4.0), rel=1e-13)
    assert hv.prelec_weight(math.exp(-4.0), 0.5) == pytest.approx(math.exp(-2.0), rel=1e-13)
    assert hv.prelec_weight(0.3, 1.0, 3.0) == pytest.approx(0.3**3, rel=1e-13)
    # beta moves the fixed point: w_{alpha,beta}(p*) = p* at p* = exp(-beta^(1/(1-alpha)))
    alpha, beta = 0.5, 2.0
    fixed = math.exp(-(beta ** (1.0 / (1.0 - alpha))))
    assert hv.prelec_weight(fixed, alpha, beta) == pytest.approx(fixed, rel=1e-12)


@pytest.mark.jit_subset
def test_prelec_identity_is_exact():
    p = np.random.default_rng(0).random(2000)
    p[:3] = [0.0, 1.0, 5e-324]
    out = hv.prelec_weight(p, 1.0, 1.0)
    assert np.array_equal(out, p)
    assert hv.prelec_weight(0.123456789, 1.0) == 0.123456789


def test_prelec_over_and_under_weighting():
    small, large = 0.01, 0.99
    for alpha in (0.3, 0.5, 0.8):  # overweight small, underweight large probabilities
        assert hv.prelec_weight(small, alpha) > small
        assert hv.prelec_weight(large, alpha) < large
    for alpha in (1.25, 1.5, 2.0):
        assert hv.prelec_weight(small, alpha) < small
        assert hv.prelec_weight(large, alpha) > large


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("beta", (0.5, 1.0, 2.0))
def test_prelec_monotone(alpha, beta):
    p = np.linspace(0.0, 1.0, 2001)
    w = hv.prelec_weight(p, alpha, beta)
    assert np.all(np.diff(w) >= 0.0)
    assert np.all((w >= 0.0) & (w <= 1.0))


@given(p=probabilities, alpha=alphas, beta=betas)
@settings(max_examples=200)
def test_prelec_matches_naive(p, alpha, beta):
    assert hv.prelec_weight(p, alpha, beta) == pytest.approx(naive.prelec(p, alpha, beta), rel=1e-12, abs=1e-300)


# ----------------------------------------------------------------------------- Behavioral entropy
@pytest.mark.jit_subset
def test_behavioral_entropy_equals_shannon_exactly_at_alpha_one():
    q = np.random.default_rng(1).random(3000)
    q[:4] = [0.0, 1.0, 0.5, 1e-300]
    assert np.array_equal(hv.behavioral_entropy(q, 1.0), hv.shannon_entropy(q))
    assert np.array_equal(hv.behavioral_entropy(q, 1.0, 1.0), hv.shannon_entropy(q))


@pytest.mark.parametrize("alpha", ALPHAS)
def test_behavioral_entropy_closed_forms(alpha):
    # Maximum ln 2 at q = 1/2 (equal weights), zero at certainty, symmetric at beta = 1.
    assert hv.behavioral_entropy(0.5, alpha) == pytest.approx(math.log(2), abs=1e-15)
    assert hv.behavioral_entropy(0.0, alpha) == 0.0
    assert hv.behavioral_entropy(1.0, alpha) == 0.0
    q = np.linspace(0.01, 0.99, 99)
    np.testing.assert_allclose(hv.behavioral_entropy(q, alpha), hv.behavioral_entropy(1 - q, alpha), atol=1e-14)


def test_behavioral_entropy_hand_value():
    # alpha = 2, q = e^-1: w(q) = e^-1, w(1-q) = exp(-(log(1/(1-q)))^2)
    q = math.exp(-1.0)
    wq = math.exp(-1.0)
    ws = math.exp(-(math.log(1.0 / (1.0 - q)) ** 2))
    t = wq / (wq + ws)
    expected = -t * math.log(t) - (1 - t) * math.log(1 - t)
    assert hv.behavioral_entropy(q, 2.0) == pytest.approx(expected, rel=1e-13)


@given(q=probabilities, alpha=alphas, beta=betas)
@settings(max_examples=200)
def test_behavioral_entropy_matches_naive(q, alpha, beta):
    assert hv.behavioral_entropy(q, alpha, beta) == pytest.approx(
        naive.behavioral_entropy(q, alpha, beta), abs=1e-13
    )


# ----------------------------------------------------------------------------- Bayes update
@pytest.mark.jit_subset
def test_bayes_update_hand_values():
    # b = 1/2: y = 1 -> 0.45 / 0.475 = 0.9 / 0.95 = 18/19 ; y = 0 -> 0.05 / 0.525 = 2/21
    out = hv.bayes_update(np.array([0.5, 0.5]), np.array([True, False]))
    assert out[0] == pytest.approx(0.9 / 0.95, rel=1e-15)
    assert out[0] == pytest.approx(float(Fraction(18, 19)), rel=1e-15)
    assert out[1] == pytest.approx(float(Fraction(2, 21)), rel=1e-15)
    # b = 0.2, p_tp = 0.8, p_fp = 0.1, y = 1: 0.16 / (0.16 + 0.08) = 2/3
    assert hv.bayes_update(np.array([0.2]), np.array([1]), 0.8, 0.1)[0] == pytest.approx(2 / 3, rel=1e-15)
    # certain beliefs do not move
    certain = hv.bayes_update(np.array([0.0, 0.0, 1.0, 1.0]), np.array([0, 1, 0, 1], dtype=bool))
    assert certain.tolist() == [0.0, 0.0, 1.0, 1.0]
    # a perfect sensor resolves the cell
    assert hv.bayes_update(np.array([0.3, 0.3]), np.array([1, 0]), 1.0, 0.0).tolist() == [1.0, 0.0]


def test_bayes_update_shape_and_repeated_observations():
    belief = np.full((3, 4), 0.5)
    obs = np.zeros((3, 4), dtype=bool)
    obs[1, 2] = True
    out = hv.bayes_update(belief, obs)
    assert out.shape == (3, 4)
    assert out[1, 2] == pytest.approx(18 / 19)
    # two positives: odds multiply by (0.9/0.05)^2 = 324
    twice = hv.bayes_update(out, obs)
    assert twice[1, 2] == pytest.approx(324 / 325, rel=1e-14)


@given(q=st.lists(probabilities, min_size=1, max_size=20), sensor=sensors(), data=st.data())
@settings(max_examples=100)
def test_bayes_update_matches_naive(q, sensor, data):
    p_tp, p_fp = sensor
    y = data.draw(st.lists(st.booleans(), min_size=len(q), max_size=len(q)))
    out = hv.bayes_update(np.array(q), np.array(y), p_tp, p_fp)
    expected = [naive.posterior(b, v, p_tp, p_fp) for b, v in zip(q, y)]
    np.testing.assert_allclose(out, expected, rtol=1e-13, atol=1e-300)


@given(q=probabilities, sensor=sensors())
@settings(max_examples=100)
def test_bayes_update_is_a_martingale(q, sensor):
    p_tp, p_fp = sensor
    post = hv.bayes_update(np.array([q, q]), np.array([True, False]), p_tp, p_fp)
    mean = naive.predictive(q, 1, p_tp, p_fp) * post[0] + naive.predictive(q, 0, p_tp, p_fp) * post[1]
    assert mean == pytest.approx(q, abs=1e-13)


def test_observation_probability():
    assert hv.observation_probability(np.array([0.0, 0.5, 1.0])).tolist() == pytest.approx([0.05, 0.475, 0.9])


# ----------------------------------------------------------------------------- gains
@pytest.mark.jit_subset
def test_shannon_gain_hand_value():
    # b = 1/2: ln2 - [0.475 H(18/19) + 0.525 H(2/21)]
    expected = math.log(2) - 0.475 * naive.entropy(18 / 19) - 0.525 * naive.entropy(2 / 21)
    assert hv.shannon_information_gain(0.5) == pytest.approx(expected, rel=1e-13)
    # equals the mutual information h(P(Y=1)) - E h(p(Y|Z))
    mi = naive.entropy(0.475) - 0.5 * naive.entropy(0.9) - 0.5 * naive.entropy(0.05)
    assert hv.shannon_information_gain(0.5) == pytest.approx(mi, rel=1e-13)
    # certain cells and a perfect sensor
    assert hv.shannon_information_gain(np.array([0.0, 1.0])).tolist() == [0.0, 0.0]
    assert hv.shannon_information_gain(0.3, 1.0, 0.0) == pytest.approx(naive.entropy(0.3), rel=1e-14)


@pytest.mark.jit_subset
@given(q=probabilities, sensor=sensors())
@settings(max_examples=200)
def test_shannon_gain_matches_naive_and_mutual_information(q, sensor):
    p_tp, p_fp = sensor
    gain = hv.shannon_information_gain(q, p_tp, p_fp)
    assert gain == pytest.approx(naive.cell_gain(q, p_tp, p_fp), abs=1e-13)
    assert gain == pytest.approx(naive.shannon_gain_closed_form(q, p_tp, p_fp), abs=1e-12)
    assert -1e-15 <= gain <= naive.entropy(q) + 1e-15


@pytest.mark.jit_subset
@given(q=probabilities, alpha=alphas, beta=betas, sensor=sensors())
@settings(max_examples=200)
def test_behavioral_gain_matches_naive(q, alpha, beta, sensor):
    p_tp, p_fp = sensor
    gain = hv.behavioral_information_gain(q, alpha, beta, p_tp, p_fp)
    assert gain == pytest.approx(naive.cell_gain(q, p_tp, p_fp, alpha, beta), abs=1e-12)


@pytest.mark.jit_subset
def test_behavioral_gain_equals_shannon_exactly_at_alpha_one():
    q = np.random.default_rng(2).random((6, 6))
    q[0, :3] = [0.0, 1.0, 0.5]
    for p_tp, p_fp in ((0.9, 0.05), (0.7, 0.2), (1.0, 0.0)):
        assert np.array_equal(
            hv.behavioral_information_gain(q, 1.0, 1.0, p_tp, p_fp), hv.shannon_information_gain(q, p_tp, p_fp)
        )


# ----------------------------------------------------------------------------- path information
@pytest.mark.jit_subset
def test_path_information_is_joint_expectation_hand_case():
    belief = np.array([[0.0, 0.5, 0.2], [0.9, 0.0, 0.5], [1.0, 0.3, 0.7]])
    cells = [1, 3, 5, 1, 5, 8]  # duplicates count once
    gains = hv.shannon_information_gain(belief)
    joint = naive.path_information_joint(belief, cells, 0.9, 0.05)
    assert hv.path_information(gains, cells) == pytest.approx(joint, abs=1e-13)
    assert hv.path_information(gains, []) == 0.0


@st.composite
def belief_and_cells(draw, max_cells=5):
    n = draw(st.integers(3, 5))
    belief = np.array(draw(st.lists(probabilities, min_size=n * n, max_size=n * n))).reshape(n, n)
    cells = draw(st.lists(st.integers(0, n * n - 1), min_size=0, max_size=max_cells + 2))
    return belief, cells


@pytest.mark.jit_subset
@given(case=belief_and_cells(), sensor=sensors(), behavioral=st.booleans(), alpha=alphas, beta=betas)
@settings(max_examples=60)
def test_path_information_matches_joint_enumeration(case, sensor, behavioral, alpha, beta):
    """Per-cell additivity of I_S / I_B checked against 2^k joint outcomes (eqs. shannon_ig, behavioral_ig)."""
    belief, cells = case
    if len(set(cells)) > 6:
        cells = list(dict.fromkeys(cells))[:6]
    p_tp, p_fp = sensor
    if behavioral:
        gains = hv.behavioral_information_gain(belief, alpha, beta, p_tp, p_fp)
        joint = naive.path_information_joint(belief, cells, p_tp, p_fp, alpha, beta)
    else:
        gains = hv.shannon_information_gain(belief, p_tp, p_fp)
        joint = naive.path_information_joint(belief, cells, p_tp, p_fp)
    assert hv.path_information(gains, cells) == pytest.approx(joint, abs=1e-11)


# ----------------------------------------------------------------------------- risks
@pytest.mark.jit_subset
def test_risk_hand_values():
    belief = np.array([[0.5, 0.2], [1.0, 0.0]])
    # scalar lethality 0.7, cells 0 and 1: exposure 0.35 + 0.14 ; failure 1 - 0.65 * 0.86
    assert hv.exposure_risk(belief, 0.7, [0, 1, 1]) == pytest.approx(0.49, abs=1e-15)
    assert hv.failure_risk(belief, 0.7, [0, 1, 0]) == pytest.approx(1 - 0.65 * 0.86, abs=1e-15)
    assert hv.failure_risk(belief, 0.7, []) == 0.0
    assert hv.exposure_risk(belief, 0.7, []) == 0.0
    assert hv.failure_risk(belief, 1.0, [2]) == 1.0
    assert hv.failure_risk(belief, 0.7, [3]) == 0.0
    assert hv.failure_risk(belief, 0.7, [0]) == pytest.approx(0.35, abs=1e-15)
    # a per-cell lethality given flat, with a flat belief
    leth = np.array([0.7, 0.5, 0.3, 1.0])
    assert hv.exposure_risk(belief.ravel(), leth, [0, 1, 1]) == pytest.approx(0.45, abs=1e-15)
    assert hv.failure_risk(belief.ravel(), leth, [0, 1, 0]) == pytest.approx(1 - 0.65 * 0.9, abs=1e-15)


def test_risks_with_lethality_map():
    belief = np.array([[0.5, 0.2], [1.0, 0.0]])
    leth = np.array([[0.7, 0.5], [0.3, 1.0]])
    assert hv.exposure_risk(belief, leth, [0, 1, 1]) == pytest.approx(0.45, abs=1e-15)
    assert hv.failure_risk(belief, leth, [0, 1, 0]) == pytest.approx(1 - 0.65 * 0.9, abs=1e-15)


@given(case=belief_and_cells(max_cells=10), data=st.data())
@settings(max_examples=100)
def test_risks_match_naive(case, data):
    belief, cells = case
    n = belief.shape[0]
    if data.draw(st.booleans()):
        leth = data.draw(probabilities)
    else:  # a per-cell map (flat: see test_risks_with_lethality_map)
        belief = belief.ravel()
        leth = np.array(data.draw(st.lists(probabilities, min_size=n * n, max_size=n * n)))
    r_exp = hv.exposure_risk(belief, leth, cells)
    r_fail = hv.failure_risk(belief, leth, cells)
    assert r_exp == pytest.approx(naive.exposure_risk(belief, leth, cells), abs=1e-13)
    assert r_fail == pytest.approx(naive.failure_risk(belief, leth, cells), abs=1e-13)
    assert 0.0 <= r_fail <= 1.0
    assert r_fail <= r_exp + 1e-13  # union bound
