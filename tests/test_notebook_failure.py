"""A notebook that failed on a checkpoint of other parameters says how to discard it from reproduce."""

from types import SimpleNamespace

from hazardval.book.reproduce import _kept_failure


def _failure(tmp_path, ename):
    error = SimpleNamespace(ename=ename, evalue="checkpoint stage1.nc.partial was made with other parameters",
                            cell=4, line="dataset = run_stage(...)")
    return _kept_failure(error, SimpleNamespace(book=tmp_path, copy=tmp_path / "copy"), "03_stage1")


def test_a_stale_checkpoint_names_the_notebook_parameter_that_discards_it(tmp_path):
    line = _failure(tmp_path, "CheckpointError").one_line()
    assert "\n" not in line
    assert "notebook 03_stage1 failed in cell 4" in line
    assert line.endswith("delete the checkpoint or pass -p 03_stage1:fresh=true")


def test_other_failures_carry_no_checkpoint_remedy(tmp_path):
    failure = _failure(tmp_path, "ZeroDivisionError")
    assert failure.remedy is None and "fresh" not in failure.one_line()
