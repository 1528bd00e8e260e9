"""The contract every registered objective must keep, checked for the whole registry.

As scikit-learn's ``check_estimator``: each ``check_*`` function below takes one
:class:`hazardval.Objective` and raises ``AssertionError`` when the objective breaks the
contract the planner relies on (``hazardval.model.objectives``):

- ``J <= I`` for every information and risk (the planner's upper bound);
- ``J = I - penalty(R)`` with a penalty that does not depend on ``I`` and never decreases
  in the risk (the pruning bound);
- ``hazardval.plan`` returns what a brute-force scan over ``itertools.product`` of the
  actions returns (``tests/naive.py``), tie rule included;
- the method's label parses back to the same method;
- ``tests/naive.py`` has an independent formula for the objective.

The tests are parametrized over ``hazardval.OBJECTIVES`` at collection, with parameter
values drawn from what each parameter's own check accepts, so a newly registered
objective is covered without touching this file (shown by registering one in a test).
"""

from __future__ import annotations

import contextlib
import math
import zlib

import numpy as np
import pytest

import hazardval as hv
from hazardval.model.objectives import bind_parameters, nonnegative, positive

import naive

#: Candidate parameter values; each parameter keeps those its registered check accepts.
CANDIDATES = (0.0, 0.35, 1.0, 2.5, 8.0)
INFORMATION = (0.0, 1e-9, 0.01, 0.5, 1.0, 3.0, 12.0, 60.0)


def accepted_values(check, name):
    """The candidate values ``check(name, value)`` accepts (it raises on the others)."""
    values = []
    for value in CANDIDATES:
        with contextlib.suppress(hv.HazardvalError):
            values.append(check(name, value))
    assert values, f"no candidate value is accepted for parameter {name}"
    return values


def contract_methods(objectives=None):
    """A few methods of every registered objective, read from the registry when called.

    Case ``i`` gives parameter ``j`` its ``(i + j)``-th accepted value, so every accepted
    value of every parameter appears; case 0 leaves parameters with a default at it.
    """
    methods = {}
    for name, family in (objectives or hv.OBJECTIVES).items():
        choices = {p: accepted_values(check, p) for p, check in family.parameters.items()}
        for case in range(max([len(v) for v in choices.values()], default=1)):
            params = {p: values[(case + j) % len(values)] for j, (p, values) in enumerate(choices.items())
                      if not (case == 0 and p in family.defaults)}
            m = hv.make_objective(name, **params)
            methods.setdefault(m.label, m)
    return list(methods.values())


def risk_grid(m):
    """Risks from 0 to 1, with the method's parameter values and their next floats (thresholds)."""
    marks = [v for _, v in m.params if 0.0 <= v <= 1.0]
    risks = set(np.linspace(0.0, 1.0, 201)) | {1e-12, 1 - 1e-12}
    risks |= set(marks) | {float(np.nextafter(v, 1.0)) for v in marks} | {float(np.nextafter(v, 0.0)) for v in marks}
    return np.array(sorted(r for r in risks if 0.0 <= r <= 1.0))


def objective_grid(m):
    """``(I, R, J)`` on the grid, J from the public ``hazardval.evaluate``."""
    info, risk = np.meshgrid(np.array(INFORMATION), risk_grid(m), indexing="ij")
    return info, risk, hv.evaluate(m, info, risk)


def information_kind(m):
    """``(alpha, beta)`` of the entropy the objective values, as ``tests/naive.py`` takes it."""
    return (m.get("alpha"), m.get("beta", 1.0)) if m.definition.information == "behavioral" else (None, 1.0)


# --------------------------------------------------------------------------- the checks
def check_value_at_most_information(m):
    info, _, value = objective_grid(m)
    assert not np.isnan(value).any(), f"{m.label}: NaN objective value"
    assert np.all(value <= info), f"{m.label}: J > I at {np.argwhere(value > info)[:3].tolist()}"


def check_penalty_never_decreases(m):
    info, risk, value = objective_grid(m)
    penalty = info - value  # +inf where the objective refuses the path
    assert np.all(penalty >= 0), f"{m.label}: a negative penalty (J > I)"
    with np.errstate(invalid="ignore"):
        steps = np.diff(penalty, axis=1)  # inf - inf = NaN: refused at both risks; finite - inf = -inf: a decrease
    assert np.all((steps >= -1e-12 * np.maximum(1.0, info[:, 1:])) | np.isnan(steps)), \
        f"{m.label}: the penalty decreases with the risk"
    # The same penalty whatever the information (J = I - penalty(R)), up to rounding of I - J.
    finite = np.isfinite(penalty)
    assert np.all(finite == finite[0]), f"{m.label}: refusal depends on the information"
    reference = np.where(finite[0], penalty[0], 0.0)
    spread = np.where(finite, penalty - reference, 0.0)
    assert np.all(np.abs(spread) <= 1e-12 * np.maximum(1.0, info)), f"{m.label}: the penalty depends on the information"


def check_plan_matches_brute_force(m, cases=4):
    rng = np.random.default_rng(zlib.crc32(m.label.encode()))
    params = bind_parameters(m)

    def score(information, risk):
        return m.definition.score(information, risk, params)

    for case in range(cases):
        n = int(rng.choice([3, 4, 5]))
        horizon, connectivity = [(1, 8), (2, 4), (3, 4), (2, 8)][case % 4]
        belief = rng.random((n, n))
        special = rng.random((n, n)) < 0.3
        belief[special] = rng.choice([0.0, 1.0, 0.5], size=special.sum())
        lethality = float(rng.choice([0.3, 0.7, 1.0])) if case % 2 else rng.random((n, n))
        start = int(rng.integers(n * n))
        got = hv.plan(belief, lethality, start, m, horizon=horizon, connectivity=connectivity)
        ref = naive.brute_force_plan(belief, lethality, start, m.family, dict(m.params), horizon, connectivity,
                                     score=score, kind=information_kind(m))
        where = f"{m.label} n={n} H={horizon} conn={connectivity} start={start}"
        assert got.value == pytest.approx(ref.value, abs=1e-12), where
        assert got.actions == ref.action_names, where
        assert list(got.cells) == ref.cells and got.end == ref.end, where
        assert got.information == pytest.approx(ref.information, abs=1e-12), where
        assert got.failure_risk == pytest.approx(ref.failure_risk, abs=1e-12), where


def check_label_round_trips(m):
    assert hv.parse_objective(m.label) == m, m.label
    assert hv.parse_objective(str(m)).label == m.label
    assert hv.make_objective(m.family, **dict(m.params)) == m  # defaults given explicitly: the same method
    spaced = m.label.replace("(", " ( ").replace(",", " , ").replace("=", " = ")
    assert hv.parse_objective(spaced) == m, spaced


def check_naive_counterpart(m):
    try:
        naive.objective_value(m.family, dict(m.params), 1.0, 1.0, 0.5)
    except KeyError:
        raise AssertionError(f"objective {m.family} is registered but tests/naive.py's objective_value has no "
                             "formula for it: add one written from its definition") from None
    info, risk, value = objective_grid(m)
    for i, r, v in zip(info.ravel(), risk.ravel(), value.ravel()):
        expected = naive.objective_value(m.family, dict(m.params), i, i, r)
        assert v == pytest.approx(expected, rel=1e-12, abs=1e-12) or v == expected == -math.inf, (m.label, i, r)


CHECKS = (check_value_at_most_information, check_penalty_never_decreases, check_plan_matches_brute_force,
          check_label_round_trips)


# --------------------------------------------------------------------------- the registry
METHODS = contract_methods()


@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.__name__.removeprefix("check_"))
@pytest.mark.parametrize("m", METHODS, ids=lambda m: m.label)
def test_contract(m, check):
    check(m)


@pytest.mark.parametrize("m", METHODS, ids=lambda m: m.label)
def test_naive_has_an_independent_formula(m):
    check_naive_counterpart(m)


def test_every_registered_objective_and_parameter_value_is_covered():
    assert {m.family for m in METHODS} == set(hv.OBJECTIVES)
    for name, family in hv.OBJECTIVES.items():
        ours = [m for m in METHODS if m.family == name]
        for p, check in family.parameters.items():
            assert {m.get(p) for m in ours} == set(accepted_values(check, p)), (name, p)


@contextlib.contextmanager
def registered(name, score, **options):
    """Register ``score`` as objective ``name`` for the duration of a block, then remove it.

    The planner's cached penalty tables are keyed by the ``Objective`` record itself, so
    none of them can serve a later objective of the same name.
    """
    assert name not in hv.OBJECTIVES
    try:
        hv.register(name, **options)(score)
        yield hv.OBJECTIVES[name]
    finally:
        hv.OBJECTIVES.pop(name, None)


def quadratic_penalty(information, failure_risk, params):
    return information - params[1] * failure_risk**2  # params: (alpha, eta)


def risk_bonus(information, failure_risk, params):
    return information + params[0] * failure_risk  # rewards the risk: J > I


def risk_refund(information, failure_risk, params):
    return information - params[0] * (1.0 - failure_risk)  # J <= I, but the penalty falls as the risk grows


def test_a_newly_registered_objective_is_covered_automatically():
    with registered("contract_quadratic", quadratic_penalty, information="behavioral",
                    parameters={"alpha": positive, "eta": nonnegative}):
        new = [m for m in contract_methods() if m.family == "contract_quadratic"]
        assert {m.get("eta") for m in new} == set(CANDIDATES) and {m.get("alpha") for m in new} == set(CANDIDATES[1:])
        for m in new:
            for check in CHECKS:
                check(m)
        with pytest.raises(AssertionError, match="no formula"):  # until tests/naive.py learns it
            check_naive_counterpart(new[0])
    assert "contract_quadratic" not in hv.OBJECTIVES
    assert {m.family for m in contract_methods()} == {m.family for m in METHODS}


def test_the_checks_catch_an_objective_that_breaks_the_contract():
    with registered("contract_bonus", risk_bonus, information="shannon", parameters={"eta": nonnegative}):
        m = hv.make_objective("contract_bonus", eta=2.0)
        with pytest.raises(AssertionError, match="J > I"):
            check_value_at_most_information(m)
        with pytest.raises(AssertionError, match="negative penalty"):
            check_penalty_never_decreases(m)
        with pytest.raises(hv.HazardvalError, match="must have the form"):  # the planner refuses it too
            check_plan_matches_brute_force(m, cases=1)
    with registered("contract_refund", risk_refund, information="shannon", parameters={"eta": nonnegative}):
        m = hv.make_objective("contract_refund", eta=2.0)
        check_value_at_most_information(m)
        with pytest.raises(AssertionError, match="decreases with the risk"):
            check_penalty_never_decreases(m)
        with pytest.raises(hv.HazardvalError, match="must have the form"):
            check_plan_matches_brute_force(m, cases=1)
    assert not {"contract_bonus", "contract_refund"} & set(hv.OBJECTIVES)
