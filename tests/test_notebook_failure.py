"""A failed notebook says what to do next: discard a stale checkpoint, rerun it after the fix, or build without it."""

from types import SimpleNamespace

from hazardval.book.reproduce import Again, _kept_failure, failure_remedy


def _failure(tmp_path, ename):
    error = SimpleNamespace(ename=ename, evalue="checkpoint stage1.nc.partial was made with other parameters",
                            cell=4, line="dataset = run_stage(...)")
    return _kept_failure(error, SimpleNamespace(book=tmp_path, copy=tmp_path / "copy"), "03_stage1")


def test_a_stale_checkpoint_names_the_notebook_parameter_that_discards_it(tmp_path):
    line = _failure(tmp_path, "CheckpointError").one_line()
    assert "\n" not in line
    assert "notebook 03_stage1 failed in cell 4" in line
    assert "delete the checkpoint or pass -p 03_stage1:fresh=true" in line
    assert "hazardval reproduce --only 03_stage1 -p 03_stage1:fresh=true" in line


def test_other_failures_carry_no_checkpoint_remedy(tmp_path):
    failure = _failure(tmp_path, "ZeroDivisionError")
    assert "fresh" not in failure.one_line()


def test_every_failure_says_how_to_rerun_it_and_how_to_build_without_it(tmp_path):
    remedy = _failure(tmp_path, "StaleProfileError").remedy
    assert remedy == ("rerun it after the fix: hazardval reproduce --only 03_stage1; or build the book without it: "
                      "hazardval reproduce --skip 03_stage1")


def test_the_remedy_repeats_the_options_that_make_the_pages():
    again = Again(quick=True, profile="defaults", assignments={"06_calibration": {"budget": "8"},
                                                           "03_stage1": {"seeds": "2"}})
    remedy = failure_remedy(["06_calibration"], again)
    # --only keeps the failed page's own -p (another's is refused with --only); --skip keeps the others'.
    assert ("rerun it after the fix: hazardval reproduce --only 06_calibration --quick --profile defaults "
            "-p 06_calibration:budget=8;") in remedy
    assert remedy.endswith("hazardval reproduce --skip 06_calibration --quick --profile defaults -p 03_stage1:seeds=2")
    assert "them" in failure_remedy(["02_case_study", "06_calibration"])
    # Values given from Python are written as -p reads them.
    remedy = failure_remedy(["03_stage1"], Again(assignments={"03_stage1": {"seeds": 2, "objectives": ["a", "b"]}}))
    assert "-p 03_stage1:seeds=2 -p '03_stage1:objectives=[\"a\", \"b\"]'" in remedy
