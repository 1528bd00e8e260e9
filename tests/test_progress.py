"""Progress: tqdm bars, plain lines in a log, and from inside a notebook cell to the terminal
of ``hazardval reproduce`` (issue 15 item 5, issue 13 item 2)."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import nbformat
import pytest

from hazardval.experiments import progress as P

REPO = Path(__file__).resolve().parents[1]


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_a_log_gets_complete_lines_every_tenth_and_at_the_end(monkeypatch):
    log = io.StringIO()  # not a terminal
    bar = P.progress(1000, desc="stage1", unit="run", stream=log)
    assert isinstance(bar, P.LineBar)
    clock = Clock()
    clock.now = bar.last_print_t
    bar._time = clock
    for _ in range(1000):
        clock.now += 0.01  # 10 s in all: every tenth is more than the minimum interval apart
        bar.update(1)
    bar.close()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue()
    counts = [int(line.split("|")[2].split("/")[0]) for line in lines]
    assert counts == sorted(counts) and counts[-1] == 1000
    assert 10 <= len(lines) <= 12, lines  # the start, every tenth (the last one the end)
    assert all(line.startswith("stage1:") and "/1000" in line for line in lines)


def test_short_work_still_says_that_it_finished():
    log = io.StringIO()
    bar = P.progress(3, desc="short", unit="run", stream=log)
    bar.update(3)
    bar.close()
    assert log.getvalue().splitlines()[-1].startswith("short: 100%")


def test_disabled_progress_writes_nothing(monkeypatch):
    monkeypatch.delenv(P.NOTEBOOK_ENV, raising=False)
    log = io.StringIO()
    bar = P.progress(10, enabled=False, stream=log)
    bar.update(10)
    bar.close()
    assert log.getvalue() == ""


def test_a_terminal_gets_a_tqdm_bar():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal = Terminal()
    bar = P.progress(10, desc="x", stream=terminal)
    for _ in range(10):
        bar.update(1)
    bar.close()
    shown = terminal.getvalue()
    # A terminal's bar redraws one line in place (carriage returns, no newline per update) and
    # ends on the finished count; a log would get complete lines instead.
    assert "\r" in shown and shown.count("\n") <= 1, repr(shown)
    assert shown.rstrip().split("\r")[-1].startswith("x: 100%") and "10/10" in shown, repr(shown)


CELL = textwrap.dedent("""
    from hazardval.experiments.progress import progress
    bar = progress(50, enabled=False, desc="sweep", unit="run")
    for _ in range(50):
        bar.update(1)
    bar.close()
    print("cell done")
""")


@pytest.mark.slow
def test_a_long_cell_reports_to_the_terminal_of_reproduce_and_not_into_the_page(tmp_path):
    notebook = nbformat.v4.new_notebook()
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    # A default holding "=" (as objective labels do) makes papermill's own reader warn.
    notebook.cells = [nbformat.v4.new_code_cell('x = 1\nlabel = "behavioral(alpha=0.8,eta=2)"',
                                                metadata={"tags": ["parameters"]}),
                      nbformat.v4.new_code_cell("y = x + 1"), nbformat.v4.new_code_cell(CELL)]
    (tmp_path / "src").mkdir()
    nbformat.write(notebook, str(tmp_path / "src" / "demo.ipynb"))
    script = ("from hazardval.book.reproduce import run_notebook; "
              f"run_notebook('demo', {{'x': 2}}, notebooks_dir={str(tmp_path / 'src')!r}, book_dir={str(tmp_path)!r}, "
              f"output={str(tmp_path / 'out.ipynb')!r})")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])))
    env.pop("PYTEST_CURRENT_TEST", None)  # ipykernel captures the descriptors only outside pytest
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    # Named by notebook and cell (the page's In [n], after papermill's injected cell); complete lines,
    # as the stream is a pipe.
    reported = [line for line in lines if line.startswith("demo cell [4] sweep:")]
    page = nbformat.read(str(tmp_path / 'out.ipynb'), as_version=4)
    assert reported, (done.stderr, page.cells[-1].outputs)
    assert reported[-1].startswith("demo cell [4] sweep: 100%") and "50/50" in reported[-1]
    # Quiet otherwise: no kernel ERROR or WARNING line on a successful run.
    assert not [line for line in lines if "ERROR" in line or "WARNING" in line], done.stderr
    assert [line for line in lines if not line.startswith("demo cell [4] sweep:")] == [], done.stderr
    page = nbformat.read(str(tmp_path / "out.ipynb"), as_version=4)
    texts = "".join(output.get("text", "") for cell in page.cells for output in cell.get("outputs", []))
    assert "cell done" in texts and "sweep" not in texts
