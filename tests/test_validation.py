"""Every bad input fails early with a one-line ValueError that names the parameter."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import hazardval as hv

S = hv.Scenario(grid_size=5, horizon=2, deployments=2)
B = np.full((5, 5), 0.5)


def raises_named(name, call, *args, **kwargs):
    with pytest.raises(ValueError) as info:
        call(*args, **kwargs)
    message = str(info.value)
    assert name in message, message
    assert "\n" not in message and "\r" not in message, message
    return message


BAD_SCENARIOS = [
    ("grid_size", dict(grid_size=2)),
    ("grid_size", dict(grid_size=0)),
    ("grid_size", dict(grid_size=5.5)),
    ("grid_size", dict(grid_size=True)),
    ("base", dict(base=(5, 0), grid_size=5)),
    ("base", dict(base=(0, -1))),
    ("base", dict(base=(1,))),
    ("base", dict(base=(1.0, 2.0))),
    ("base", dict(base="centre")),
    ("structure", dict(structure="spiral")),
    ("structure", dict(structure="Clustered")),
    ("density", dict(density=1.5)),
    ("density", dict(density=-0.1)),
    ("density", dict(density=float("nan"))),
    ("density", dict(grid_size=3, density=0.9)),  # 8 hazards, only 4 admissible cells
    ("density", dict(grid_size=5, density=0.84)),  # 21 > 20
    ("lethality", dict(lethality=1.2)),
    ("lethality", dict(lethality=-0.5)),
    ("lethality", dict(lethality=np.full((4, 4), 0.5))),
    ("lethality", dict(grid_size=3, lethality=np.array([[0.1, 0.2, 0.3], [0.4, 2.0, 0.1], [0, 0, 0]]))),
    ("prior", dict(prior=1.01)),
    ("prior", dict(grid_size=3, prior=np.full((3, 3), -0.2))),
    ("prior", dict(prior=np.full((2, 2), 0.5))),
    ("n_clusters", dict(n_clusters=0)),
    ("cluster_sigma", dict(cluster_sigma=0.0)),
    ("frontier_radius", dict(frontier_radius=-1.0)),
    ("frontier_width", dict(frontier_width=0.0)),
    ("gradient_power", dict(gradient_power=-1.0)),
    ("p_tp", dict(p_tp=1.5)),
    ("p_tp", dict(p_tp=-0.1)),
    ("p_fp", dict(p_fp=-0.01)),
    ("p_fp", dict(p_fp=1.2)),
    ("p_fp", dict(p_fp=0.9, p_tp=0.9)),
    ("p_fp", dict(p_fp=0.6, p_tp=0.4)),
    ("malfunction", dict(malfunction=1.5)),
    ("malfunction", dict(malfunction=-0.01)),
    ("horizon", dict(horizon=0)),
    ("horizon", dict(horizon=-3)),
    ("horizon", dict(horizon=2.0)),
    ("deployments", dict(deployments=0)),
    ("connectivity", dict(connectivity=6)),
    ("connectivity", dict(connectivity=True)),
]


@pytest.mark.jit_subset
@pytest.mark.parametrize("name,changes", BAD_SCENARIOS, ids=[f"{n}-{i}" for i, (n, _) in enumerate(BAD_SCENARIOS)])
def test_bad_scenarios(name, changes):
    raises_named(name, hv.Scenario, **changes)


def test_replace_validates_again():
    raises_named("horizon", S.replace, horizon=0)


BAD_METHODS = [
    ("alpha", dict(alpha=0.0, eta=1)),
    ("alpha", dict(alpha=-0.5, eta=1)),
    ("alpha", dict(alpha=float("inf"), eta=1)),
    ("alpha", dict(alpha=float("nan"), eta=1)),
    ("alpha", dict(alpha="0.8", eta=1)),
    ("beta", dict(alpha=0.8, eta=1, beta=0.0)),
    ("beta", dict(alpha=0.8, eta=1, beta=-1.0)),
    ("eta", dict(alpha=0.8, eta=-0.1)),
    ("eta", dict(alpha=0.8)),  # required
    ("alpha", dict(eta=1)),  # required
    ("gamma", dict(alpha=0.8, eta=1, gamma=2)),  # unknown
]


@pytest.mark.jit_subset
@pytest.mark.parametrize("name,params", BAD_METHODS, ids=[f"{n}-{i}" for i, (n, _) in enumerate(BAD_METHODS)])
def test_bad_behavioral_parameters(name, params):
    raises_named(name, hv.make_objective, "behavioral", **params)


@pytest.mark.parametrize(
    "objective,name,params",
    [
        ("risk_penalized", "eta", dict(eta=-1.0)),
        ("risk_penalized", "eta", dict()),
        ("risk_penalized", "alpha", dict(eta=1, alpha=0.5)),
        ("chance_constrained", "delta", dict(delta=-0.01)),
        ("chance_constrained", "delta", dict(delta=1.01)),
        ("chance_constrained", "delta", dict(delta=float("nan"))),
        ("shannon", "eta", dict(eta=1)),
    ],
)
def test_bad_baseline_parameters(objective, name, params):
    raises_named(name, hv.make_objective, objective, **params)


def test_unknown_objective():
    raises_named("objective", hv.make_objective, "entropy")
    raises_named("objective", hv.parse_objective, "entropy")
    raises_named("objective", hv.parse_objective, "entropy(eta=1)")
    raises_named("objective", hv.simulate, S, "entropy", 0)
    raises_named("objective", hv.simulate_seeds, S, "Shannon", [0])
    raises_named("objective", hv.plan, B, 0.7, 12, "greedy", horizon=1)
    raises_named("objective", hv.simulate, S, 3.5, 0)


@pytest.mark.parametrize(
    "label",
    [
        "behavioral(alpha=0.8,eta=2",
        "behavioral alpha=0.8",
        "behavioral(alpha)",
        "behavioral(alpha=high,eta=2)",
        "behavioral(alpha=0.8;eta=2)",
        "behavioral(alpha=0.8,,eta=2)",
        "(alpha=0.8)",
        "",
        "1shannon",
        "risk_penalized(eta=)",
    ],
)
def test_malformed_method_labels(label):
    message = raises_named("label", hv.parse_objective, label)
    assert repr(label) in message


def test_label_parameter_errors_name_the_parameter():
    raises_named("eta", hv.parse_objective, "risk_penalized(eta=-2)")
    raises_named("delta", hv.parse_objective, "chance_constrained(delta=1.5)")
    raises_named("alpha", hv.parse_objective, "behavioral(alpha=0,eta=2)")
    raises_named("beta", hv.parse_objective, "behavioral(alpha=0.5,eta=2,beta=0)")
    raises_named("eta", hv.parse_objective, "behavioral(alpha=0.5)")
    raises_named("gamma", hv.parse_objective, "behavioral(alpha=0.5,eta=1,gamma=3)")


def test_array_valued_scalar_parameter_message_is_one_line():
    raises_named("alpha", hv.make_objective, "behavioral", alpha=np.full((3, 3), 0.5), eta=1)


@pytest.mark.jit_subset
def test_information_functions():
    for alpha in (0.0, -1.0, float("nan")):
        raises_named("alpha", hv.prelec_weight, 0.5, alpha)
        raises_named("alpha", hv.behavioral_entropy, 0.5, alpha)
        raises_named("alpha", hv.behavioral_information_gain, 0.5, alpha)
    for beta in (0.0, -2.0):
        raises_named("beta", hv.prelec_weight, 0.5, 0.8, beta)
        raises_named("beta", hv.behavioral_entropy, 0.5, 0.8, beta)
        raises_named("beta", hv.behavioral_information_gain, 0.5, 0.8, beta)
    for p in (1.5, -0.1, float("nan"), float("inf")):
        raises_named("p", hv.prelec_weight, p, 0.8)
        raises_named("q", hv.shannon_entropy, np.array([0.2, p]))
        raises_named("q", hv.behavioral_entropy, p, 0.8)
        raises_named("belief", hv.shannon_information_gain, np.array([[0.2, p]]))
        raises_named("belief", hv.behavioral_information_gain, p, 0.8)
        raises_named("belief", hv.bayes_update, np.array([p]), np.array([True]))
        raises_named("belief", hv.failure_risk, np.array([p, 0.2]), 0.5, [0])
        raises_named("belief", hv.exposure_risk, np.array([p, 0.2]), 0.5, [0])
        raises_named("lethality", hv.failure_risk, np.array([0.1, 0.2]), p, [0])
        raises_named("p_tp", hv.shannon_information_gain, 0.5, p, 0.05)
        raises_named("p_fp", hv.shannon_information_gain, 0.5, 0.9, p)
        raises_named("p_tp", hv.bayes_update, np.array([0.5]), np.array([True]), p, 0.05)
    raises_named("p_fp", hv.shannon_information_gain, 0.5, 0.3, 0.3)
    raises_named("p_fp", hv.behavioral_information_gain, 0.5, 0.8, 1.0, 0.2, 0.5)
    raises_named("p_fp", hv.bayes_update, np.array([0.5]), np.array([True]), 0.5, 0.7)
    raises_named("observation", hv.bayes_update, np.array([0.5, 0.5]), np.array([True]))
    raises_named("observation", hv.bayes_update, np.array([0.5]), np.array([0.5]))
    raises_named("cells", hv.failure_risk, np.array([0.1, 0.2]), 0.5, [2])
    raises_named("cells", hv.exposure_risk, np.array([0.1, 0.2]), 0.5, [-1])
    raises_named("cells", hv.path_information, np.zeros(4), [7])


@pytest.mark.jit_subset
def test_plan_inputs():
    raises_named("horizon", hv.plan, B, 0.7, 12, "shannon", horizon=0)
    raises_named("horizon", hv.path_template, 0)
    raises_named("connectivity", hv.plan, B, 0.7, 12, "shannon", horizon=1, connectivity=6)
    raises_named("connectivity", hv.path_template, 2, 5)
    raises_named("start", hv.plan, B, 0.7, 25, "shannon", horizon=1)
    raises_named("start", hv.plan, B, 0.7, -1, "shannon", horizon=1)
    raises_named("start", hv.plan, B, 0.7, (5, 0), "shannon", horizon=1)
    raises_named("belief", hv.plan, np.full((2, 2), 0.5), 0.7, 0, "shannon", horizon=1)
    raises_named("belief", hv.plan, np.full((3, 4), 0.5), 0.7, 0, "shannon", horizon=1)
    raises_named("belief", hv.plan, np.full((3, 3), 1.5), 0.7, 0, "shannon", horizon=1)
    raises_named("lethality", hv.plan, B, 1.7, 12, "shannon", horizon=1)
    raises_named("p_fp", hv.plan, B, 0.7, 12, "shannon", horizon=1, p_tp=0.5, p_fp=0.5)
    raises_named("p_tp", hv.plan, B, 0.7, 12, "shannon", horizon=1, p_tp=1.5)
    raises_named("eta", hv.plan, B, 0.7, 12, "risk_penalized(eta=-1)", horizon=1)
    raises_named("label", hv.plan, B, 0.7, 12, "risk_penalized(eta=", horizon=1)
    raises_named("actions", hv.walk, 0, ["W"], 5)


@pytest.mark.parametrize("actions", [["NE"], ["up"], [5], [-1]], ids=["diagonal-under-4", "name", "int", "negative"])
def test_walk_bad_action(actions):
    raises_named("action", hv.walk, 12, actions, 5, 4)


def test_plan_lethality_wrong_shape():
    raises_named("lethality", hv.plan, B, np.full((4, 4), 0.5), 12, "shannon", horizon=1)


def test_label_with_repeated_parameter():
    raises_named("alpha", hv.parse_objective, "behavioral(alpha=0.8,eta=2,alpha=0.5)")


@pytest.mark.parametrize("case", ["other-grid", "too-short"])
def test_simulate_seeds_bad_worlds(case):
    if case == "other-grid":
        worlds = [hv.make_world(hv.Scenario(grid_size=7), 0)]
        raises_named("worlds", hv.simulate_seeds, S, "shannon", [0], worlds=worlds)
    else:
        raises_named("worlds", hv.simulate_seeds, S, "shannon", [0, 1], worlds=[hv.make_world(S, 0)])


@pytest.mark.jit_subset
def test_run_inputs():
    raises_named("seed", hv.simulate, S, "shannon", -1)
    raises_named("seed", hv.simulate, S, "shannon", 1.5)
    raises_named("seed", hv.simulate_seeds, S, "shannon", [0, -2])
    raises_named("seed", hv.make_world, S, -1)
    raises_named("seeds", hv.simulate_seeds, S, "shannon", [])
    raises_named("scenario", hv.simulate, {"grid_size": 5}, "shannon", 0)
    raises_named("scenario", hv.simulate_seeds, None, "shannon", [0])
    raises_named("scenario", hv.make_world, "default", 0)


@pytest.mark.slow  # starts a Python process (.ci/run reruns the everyday tier with the JIT off anyway)
def test_package_imports_with_jit_disabled():
    """The jit_subset reruns under NUMBA_DISABLE_JIT=1: the package must import there."""
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run([sys.executable, "-c", "import hazardval"], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr.strip().splitlines()[-1]
