"""The PDF supplement of the quick book, typeset (slow tier).

- poppler (``pdfinfo``, ``pdftotext``) and pypdf (strict) read it without an error or a warning;
- no page is under a fifth full except a chapter's last (pages rendered with ``pdftoppm``);
- Tables 2 and 3 each stand whole on one page (a table that fits a page is never split);
- every figure prints its smallest text at 7 pt or more.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow


def _pdf(quick_book) -> Path:
    _, html = quick_book
    return html / "hazardval-supplement.pdf"


def _require(tool):
    if shutil.which(tool) is None:
        pytest.skip(f"{tool} not installed (apt-get install poppler-utils)")


def test_poppler_and_pypdf_read_it_without_errors(quick_book):
    import warnings

    from pypdf import PdfReader

    pdf = _pdf(quick_book)
    _require("pdftotext")
    for command in (["pdfinfo", str(pdf)], ["pdftotext", str(pdf), "-"]):
        done = subprocess.run(command, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0 and done.stderr.strip() == "", (command[0], done.stderr[:300])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        reader = PdfReader(str(pdf), strict=True)
        assert len(reader.pages) >= 20 and all(page.extract_text() for page in reader.pages)


def _fill(pdf, tmp_path) -> list[float]:
    """Per page, how far down its text area the content reaches (0: empty, 1: full)."""
    subprocess.run(["pdftoppm", "-r", "20", "-gray", str(pdf), str(tmp_path / "p")], check=True, timeout=300)
    fills = []
    for image in sorted(tmp_path.glob("p-*.pgm")):
        data = image.read_bytes()
        magic, width, height, _, pixels = data.split(maxsplit=4)
        width, height = int(width), int(height)
        pixels = pixels[-width * height:]
        top, bottom = int(height * 2.2 / 29.7), int(height * (1 - 2.0 / 29.7))  # the text area (A4 margins)
        rows = [y for y in range(top + 2, bottom) if min(pixels[y * width:(y + 1) * width]) < 200]
        fills.append((max(rows) - top) / (bottom - top) if rows else 0.0)
    return fills


def test_no_page_under_a_fifth_full_but_a_chapters_last(quick_book, tmp_path):
    from pypdf import PdfReader

    pdf = _pdf(quick_book)
    _require("pdftoppm")
    reader = PdfReader(str(pdf))
    starts = sorted({reader.get_destination_page_number(o) for o in reader.outline if not isinstance(o, list)})
    lasts = {s - 1 for s in starts[1:]} | {len(reader.pages) - 1}
    fills = _fill(pdf, tmp_path)
    assert len(fills) == len(reader.pages)
    short = [(page + 1, round(f, 2)) for page, f in enumerate(fills) if f < 0.2 and page not in lasts and page > 0]
    assert short == [], f"pages under a fifth full (not a chapter's last): {short}"


def test_tables_2_and_3_stand_whole_on_one_page(quick_book):
    from pypdf import PdfReader

    reader = PdfReader(str(_pdf(quick_book)))
    texts = [" ".join(page.extract_text().split()) for page in reader.pages]
    for number in (2, 3):
        head = next(k for k, t in enumerate(texts) if f"Table {number}. Stage" in t)
        # The table's last row (CC or the last Behavioral row) and its legend are on the caption's page.
        assert "BR: Behavioral risk" in texts[head], (number, head + 1)


def test_every_figure_prints_text_of_7_pt_or_more(quick_book):
    from hazardval.book.pdf import MIN_FIGURE_TEXT_PT, figure_text_pt

    root, _ = quick_book
    measured = 0
    for svg in sorted((root / "book" / "data").glob("*.svg")):
        size = figure_text_pt(svg)
        if size is None:
            continue
        measured += 1
        assert size >= MIN_FIGURE_TEXT_PT - 0.01, (svg.name, round(size, 2))
    assert measured >= 10
