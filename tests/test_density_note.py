"""A Stage 1 rerun at another density rewrites the page's own words (slow tier).

After ``-p '03_stage1:densities=[0.2]'`` the page states the density it ran, read from its
dataset, never the paper's "density 0.10"; beside Table 2 it says that the paper's numbers are
for density 0.1 and this build ran 0.2, and it shows no relative error (the settings differ).
At the paper's settings the relative errors are there and the note is not.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

from hazardval.book import reproduce as rp

pytestmark = pytest.mark.slow

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
NOTE = "the paper's numbers are for density 0.1; this build ran 0.2"


def _page_text(path) -> tuple[str, list]:
    """The page as a reader gets it: its Markdown cells and its outputs' text; and its tables' items."""
    notebook = nbformat.read(str(path), as_version=4)
    parts, tables = [], []
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            parts.append(cell.source)
            continue
        for output in cell.get("outputs", []):
            data = output.get("data", {})
            parts.append(str(output.get("text", "")) + str(data.get("text/markdown", "")))
            item = output.get("metadata", {}).get("hazardval")
            if item and item.get("kind") == "table":
                tables.append(item)
    return "\n".join(parts), tables


def _table2(tables):
    return next(t for t in tables if t.get("title") == "Table 2")


@pytest.mark.parametrize("densities", [[0.2], None])
def test_stage1_page_states_the_density_it_ran(tmp_path, densities):
    parameters = {"seeds": 2, "workers": 1, "n_boot": 50}
    if densities is not None:
        parameters["densities"] = densities
    rp.run_notebook("03_stage1", parameters, notebooks_dir=NOTEBOOKS, book_dir=tmp_path, progress=False)
    text, tables = _page_text(tmp_path / "03_stage1.ipynb")
    table2 = _table2(tables)
    cells = [c["text"] for row in table2["body"] for c in row if isinstance(c, dict)]
    if densities:
        assert "density 0.10" not in text and "density 0.1 " not in text.replace(NOTE, "")
        assert "at density 0.20 and lethality 0.70" in text
        assert "density: 0.2 (the paper: 0.1)" in text
        assert NOTE in table2["differs"]  # beside the table, in the PDF too
        assert cells and not any("%" in c or "·" in c for c in cells), cells[:3]  # no relative error
        assert not any("err-" in c["class"] for row in table2["body"] for c in row if isinstance(c, dict))
    else:
        assert "at density 0.10 and lethality 0.70" in text
        assert "the paper's numbers are for" not in text
        assert all("·" in c and "%" in c for c in cells), cells[:3]  # ours beside the paper's, with the error
