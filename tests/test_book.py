"""The real book, end to end: ``hazardval reproduce --quick`` into a copy of the repo.

The copy holds the repo's notebooks, book pages, table of contents, configuration and
``CITATION.cff``; the command runs every notebook, builds the HTML with warnings as errors
and typesets the PDF supplement. The built book must reference nothing remote; every
page, opened in headless Chromium at 1400, 1024, 768 and 390 px, must draw each chart
inside its column, never scroll sideways, typeset each equation without a literal
backslash, log no console error or warning and show the paper's figure and table numbers
(a screenshot gallery is written, ``$HAZARDVAL_SCREENSHOTS`` or pytest's tmp_path). The PDF
must open and hold every figure and table number. Only the browser tests skip, and only
without chromium.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

import browser  # tests/browser.py

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


from conftest import book_pages as _pages  # noqa: E402  (the quick_book fixture is in conftest.py)


def test_quick_book_is_complete_and_offline(quick_book):
    root, html = quick_book
    for page in _pages(root):
        assert (html / page).is_file(), page
    for name in ("stage1.nc", "stage2.nc"):
        assert list((html / "_downloads").rglob(name)), f"{name} is not downloadable from the book"
    browser.assert_offline(html)


def test_quick_book_renders_in_chromium(quick_book, tmp_path):
    browser.require_chromium()
    root, html = quick_book
    reports = browser.check_pages(html, _pages(root), tmp_path)
    by_page = {r.page: r for r in reports}
    assert by_page["03_stage1.html"].charts >= 2
    assert by_page["04_stage2.html"].charts >= 1
    assert by_page["model.html"].math >= 10
    browser.assert_pages_ok(reports)
    print(f"screenshots in {tmp_path}")


#: The paper's figures and tables each page must show under the paper's numbers.
NUMBERS = {
    "01_theory.html": ("Fig. 1(b)", "Fig. 1(a, c)", "Fig. 2", "Fig. 3(a)", "Fig. 3(b)", "Fig. 3(c)"),
    "02_case_study.html": ("Fig. 4",),
    "03_stage1.html": ("Fig. 5(a)", "Fig. 5(b)", "Table 2"),
    "04_stage2.html": ("Fig. 6", "Table 3"),
    "05_reproduction_report.html": ("Table 1",),
}


def _gallery(tmp_path):
    return Path(os.environ.get("HAZARDVAL_SCREENSHOTS") or tmp_path)


def test_quick_book_fits_every_width(quick_book, tmp_path):
    browser.require_chromium()
    root, html = quick_book
    shots = _gallery(tmp_path)
    reports = browser.check_widths(html, _pages(root), shots)
    browser.assert_layout_ok(reports)
    for r in reports:
        for number in NUMBERS.get(r.page, ()):
            assert f"{number}." in r.text, (r.page, r.width, number)
        assert not re.search(r"\b(fig|eq)\. `?[a-z]+_[a-z_]+`?", r.text), r.page  # no LaTeX labels cited
    print(f"screenshot gallery: {shots / 'index.html'}")


def test_quick_book_pdf_holds_every_figure_and_table(quick_book):
    from pypdf import PdfReader

    root, html = quick_book
    pdf = html / "hazardval-supplement.pdf"
    reader = PdfReader(pdf)
    text = " ".join(page.extract_text() for page in reader.pages)
    for numbers in NUMBERS.values():
        for number in numbers:
            assert f"{number}." in text, number
    assert 15 <= len(reader.pages) <= 45  # the claims chapter grew with its null models and controls
    assert 'href="hazardval-supplement.pdf"' in (html / "intro.html").read_text()


def test_cite_page_shows_the_bibtex_of_the_citation_file(quick_book):
    import html as markup

    from hazardval.book.citation import bibtex_entries, load_citation

    root, html = quick_book
    page = re.sub(r"<[^>]+>", "", (html / "cite.html").read_text())
    page = markup.unescape(page)
    for entry in bibtex_entries(load_citation(root / "CITATION.cff")).values():
        assert entry in page
