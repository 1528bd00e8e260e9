"""The rerun page's commands work as written (issue 15 items 3 and 4).

* every command of the page's "one question, one command" table runs (at ``--quick`` size:
  the seed count is cut, nothing else), reruns the page it names (and the report that
  reads it), and that page states the changed setting, read from its dataset;
* the plain-papermill recipe with a misspelt parameter fails, leaves the last good page in
  place, and the failed page, put in place anyway, cannot reach the built book.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from hazardval.book import provenance
from hazardval.cli import main

import sweep_helpers as H

REPO = Path(__file__).resolve().parents[1]
RERUN = REPO / "book" / "rerun.md"
#: What each question's page must then say (in its settings sentence).
SAYS = {"density": "density: 0.2 (the paper: 0.1)", "lethality": "lethality: 0.9 (the paper: 0.5, 0.7, 0.9)",
        "seeds": "seeds: 7 (the paper: 100)", "horizon": "planning horizon H: 8 (our default: 5)",
        "objective": "It adds Beh. risk (α=0.7, η=3) to the paper's objectives."}


def question_commands() -> dict:
    """``{question: command}`` of the rerun page's table."""
    rows = re.findall(r"^\| ([^|]+?) \| `(hazardval reproduce [^`]+)` \|$", RERUN.read_text(), re.M)
    return dict(rows)


def test_the_page_answers_each_common_question_with_one_command():
    questions = question_commands()
    assert len(questions) == len(SAYS)
    for word in SAYS:
        assert any(word in question for question in questions), word
    for command in questions.values():
        assert " --only " in command and " -p " in command


#: The readers of the stages that no command here checks, left out of each run (they would add half a minute each).
NOT_CHECKED = ["--skip", "07_explorer", "--skip", "08_your_objective"]


def _reproduce(capsys, root, argv):
    with pytest.raises(SystemExit) as done:
        main(argv[1:] + ["--root", str(root), "--quick", "--no-build", "--no-progress", *NOT_CHECKED])
    captured = capsys.readouterr()
    assert done.value.code == 0, captured.err
    return captured.out


def _outputs(page) -> str:
    notebook = nbformat.read(str(page), as_version=4)
    return "".join(str(o.get("text", "")) + str(o.get("data", {}).get("text/markdown", ""))
                   for c in notebook.cells if c.cell_type == "code" for o in c.get("outputs", []))


@pytest.fixture(scope="module")
def quick_book(tmp_path_factory):
    root = tmp_path_factory.mktemp("rerun") / "repo"
    shutil.copytree(REPO / "notebooks", root / "notebooks")
    (root / "book").mkdir()
    shutil.copy2(REPO / "_config.yml", root / "_config.yml")
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--root", str(root), "--quick", "--no-build", "--no-progress", "--only", "03_stage1",
              "--only", "04_stage2", "--only", "05_reproduction_report", *NOT_CHECKED])
    assert done.value.code == 0
    return root


@pytest.mark.slow
@pytest.mark.xdist_group("rerun_page")  # one worker builds this module's book once
@pytest.mark.parametrize("word", list(SAYS))
def test_each_command_of_the_page_works_and_its_page_says_so(quick_book, capsys, word):
    question, command = next((q, c) for q, c in question_commands().items() if word in q)
    argv = shlex.split(command.replace("seeds=200", "seeds=7"))  # --quick-sized
    name = argv[argv.index("--only") + 1]
    out = _reproduce(capsys, quick_book, argv)
    assert f"running {name}" in out and "running 05_reproduction_report" in out
    for other in ("01_theory", "02_case_study", "06_calibration", "04_stage2" if name == "03_stage1" else "03_stage1"):
        assert f"running {other}" not in out
    page = quick_book / "book" / f"{name}.ipynb"
    assert provenance.page_failure(page) is None
    sentence = next(line for line in _outputs(page).splitlines() if "It departs from the paper's" in line)
    assert SAYS[word] in sentence, sentence
    assert provenance.stale_pages(quick_book / "book", ["05_reproduction_report"]) == {}


@pytest.mark.slow
@pytest.mark.xdist_group("rerun_page")
def test_a_misspelt_plain_papermill_run_cannot_reach_the_built_book(quick_book, capsys):
    book = quick_book / "book"
    good = (book / "03_stage1.ipynb").read_bytes()
    # The page's recipe with a misspelt parameter (seed for seeds).
    recipe = ("papermill ../notebooks/03_stage1.ipynb 03_stage1.new.ipynb -p seed 20 "
              "&& mv 03_stage1.new.ipynb 03_stage1.ipynb")
    papermill = str(Path(sys.executable).with_name("papermill"))
    done = subprocess.run(recipe.replace("papermill", papermill, 1), shell=True, cwd=book, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode != 0
    assert "has no parameter 'seed'" in done.stderr + done.stdout
    assert (book / "03_stage1.ipynb").read_bytes() == good  # the last good page is in place
    # Put in place anyway: hazardval build refuses it in one line naming the page and the cell.
    shutil.move(book / "03_stage1.new.ipynb", book / "03_stage1.ipynb")
    with pytest.raises(SystemExit) as refused:
        main(["build", "--root", str(quick_book)])
    assert refused.value.code == 2
    H.one_line_error_text(capsys.readouterr().err, "03_stage1.ipynb is a failed run", "cell 3",
                          "has no parameter 'seed'")
    assert not (book / "_build").exists()
    (book / "03_stage1.ipynb").write_bytes(good)
