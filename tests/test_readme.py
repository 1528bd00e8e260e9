"""Every Python snippet of the README and of the rerun page runs as written (issue 15 item 7).

The README's Python blocks run in order as one script, the rerun page's (but the one
that needs a dask scheduler) as another, each in a fresh Python process in an empty
folder, so nothing but what the snippets import and define is there.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def python_blocks(path) -> list:
    """The ```python blocks of a Markdown file, in order."""
    return BLOCK.findall(Path(path).read_text())


def test_the_readme_has_python_snippets_and_the_extractor_finds_them():
    blocks = python_blocks(REPO / "README.md")
    assert len(blocks) >= 2
    assert any("hv.plan(" in block for block in blocks)
    assert python_blocks(REPO / "book" / "rerun.md")


def _run(script, tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])))
    return subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=1800)


@pytest.mark.slow
def test_every_readme_snippet_runs_as_written(tmp_path):
    done = _run("\n\n".join(python_blocks(REPO / "README.md")), tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]


@pytest.mark.slow
def test_every_rerun_page_snippet_runs_as_written(tmp_path):
    blocks = [block for block in python_blocks(REPO / "book" / "rerun.md") if "SCHEDULER" not in block]
    done = _run("\n\n".join(blocks), tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
