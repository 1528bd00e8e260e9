"""The paper's claims: decided on intervals, holding on our defaults, failing under their negative controls.

Everyday tier: hand-built datasets whose answers are worked out by hand, and intervals
checked against a bootstrap written here with plain numpy. Slow tier: real sweeps of our
defaults (at the paper's seeds) and of every negative control (at small seeds), and the
``hazardval claims`` command on them.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from hazardval import analysis, cli
from hazardval.analysis.claims import CLAIMS, CONTROLS, Criterion, claim_data, evaluate_claims, implementation_checks
from hazardval.errors import HazardvalError
from hazardval.experiments import run_sweep
from hazardval.experiments.schema import OBJECTIVE_DIM
from hazardval.experiments.stages import stage

from test_analysis import HEALTHY, make

# The claim our defaults do not reproduce (see test_every_claim_holds_on_our_defaults).
NOT_REPRODUCED = {"stage2_behavioral_nearby"}
MECHANISMS = ("eta_alpha_ordering", "aggressive_regime", "failure_truncation", "fig4_case_typical",
              "pareto_competitive_with_chance")


def test_the_registry_holds_every_claim_whatever_module_is_imported_first():
    """The mechanism claims register into claims.CLAIMS from their own module: importing only the
    claims module (in a fresh interpreter) must still give every registered claim, in the paper's order."""
    import pathlib
    import re
    import subprocess
    import sys

    package = pathlib.Path(analysis.__file__).parent
    written = [key for name in ("claims.py", "mechanism_claims.py")
               for key in re.findall(r'@register_claim\(\s*"(\w+)"', (package / name).read_text())]
    assert len(written) == 17 and set(MECHANISMS) <= set(written)
    for module in ("hazardval.analysis.claims", "hazardval.analysis.nulls", "hazardval.analysis.verdicts"):
        found = subprocess.run([sys.executable, "-c", f"import {module}; from hazardval.analysis.claims import "
                                "CLAIMS; print(' '.join(CLAIMS))"], capture_output=True, text=True, check=True)
        assert found.stdout.split() == written, module


def invoke(capsys, *args):
    """Run ``hazardval ARGS`` in this process: ``(status, stdout, stderr)``."""
    with pytest.raises(SystemExit) as done:
        cli.main(list(args))
    out = capsys.readouterr()
    return done.value.code, out.out, out.err


# --------------------------------------------------------------------------- hand-built datasets
RP = {"entropy_reduction": 38.0, "hazard_risk": 20.0, "losses": 8.0, "hazard_losses": 4.0}


def claims_datasets(stage1_changes=None, stage2_changes=None, noise=0.0, seeds=4):
    """Stage 1 and 2 sweeps holding the paper's table methods, with hand-picked means.

    Every run of a method has the given value (HEALTHY where not given), plus, when
    ``noise`` > 0, a seed-to-seed deviation with mean exactly zero per scenario (so the
    means stay the given values). Stage 1 (entropy, hazard risk, losses, hazard losses):
    Shannon (40, 30, 10, 6); risk-pen. (2) and its twin Beh. risk (1, 2) (38, 20, 8, 4);
    Beh. (0.8, 2) (20, 9, 1, 2); chance (0.35) (8, 5, 1, 1). Stage 2: Shannon (44, 30, 1, 6);
    risk-pen. (2) and Beh. (1, 2) (41, 20, 1, 4); Beh. (0.5, 1) (31, 16, 1, 3).
    """
    stage1 = {
        "shannon": {"entropy_reduction": 40.0, "hazard_risk": 30.0, "losses": 10.0, "hazard_losses": 6.0},
        "risk_penalized(eta=2)": dict(RP),
        "behavioral(alpha=1,eta=2)": dict(RP),
        "behavioral(alpha=0.8,eta=2)": {"entropy_reduction": 20.0, "hazard_risk": 9.0, "hazard_losses": 2.0},
        "chance_constrained(delta=0.35)": {"entropy_reduction": 8.0, "hazard_risk": 5.0, "hazard_losses": 1.0},
    }
    stage2 = {
        "shannon": {"entropy_reduction": 44.0, "hazard_risk": 30.0, "hazard_losses": 6.0},
        "risk_penalized(eta=2)": {"entropy_reduction": 41.0, "hazard_risk": 20.0, "hazard_losses": 4.0},
        "behavioral(alpha=1,eta=2)": {"entropy_reduction": 41.0, "hazard_risk": 20.0, "hazard_losses": 4.0},
        "behavioral(alpha=0.5,eta=1)": {"entropy_reduction": 31.0, "hazard_risk": 16.0, "hazard_losses": 3.0},
    }
    for table, changes in ((stage1, stage1_changes), (stage2, stage2_changes)):
        for label, values in (changes or {}).items():
            table[label] = {**table.get(label, {}), **values}
    datasets = [make(stage1, seeds=seeds),
                make(stage2, structures=("clustered", "frontier", "uniform", "gradient"), stage="stage2", seeds=seeds)]
    if noise:
        rng = np.random.default_rng(7)
        for ds in datasets:
            for metric in ("entropy_reduction", "hazard_risk", "losses", "hazard_losses"):
                shape = ds[metric].shape
                deviation = rng.normal(size=shape)
                deviation -= deviation.mean(axis=-1, keepdims=True)  # each (scenario, method) mean unchanged
                ds[metric].values = ds[metric].values + noise * deviation * np.abs(ds[metric].values).clip(min=1) / 10
    return datasets


def _claims(*args, **options):
    return {c.key: c for c in evaluate_claims(claim_data(*claims_datasets(*args), n_boot=200, **options))}


def test_a_criterion_is_decided_on_its_interval_not_its_estimate():
    assert Criterion("x", 1.0, 0.96, 1.04, ">=", 0.95).holds is True
    assert Criterion("x", 1.0, 0.90, 1.04, ">=", 0.95).holds is None  # the estimate clears the margin, the interval does not
    assert Criterion("x", 0.9, 0.85, 0.94, ">=", 0.95).holds is False
    assert Criterion("x", 0.05, 0.0, 0.09, "<=", 0.10).holds is True
    assert Criterion("x", 0.05, 0.0, 0.11, "<=", 0.10).holds is None
    assert Criterion("x", 0.2, 0.11, 0.3, "<=", 0.10).holds is False
    assert Criterion("x", math.nan, math.nan, math.nan, ">=", 0.0).holds is None  # undefined: undecidable
    assert analysis.claims.combined([Criterion("a", 1, 1, 1, ">=", 0), Criterion("b", 1, 0, 2, ">=", 1)]) is None
    assert analysis.claims.combined([Criterion("a", 1, 1, 1, ">=", 2), Criterion("b", 1, 0, 2, ">=", 1)]) is False
    assert analysis.claims.combined([]) is None


def test_claims_on_hand_picked_means():
    claims = _claims()
    # Worked out by hand from the means of claims_datasets (identical runs: zero-width intervals).
    expected = {
        "valuation_reshapes_frontier": True,  # all 5 on the frontier, hazard risk from 5 to 30
        "shannon_high_information_high_risk": True,  # 40 and 30: the largest entropy and risk
        "linear_penalty_modest_loss": True,  # risk 1 - 20/30 = 33% >= 10%; entropy 1 - 38/40 = 5% <= 10%
        "behavioral_nonlinear_regimes": False,  # one nonlinear setting (0.8, 2): 1 conservative < 2
        "behavioral_beyond_linear_penalty": False,  # Beh. (0.8, 2) alone below 90% of 20: 1 < 2
        "risk_aware_fewer_hazard_losses": None,  # losses of Stage 2 are all 1: 1/1 > 90% ... see below
        "risk_awareness_preserves_information": False,  # nothing keeps 95% of Shannon's 40 nats but risk-pen.: 1 < 2
        "behavioral_repeatedly_on_frontier": False,  # one nonlinear Behavioral setting < 3
        "risk_penalized_strong_baseline": True,  # on all 4 frontiers, 41/44 = 93% >= 90%, 20/30 = 67% <= 90%
        "stage2_shannon_high_information_high_risk": True,
        "stage2_behavioral_nearby": False,  # Beh. (0.5, 1): 31/41 = 76%, 16/20 = 80%: not within 10%
        "stage2_behavioral_conservative": False,  # one setting at 16/20 = 80% <= 80%: 1 < 2
        # The mechanism claims (no grid, no observations recorded in the hand-built sweep: see test_nulls.py).
        **{key: c.holds for key, c in claims.items() if key in MECHANISMS},
    }
    expected["risk_aware_fewer_hazard_losses"] = False  # Stage 2 losses 1 = Shannon's 1: ratio 1 > 0.9, interval [1, 1]
    assert {k: c.holds for k, c in claims.items()} == expected
    two = claims["linear_penalty_modest_loss"].tests
    assert (two[0].estimate, two[0].low, two[0].high) == pytest.approx((1 / 3, 1 / 3, 1 / 3), rel=1e-12)
    assert two[1].estimate == pytest.approx(0.05, rel=1e-12)


def test_more_settings_turn_the_plural_claims_around():
    # Intermediate: 19/30 and 18.5/30 in (0.6, 0.9), below risk-pen.'s 20 so on the frontier; conservative: 8/30.
    s1 = {"behavioral(alpha=0.5,eta=1)": {"entropy_reduction": 36.0, "hazard_risk": 19.0},
          "behavioral(alpha=0.65,eta=1)": {"entropy_reduction": 34.0, "hazard_risk": 18.5},
          "behavioral(alpha=0.5,eta=2)": {"entropy_reduction": 19.0, "hazard_risk": 8.0}}
    s2 = {"behavioral(alpha=0.8,eta=1)": {"entropy_reduction": 40.0, "hazard_risk": 19.0},  # near 41, 20
          "behavioral(alpha=0.5,eta=2)": {"entropy_reduction": 42.0, "hazard_risk": 21.0, "losses": 1.0},
          "behavioral(alpha=0.3,eta=2)": {"entropy_reduction": 20.0, "hazard_risk": 10.0}}
    claims = _claims(s1, s2)
    assert claims["behavioral_nonlinear_regimes"].holds is True  # 2 intermediate, 2 conservative, all on the frontier
    assert claims["behavioral_beyond_linear_penalty"].holds is True  # 9 and 8 <= 90% of 20 (not 19 and 18.5)
    assert claims["stage2_behavioral_nearby"].holds is True  # (40, 19) and (42, 21) within 10% of (41, 20)
    assert claims["stage2_behavioral_conservative"].holds is True  # 16 and 10 <= 16
    assert claims["behavioral_repeatedly_on_frontier"].holds is True  # 4 nonlinear settings on every frontier


def test_harmless_hazards_make_the_risk_claims_undecidable():
    zero = {"hazard_risk": 0.0, "hazard_losses": 0.0}
    labels1 = ["shannon", "risk_penalized(eta=2)", "behavioral(alpha=1,eta=2)", "behavioral(alpha=0.8,eta=2)",
               "chance_constrained(delta=0.35)"]
    labels2 = ["shannon", "risk_penalized(eta=2)", "behavioral(alpha=1,eta=2)", "behavioral(alpha=0.5,eta=1)"]
    claims = _claims({m: zero for m in labels1}, {m: zero for m in labels2})
    for key, claim in claims.items():
        assert claim.holds is None and claim.verdict == "premise absent", key
        assert all(math.isnan(t.estimate) for t in claim.tests), key


def test_overwhelming_malfunction_leaves_no_failure_to_avoid():
    # Every method loses the robot in 39 of 40 deployments, whatever its path.
    doomed = {"losses": 39.0}
    s1 = {m: doomed for m in ("shannon", "risk_penalized(eta=2)", "behavioral(alpha=1,eta=2)",
                              "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)")}
    s1["behavioral(alpha=0.65,eta=1)"] = {**doomed, "entropy_reduction": 40.0, "hazard_risk": 25.0}
    claims = _claims(s1, {m: doomed for m in ("shannon", "risk_penalized(eta=2)", "behavioral(alpha=1,eta=2)",
                                               "behavioral(alpha=0.5,eta=1)")})
    assert claims["risk_aware_fewer_hazard_losses"].holds is False  # losses 39 / 39 > 90%
    assert claims["risk_awareness_preserves_information"].holds is False  # nothing fails less
    # The same sweep with Beh. (0.65, 1) and risk-pen. (2) failing half as often: it holds.
    s1["behavioral(alpha=0.65,eta=1)"]["losses"] = 19.0
    s1["risk_penalized(eta=2)"] = {**RP, "losses": 19.0, "entropy_reduction": 39.0}
    assert _claims(s1)["risk_awareness_preserves_information"].holds is True  # 40/40 and 39/40 >= 95%


def test_a_blind_sweep_where_shannon_is_degenerate_is_undecidable():
    claims = _claims({"shannon": {"entropy_reduction": 0.03}})
    assert claims["shannon_high_information_high_risk"].holds is None
    assert claims["shannon_high_information_high_risk"].verdict == "premise absent"  # nothing explores: not asked


def _plain_bootstrap(ds, a, b, metric, n_boot, rng, tail=0.025):
    """1 - mean(a) / mean(b) of ``metric`` and its percentile interval, seeds resampled within each scenario."""
    va = ds[metric].sel({OBJECTIVE_DIM: a}).values.reshape(-1, ds.sizes["seed"])
    vb = ds[metric].sel({OBJECTIVE_DIM: b}).values.reshape(-1, ds.sizes["seed"])
    rows = np.arange(va.shape[0])[:, None]
    stats = []
    for _ in range(n_boot):
        pick = rng.integers(0, va.shape[1], size=va.shape)
        stats.append(1 - va[rows, pick].mean() / vb[rows, pick].mean())
    return 1 - va.mean() / vb.mean(), np.quantile(stats, tail), np.quantile(stats, 1 - tail)


def test_intervals_match_a_plain_numpy_bootstrap():
    s1, s2 = claims_datasets(noise=3.0, seeds=12)
    data = claim_data(s1, s2, n_boot=4000)
    cut = CLAIMS["linear_penalty_modest_loss"](data).tests[0]
    estimate, low, high = _plain_bootstrap(s1, "risk_penalized(eta=2)", "shannon", "hazard_risk", 4000,
                                           np.random.default_rng(123))
    assert cut.estimate == pytest.approx(estimate, rel=1e-12) == pytest.approx(1 / 3, rel=1e-12)
    assert high - low > 0.01  # the noise gives the interval a width ...
    assert (cut.low, cut.high) == pytest.approx((low, high), abs=0.15 * (high - low))  # ... that both agree on


def test_claim_records_are_values():
    a, b = (CLAIMS["linear_penalty_modest_loss"](claim_data(*claims_datasets(), n_boot=50)) for _ in range(2))
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.holds = False
    with pytest.raises(TypeError):
        a.evidence["x"] = 0.0
    assert a == b and hash(a) == hash(b)
    assert a.verdict == "holds" and type(a.holds) is bool


def test_every_claim_names_its_controls_and_its_fraction():
    claims = _claims()
    assert list(claims) == list(CLAIMS)
    for claim in claims.values():
        assert claim.controls and set(claim.controls) <= set(CONTROLS)
        assert claim.fraction and claim.quote and claim.tests
    # The alpha = 1 identities are implementation checks, not claims.
    assert "special_cases_identical" not in CLAIMS
    data = claim_data(*claims_datasets(), n_boot=10)
    check, chance = implementation_checks(data)
    assert check.passed and len(check.compared) == 2  # risk-pen. (2) = Beh. (1, 2) in both stages
    assert not chance.compared and not chance.passed  # no chance setting below b0·l = 0.35 in the hand-built sweep
    broken = claim_data(*claims_datasets({"behavioral(alpha=1,eta=2)": {"hazard_risk": 20.5}}), n_boot=10)
    assert not implementation_checks(broken)[0].passed


@pytest.mark.parametrize("options, message", [
    (dict(high_fraction=1.5), "^high_fraction must be"),
    (dict(nearby_fraction=-0.1), "^nearby_fraction must be"),
    (dict(high_risk=0.5), "^claim thresholds must be among"),
    (dict(confidence=1.0), "^confidence must be"),
    (dict(n_boot=0), "^n_boot must be"),
    (dict(regimes={"aggressive": 0.9}), "^regime fractions must be among"),
    (dict(degeneracy={"min_entropy": 1.0}), "^degeneracy thresholds must be among"),
])
def test_claim_inputs_are_checked(options, message):
    with pytest.raises(HazardvalError, match=message) as error:
        claim_data(*claims_datasets(), **options)
    assert "\n" not in str(error.value)


def test_claims_read_each_stage_recorded_thresholds():
    stage1, stage2 = claims_datasets()
    strict = stage1.assign_attrs(analysis_parameters=json.dumps({"min_entropy_reduction": 1e9}))
    data = claim_data(strict, stage2, n_boot=5)
    assert data.means1.degenerate[0].all()  # Stage 1's own thresholds ...
    assert not data.means2.degenerate[0].any()  # ... and Stage 2's (the defaults: nothing recorded)
    again = claim_data(strict, stage2, degeneracy={"min_entropy_reduction": 1.0}, n_boot=5)  # given: for both
    assert not again.means1.degenerate[0].any()


def test_claims_without_the_paper_methods_have_their_premise_absent():
    s1, s2 = claims_datasets()
    lacking = s1.sel({OBJECTIVE_DIM: list(s1[OBJECTIVE_DIM].values[1:])})  # no Shannon
    assert analysis.claims.input_problems(lacking, s2) == [
        "stage1 lacks shannon: the claims that need them have their premise absent"]
    for claim in evaluate_claims(claim_data(lacking, s2, n_boot=5)):
        if "Stage 2" not in claim.criterion and "Stages 1 and 2" not in claim.criterion:
            assert claim.verdict == "premise absent", claim.key


def test_claims_command_bad_paths_are_one_line(capsys, tmp_path):
    status, _, err = invoke(capsys, "claims", str(tmp_path / "none.nc"), str(tmp_path / "none.nc"))
    assert status == 2 and err.count("\n") == 1 and "does not exist" in err
    junk = tmp_path / "junk.nc"
    junk.write_text("not netCDF")
    status, _, err = invoke(capsys, "claims", str(junk), str(junk))
    assert status == 2 and err.count("\n") == 1 and "STAGE1.nc" in err and "not a readable netCDF dataset" in err


# --------------------------------------------------------------------------- real sweeps (slow)
@pytest.fixture(scope="session")
def controls():
    """Our defaults and every negative control at small seeds (Stage 1: 10, Stage 2: 5)."""
    from hazardval.study.controls import control_sweeps

    return control_sweeps(10, 5, workers=1)


@pytest.fixture(scope="session")
def defaults():
    """Our defaults at the paper's seeds (Stage 1: 100, Stage 2: 50): about 20 core-seconds."""
    return tuple(run_sweep(stage(name, seeds=seeds), workers=2, progress=False)
                 for name, seeds in (("stage1", 100), ("stage2", 50)))


@pytest.mark.slow
def test_every_claim_holds_on_our_defaults(defaults):
    records = evaluate_claims(claim_data(*defaults))
    for claim in records:
        # Not reproduced: the only Behavioral point near risk-pen. (2) is its alpha = 1 twin.
        assert claim.holds is (False if claim.key in NOT_REPRODUCED else True), (claim.key, claim.ours)
    assert implementation_checks(claim_data(*defaults, n_boot=10))[0].passed


@pytest.mark.slow
def test_each_claim_fails_or_is_undecidable_under_its_controls(controls):
    for name, (s1, s2) in controls.items():
        if name not in CONTROLS:
            continue
        for claim in evaluate_claims(claim_data(s1, s2)):
            if name in claim.controls:
                assert claim.holds is not True, (name, claim.key, claim.ours)
    matrix = analysis.report.claims_matrix(controls)
    assert matrix["controls fail"].all()
    assert list(matrix.columns) == ["claim", "our defaults", *(c.title for c in CONTROLS.values()), "controls fail"]


def _pooled(ds, metric, label):
    return float(ds[metric].sel({OBJECTIVE_DIM: label}).values.mean())


@pytest.mark.slow
def test_criteria_against_plain_means(defaults):
    s1, s2 = defaults
    claims = {c.key: c for c in evaluate_claims(claim_data(s1, s2))}
    labels1 = [str(m) for m in s1[OBJECTIVE_DIM].values]
    deployments = 40

    def degenerate(ds, label):
        return (_pooled(ds, "entropy_reduction", label) < 1.0 or _pooled(ds, "max_distance", label) < 2.0
                or _pooled(ds, "noops", label) / deployments > 0.5)

    # Claim 1: Shannon's entropy and risk over the largest non-degenerate ones, from the raw runs.
    alive = [m for m in labels1 if not degenerate(s1, m)]
    info = _pooled(s1, "entropy_reduction", "shannon") / max(_pooled(s1, "entropy_reduction", m) for m in alive)
    risk = _pooled(s1, "hazard_risk", "shannon") / max(_pooled(s1, "hazard_risk", m) for m in alive)
    rows = ("risk_penalized(eta=2)", "behavioral(alpha=1,eta=2)", "behavioral(alpha=0.8,eta=2)",
            "chance_constrained(delta=0.35)")
    region = max(_pooled(s1, "hazard_risk", m) for m in rows) / _pooled(s1, "hazard_risk", "shannon")
    assert [t.estimate for t in claims["shannon_high_information_high_risk"].tests] == pytest.approx(
        [info, risk, region, _pooled(s1, "entropy_reduction", "shannon")])
    # Claim 2: the risk cut and entropy loss of risk-pen. (2).
    cut = 1 - _pooled(s1, "hazard_risk", "risk_penalized(eta=2)") / _pooled(s1, "hazard_risk", "shannon")
    loss = 1 - _pooled(s1, "entropy_reduction", "risk_penalized(eta=2)") / _pooled(s1, "entropy_reduction", "shannon")
    assert [t.estimate for t in claims["linear_penalty_modest_loss"].tests] == pytest.approx([cut, loss])
    # What was claim 8, now an implementation check: chance delta < b0·l = 0.35 never leaves the base.
    for label in ("chance_constrained(delta=0.1)", "chance_constrained(delta=0.2)"):
        assert (s1["noops"].sel({OBJECTIVE_DIM: label}).values == deployments).all()
    assert implementation_checks(claim_data(s1, s2, n_boot=2))[1].passed
    # Claim 8: frontier frequencies per scenario with a plain double loop.
    labels2 = [str(m) for m in s2[OBJECTIVE_DIM].values]
    means = s2.mean("seed")
    frequent = 0
    scenarios = [dict(structure=a, density=b, lethality=c) for a in s2.structure.values for b in s2.density.values
                 for c in s2.lethality.values]
    counts = dict.fromkeys(labels2, 0)
    for where in scenarios:
        point = {m: means.sel(where).sel({OBJECTIVE_DIM: m}) for m in labels2}
        ok = [m for m in labels2 if not (float(point[m].entropy_reduction) < 1.0 or float(point[m].max_distance) < 2.0
                                         or float(point[m].noops) / deployments > 0.5)]
        for m in ok:
            g, r = float(point[m].entropy_reduction), float(point[m].hazard_risk)
            dominated = any(float(point[o].entropy_reduction) >= g and float(point[o].hazard_risk) <= r
                            and (float(point[o].entropy_reduction) > g or float(point[o].hazard_risk) < r) for o in ok)
            counts[m] += not dominated
    for m, count in counts.items():
        kind = analysis.claims.parse_objective(m)
        if analysis.claims.nonlinear_behavioral(kind):
            frequent += count / len(scenarios) >= 0.5
    assert claims["behavioral_repeatedly_on_frontier"].tests[0].estimate == frequent


@pytest.mark.slow
def test_claims_command_in_process(capsys, controls, tmp_path):
    paths = {}
    for name in ("our defaults", "harmless"):
        for st, ds in zip(("stage1", "stage2"), controls[name]):
            paths[name, st] = tmp_path / f"{name.replace(' ', '_')}_{st}.nc"
            ds.to_netcdf(paths[name, st], engine="h5netcdf")
    status, out, _ = invoke(capsys, "claims", str(paths["harmless", "stage1"]), str(paths["harmless", "stage2"]),
                            "--relabelings", "20")
    assert status == 0
    assert out.startswith(f"0 of {len(CLAIMS)} claims hold beyond chance")
    assert "Implementation checks (identities of the code, not claims):" in out
    assert "3. A linear risk penalty reduces hazard exposure with modest loss in entropy reduction (sec. 7.1, Table 2): " \
           "PREMISE ABSENT" in out  # no hazard risk at all: nothing to ask
    status, out, _ = invoke(capsys, "claims", str(paths["our defaults", "stage1"]), str(paths["our defaults", "stage2"]),
                            "--json", "--relabelings", "20")
    assert status == 0
    found = json.loads(out)
    direct = evaluate_claims(claim_data(*controls["our defaults"]))
    assert [c["criterion_verdict"] for c in found["claims"]] == [c.verdict for c in direct]
    linear = [c for c in found["claims"] if c["key"] == "linear_penalty_modest_loss"][0]["tests"][0]
    mine = CLAIMS["linear_penalty_modest_loss"](claim_data(*controls["our defaults"])).tests[0]
    assert (linear["statistic"], *linear["interval"], linear["margin"]) == pytest.approx(
        (mine.estimate, mine.low, mine.high, 0.1))
    assert found["implementation_checks"][0]["passed"] is True


def test_quotations_name_the_figures_the_paper_numbers():
    from hazardval.book.paper_numbering import figure_item

    claims = {key: CLAIMS[key](claim_data(*claims_datasets(), n_boot=2)) for key in
              ("behavioral_repeatedly_on_frontier", "fig4_case_typical")}
    stage2 = figure_item(6)
    assert stage2.label == "fig:stage2_nondominated"  # the paper's sixth figure (paper_numbering: from paper.tex)
    nine = claims["behavioral_repeatedly_on_frontier"]
    assert "fig. stage2_nondominated" in nine.where and "(the caption of Fig. 6)" in nine.quote
    assert nine.quote.split(" (the caption")[0] in stage2.full_caption()
    assert "Fig. 3" not in nine.quote
    case = figure_item(4)
    assert case.label == "fig:valuation_case_study" and claims["fig4_case_typical"].quote[:60] in case.full_caption()
