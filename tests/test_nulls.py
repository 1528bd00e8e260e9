"""The claims' null models and data-level controls, each shown failing on data made to fail it.

Oracles: Holm's rule worked by hand, the exact relabeling probability of a claim counted over
every permutation with itertools, frontier points counted with plain loops, and paired runs
built so that only their pairing separates the objectives.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pandas as pd
import pytest

from hazardval import cli
from hazardval.analysis import nulls, verdicts
from hazardval.analysis.claims import (CLAIMS, CONTROLS, STATEMENTS, DEGENERACY_OFF, claim_data, distinct_points, evaluate_claims,
                                       input_problems, own_points)
from hazardval.experiments.schema import OBJECTIVE_DIM

from test_analysis import make
from test_claims_controls import claims_datasets, invoke


def _by_key(data):
    return {c.key: c for c in evaluate_claims(data)}


# --------------------------------------------------------------------------- Holm
def test_holm_against_the_rule_worked_by_hand():
    # Sorted: a 0.01 x 3 = 0.03; c 0.03 x 2 = 0.06; b 0.04 x 1 = 0.04 -> max(0.06, 0.04) = 0.06.
    found = nulls.holm({"a": 0.01, "b": 0.04, "c": 0.03}, alpha=0.05)
    assert found["a"] == pytest.approx((0.03, True))
    assert found["c"] == pytest.approx((0.06, False))
    assert found["b"] == pytest.approx((0.06, False))  # step-down: stops at c, so b is not rejected either
    assert nulls.p_value(0, 999) == pytest.approx(0.001) and nulls.p_value(999, 999) == 1.0


# --------------------------------------------------------------------------- relabelings
def test_a_relabeling_is_one_permutation_for_every_metric_and_seed():
    s1, s2 = claims_datasets(noise=3.0, seeds=6)
    data = claim_data(s1, s2, n_boot=3)
    rng = np.random.default_rng(5)
    order = np.random.default_rng(5).permutation(s1.sizes[OBJECTIVE_DIM])
    moved = nulls.relabeled(data, rng)
    for metric in ("entropy_reduction", "hazard_risk", "losses"):
        plain = s1[metric].mean(("structure", "density", "lethality", "seed")).values  # per objective, dataset order
        assert moved.means1.pooled[metric][0] == pytest.approx(plain[order], rel=1e-12)
    assert moved.means1.weights.shape[0] == 1  # the data alone: a relabeling's estimates, no resamples


def _exact_clearing_share(key, s1, s2):
    """The share of all Stage 1 orders under which claim ``key``'s estimates clear its margins (itertools)."""
    labels = list(s1[OBJECTIVE_DIM].values)
    cleared = []
    for order in itertools.permutations(range(len(labels))):
        moved = s1.isel({OBJECTIVE_DIM: list(order)}).assign_coords({OBJECTIVE_DIM: labels})
        data = claim_data(moved, s2, n_boot=1)
        cleared.append(CLAIMS[key](data).clears is True)
    return np.mean(cleared)


@pytest.mark.slow
def test_the_monte_carlo_null_matches_exact_enumeration():
    s1, s2 = claims_datasets()
    # Claim 3 clears when "shannon" holds Shannon's runs and "risk_penalized(eta=2)" one of the two (38, 20)
    # copies: 1/5 x 2/4 = 0.1 of the 120 orders of Stage 1 (Stage 2 is not read).
    exact = _exact_clearing_share("linear_penalty_modest_loss", s1, s2)
    assert exact == pytest.approx(0.1)
    counts = nulls.relabeling_counts(claim_data(s1, s2, n_boot=2), 2000, seed=3)
    share = counts["linear_penalty_modest_loss"] / 2000
    assert abs(share - exact) < 4 * math.sqrt(exact * (1 - exact) / 2000)  # Stage 2 permuted too, unread


def _line_of_behavioral_points(count=10):
    """Stage 1: Shannon, risk-pen. (2) and ``count`` nonlinear Behavioral settings on one descending line."""
    s1 = {"shannon": {"entropy_reduction": 40.0, "hazard_risk": 30.0}}
    for k, alpha in enumerate((0.3, 0.5, 0.65, 0.8, 1.25, 1.5, 2.0)):
        for j, eta in enumerate((0.5, 1.0)):
            if len(s1) <= count:
                s1[f"behavioral(alpha={alpha},eta={eta})"] = {"entropy_reduction": 39.0 - 2 * (2 * k + j),
                                                             "hazard_risk": 29.0 - 2 * (2 * k + j)}
    s1["risk_penalized(eta=2)"] = {"entropy_reduction": 39.5, "hazard_risk": 29.5}  # on the line, near its top
    return s1


@pytest.mark.slow
def test_a_label_free_claim_does_not_beat_random_relabelings():
    # Nearly every setting is nonlinear Behavioral and on the frontier: wherever the labels fall, two Behavioral
    # points lie below the linear penalty's risk. Made to fail the relabeling null.
    s1 = _line_of_behavioral_points()
    data = claim_data(make(s1, seeds=3), claims_datasets()[1], n_boot=50)
    claim = CLAIMS["behavioral_beyond_linear_penalty"](data)
    assert claim.holds is True  # the criterion holds on the data ...
    counts = nulls.relabeling_counts(data, 200, seed=1)
    assert counts[claim.key] / 200 > 0.5  # ... and in most relabelings
    found = {v.claim.key: v for v in verdicts.claim_verdicts(data, n_relabelings=200)}
    assert found[claim.key].final == "holds, not beyond chance"


# --------------------------------------------------------------------------- identical objectives
def test_every_claim_fails_outright_when_every_objective_is_shannon():
    s1, s2 = claims_datasets(noise=2.0, seeds=6)
    data = claim_data(s1, s2, n_boot=100)
    same = nulls.identical_objectives(data)
    shannon = data.means1.index("shannon")
    assert same.means1.pooled["hazard_risk"] == pytest.approx(
        np.repeat(data.means1.pooled["hazard_risk"][:, [shannon]], len(data.means1.labels), axis=1), rel=1e-12)
    original = _by_key(data)
    for claim in evaluate_claims(same):
        if original[claim.key].verdict == "premise absent":  # the hand-built Stage 2 has no chance-constrained row
            assert claim.key == "pareto_competitive_with_chance" and claim.verdict == "premise absent"
            continue
        assert claim.verdict == "does not hold", (claim.key, claim.ours)


def test_the_frontier_counts_distinct_points_not_ties():
    # Four copies of one point beside Shannon: the old count said 5 methods on the frontier; there are 2 points.
    copy = {"entropy_reduction": 20.0, "hazard_risk": 9.0}
    s1 = {label: dict(copy) for label in ("risk_penalized(eta=2)", "behavioral(alpha=1,eta=2)",
                                          "behavioral(alpha=0.8,eta=2)", "chance_constrained(delta=0.35)")}
    claim = CLAIMS["valuation_reshapes_frontier"](claim_data(*claims_datasets(s1), n_boot=20))
    assert claim.tests[0].estimate == 2 and claim.holds is False
    gain = np.array([[40.0, 20, 20, 20, 8]])
    risk = np.array([[30.0, 9, 9, 9, 5]])
    members = np.array([[True, True, True, True, False]])
    plain = {(g, r) for g, r, m in zip(gain[0], risk[0], members[0]) if m}
    assert distinct_points(gain, risk, members)[0] == len(plain)
    # A point of its own: not shared with a method outside the label's indices (loops).
    own = own_points(gain, risk, [1, 4])
    assert own[0].tolist() == [not any(gain[0, i] == gain[0, j] and risk[0, i] == risk[0, j] for j in (0, 2, 3))
                               for i in (1, 4)] == [False, True]


# --------------------------------------------------------------------------- seed shuffle
def _paired_runs(seeds=40):
    """Stage 1 whose Shannon and Beh. (0.8, 2) runs have the same realized shares, one seed apart.

    Run k of Shannon realizes share q_k, of Beh. (0.8, 2) q_k + 0.001: paired, Shannon is the smaller in
    every run; the two sets of shares are nearly the same, so unpaired the comparison is a coin.
    """
    shares = np.random.default_rng(2).uniform(0.3, 0.9, size=(1, seeds))
    planned = 100.0
    s1 = {"behavioral(alpha=0.8,eta=2)": {"observations": planned * (shares + 0.001), "planned_observations": planned},
          "shannon": {"observations": planned * shares, "planned_observations": planned,
                      "entropy_reduction": 40.0, "hazard_risk": 30.0}}
    return s1


def test_the_seed_shuffle_breaks_a_claim_about_paired_runs():
    s1, s2 = claims_datasets(_paired_runs(), seeds=40)
    data = claim_data(s1, s2, n_boot=200)
    claim = CLAIMS["fig4_case_typical"](data)
    assert claim.tests[0].estimate == 1.0 and claim.holds is True  # paired: Shannon's share smaller in every run
    shuffled = CLAIMS["fig4_case_typical"](nulls.seed_shuffled(data, np.random.default_rng(0)))
    assert shuffled.tests[0].estimate < 0.75 and shuffled.holds is not True  # unpaired: about half
    kept = nulls.seed_shuffled(data, np.random.default_rng(0))
    for metric in ("entropy_reduction", "observations"):  # every mean is kept
        assert kept.means1.pooled[metric][0] == pytest.approx(data.means1.pooled[metric][0], rel=1e-12)


# --------------------------------------------------------------------------- scenario controls
def test_the_blind_control_reads_its_claims_with_the_filter_off():
    blind = {"shannon": {"entropy_reduction": 0.03}}  # below the 1-nat degeneracy threshold
    s1, s2 = claims_datasets(blind)
    assert CLAIMS["linear_penalty_modest_loss"](claim_data(s1, s2, n_boot=20)).verdict == "premise absent"
    assert CONTROLS["blind"].degeneracy == DEGENERACY_OFF
    decided = CLAIMS["linear_penalty_modest_loss"](verdicts.control_claim_data("blind", s1, s2, n_boot=20))
    # Filter off: risk-pen.'s 38 nats against Shannon's 0.03 is no "modest loss" but a gain: decided, not blanked.
    assert decided.premise and decided.verdict == "holds"
    assert CLAIMS["risk_aware_fewer_hazard_losses"](verdicts.control_claim_data("blind", s1, s2, n_boot=20)).premise
    # Shannon still has the largest entropy reduction, but 0.03 nats is no exploring at all: a decided failure.
    high = CLAIMS["shannon_high_information_high_risk"](verdicts.control_claim_data("blind", s1, s2, n_boot=20))
    assert high.verdict == "does not hold" and [t.holds for t in high.tests][-1] is False


# --------------------------------------------------------------------------- bad input
def test_a_missing_objective_is_one_line_and_its_claims_premise_absent():
    s1, s2 = claims_datasets()
    lacking = s1.sel({OBJECTIVE_DIM: [m for m in s1[OBJECTIVE_DIM].values if m != "risk_penalized(eta=2)"]})
    assert input_problems(lacking, s2) == [
        "stage1 lacks risk_penalized(eta=2): the claims that need them have their premise absent"]
    claims = _by_key(claim_data(lacking, s2, n_boot=10))
    assert claims["linear_penalty_modest_loss"].verdict == "premise absent"
    assert "needs risk_penalized(eta=2)" in claims["linear_penalty_modest_loss"].ours
    assert claims["shannon_high_information_high_risk"].verdict == "premise absent"  # it reads the table's rows
    assert claims["behavioral_nonlinear_regimes"].verdict != "premise absent"  # it does not
    late = s2.assign_coords(seed=s2["seed"].values + 100)
    assert input_problems(s1, late) == ["the stages' seeds differ (stage1 from 0, stage2 from 100): their sweeps are "
                                        "not the same worlds; the claims reading both stages pool them as given"]
    assert input_problems(s2.assign_attrs(stage="stage2"), s2)[0].startswith("the stage1 dataset is a stage2 sweep")


def test_claims_command_names_what_is_missing_in_one_line(capsys, tmp_path):
    s1, s2 = claims_datasets()
    paths = [tmp_path / "s1.nc", tmp_path / "s2.nc"]
    from hazardval.experiments import write_dataset  # with its checksum: load_dataset refuses one without

    write_dataset(s1.sel({OBJECTIVE_DIM: [m for m in s1[OBJECTIVE_DIM].values if m != "shannon"]}), paths[0])
    write_dataset(s2, paths[1])
    status, out, err = invoke(capsys, "claims", *map(str, paths), "--json", "--relabelings", "5")
    assert status == 0 and err == "hazardval claims: stage1 lacks shannon: the claims that need them have their " \
                                  "premise absent\n"
    found = json.loads(out)
    stage1_claims = [c for c in found["claims"] if c["key"] == "linear_penalty_modest_loss"][0]
    assert stage1_claims["verdict"] == "premise absent"
    entry = [c for c in found["claims"] if c["key"] == "stage2_behavioral_conservative"][0]
    assert set(entry) >= {"verdict", "tests", "null_model", "controls"}
    assert set(entry["tests"][0]) >= {"statistic", "interval", "margin"}
    assert set(entry["null_model"]) >= {"kind", "p_value", "holm_p"}
    # Without Stage 1's Shannon there is nothing to copy: the identical control's premise is absent too.
    assert entry["controls"][0] == {"control": "every objective's runs are Shannon's", "verdict": "premise absent"}


# --------------------------------------------------------------------------- the headline
def test_the_headline_counts_claims_holding_under_every_reading():
    keys = list(CLAIMS)[:4]
    matrix = pd.DataFrame({"our defaults": [True, True, True, False], "restart=base": [True, None, True, True],
                           "chance_risk=total": [False, False, False, False]}, index=keys).astype(object)
    found = verdicts.robustness_headline(matrix, ["our defaults", "restart=base"],
                                         {keys[0]: False, keys[2]: True})
    # Worked by hand: claims 1 and 3 hold in both readings (the counterfactual is not a reading); of them 3 can fail.
    assert found["holding"] == [keys[0], keys[2]] and found["can_fail"] == [keys[2]]
    assert found["sentence"].startswith("2 of 4 claims hold under every one of the 2 readings we tried; this one "
                                        "can fail")
    title = STATEMENTS[keys[2]].partition(":")[0]
    assert found["sentence"].endswith(f": claim 3 ({title}).") and keys[2] not in found["sentence"]
    none = verdicts.robustness_headline(matrix, ["our defaults"], {})["sentence"]
    assert none.startswith("3 of 4 claims hold under every one of the 1 readings we tried; none of them can fail (")


def test_the_matrix_file_round_trips_to_the_same_headline(tmp_path):
    keys = list(CLAIMS)[:3]
    matrix = pd.DataFrame({"our defaults": [True, True, None], "prior=density": [True, False, True],
                           "chance_risk=total": [False, True, True]}, index=keys).astype(object)
    matrix.attrs.update(seeds_stage1=50, seeds_stage2=20)
    kinds = {"our defaults": "defaults", "prior=density": "single", "chance_risk=total": "counterfactual"}
    path = tmp_path / "claims_robustness.csv"
    verdicts.matrix_file_frame(matrix, kinds, {keys[0]: True}).to_csv(path)
    text = verdicts.headline_from_csv(path)
    # Claim 1 alone holds under both readings (the counterfactual column is left out) and it can fail.
    assert text == (f"1 of 3 claims holds under every one of the 2 readings we tried; it can "
                    f"fail (a decided failure on a control, and beyond chance against their null model at "
                    f"our defaults): claim 1 ({STATEMENTS[keys[0]].partition(':')[0]}). (Stage 1 at 50 seeds per "
                    "structure, Stage 2 at 20 per scenario, on seeds no search saw.)")


@pytest.mark.slow
def test_the_headline_directive_states_the_matrix_file_at_build_time(tmp_path):
    from sphinx.application import Sphinx

    src = tmp_path / "src"
    (src / "data").mkdir(parents=True)
    (src / "conf.py").write_text('extensions = ["myst_parser", "hazardval.book.sphinx_ext"]\n'
                                 'myst_enable_extensions = ["colon_fence"]\nexclude_patterns = ["data"]\n')
    (src / "index.md").write_text("# Title\n\n```{hazardval-headline}\n```\n\n(claims-readings)=\n## Matrix\n")
    keys = list(CLAIMS)[:2]
    matrix = pd.DataFrame({"our defaults": [True, False]}, index=keys).astype(object)
    matrix.attrs.update(seeds_stage1=50, seeds_stage2=20)
    verdicts.matrix_file_frame(matrix, {"our defaults": "defaults"}, {keys[0]: True}).to_csv(
        src / "data" / "claims_robustness.csv")
    app = Sphinx(str(src), str(src), str(tmp_path / "out"), str(tmp_path / "doctrees"), "html", status=None,
                 warning=None, freshenv=True)
    app.build()
    page = (tmp_path / "out" / "index.html").read_text()
    assert "1 of 2 claims holds under every one of the 1 readings we tried" in page
    assert 'href="#claims-readings"' in page  # the matrix, one click away


def test_the_pdf_chapter_opens_with_the_headline_the_html_shows(tmp_path):
    import nbformat

    from hazardval.book import pdf

    keys = list(CLAIMS)[:2]
    matrix = pd.DataFrame({"our defaults": [True, False], "prior=density": [True, True]}, index=keys).astype(object)
    matrix.attrs.update(seeds_stage1=50, seeds_stage2=20)
    (tmp_path / "data").mkdir()
    verdicts.matrix_file_frame(matrix, {"our defaults": "defaults", "prior=density": "single"},
                               {keys[0]: True}).to_csv(tmp_path / "data" / "claims_robustness.csv")
    page = tmp_path / "05_report.ipynb"
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(
        "# Report\n\n```{hazardval-headline}\n```\n\nThe lead's second paragraph.")]), page)
    chapter = "".join(pdf.notebook_chapter(page, tmp_path, tmp_path / "work"))
    # Claim 1 alone holds under both readings and can fail (worked by hand, as above); no fence is left raw.
    assert "1 of 2 claims holds under every one of the 2 readings we tried; it can fail" in chapter
    assert "hazardval-headline" not in chapter and "The lead's second paragraph." in chapter
    (tmp_path / "data" / "claims_robustness.csv").unlink()
    assert "which this build has not run" in "".join(pdf.notebook_chapter(page, tmp_path, tmp_path / "work"))
