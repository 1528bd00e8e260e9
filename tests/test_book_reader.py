"""The quick book as a reader sees it (slow tier): folded code, charts, equations, words, the explorer, the PDF.

Built once by ``hazardval reproduce --quick`` (the ``quick_book`` fixture of conftest.py),
opened in headless Chromium at 1400, 1024, 768 and 390 px:

- every code cell's source is folded by default;
- at 1400 and 1024 px every chart's drawing takes >= 85% of its column and its smallest
  text is >= 11 px; at 768 and 390 px it still fits (test_book.py checks that);
- no display equation is cut off (it fits, or scrolls inside its own box from its left edge);
- no word of how the project is organised internally;
- the explorer's controls change what its charts show;
- the sentences that state a result agree with the table they describe;
- one search box at 1400 px and no general index page.

The PDF supplement: every paper figure and table present, no placeholder, no code, no JSON,
no words about controls, Eqs. (8) and (14) with their subscript under arg max and no stray
``*``, and a page count in the concise range.
"""

from __future__ import annotations

import re

import pytest

import browser  # tests/browser.py
from conftest import book_pages

pytestmark = pytest.mark.slow

#: Words that say how the project is organised, not what the book shows.
INTERNAL_WORDS = re.compile(r"\bSPEC\b|\bthe issue\b|\bissue \d+\b|\bhelpers?\b|\bthe brief\b")
#: Chart widths a desktop column must be filled to, and the smallest chart text.
MIN_FRACTION, MIN_FONT = 0.85, 11.0


@pytest.fixture(scope="module")
def reader(quick_book):
    browser.require_chromium()
    root, html = quick_book
    return root, html, browser.reader_view(html, book_pages(root))


def _notebook_pages(root):
    return [p for p in book_pages(root) if re.match(r"\d\d_", p)]


def test_code_is_folded_by_default(reader):
    root, _, reports = reader
    for r in reports:
        if r.page in _notebook_pages(root):
            assert r.inputs > 0 and r.folded == r.inputs, (r.page, r.width, r.folded, r.inputs)


def test_charts_fill_the_column_with_readable_text_at_desktop_widths(reader):
    _, _, reports = reader
    measured = 0
    for r in reports:
        if r.width not in (1400, 1024):
            continue
        for chart, fraction in r.widths:
            measured += 1
            assert fraction >= MIN_FRACTION, (r.page, r.width, chart, round(fraction, 3))
        for chart, size in r.fonts:
            assert size >= MIN_FONT - 0.05, (r.page, r.width, chart, round(size, 2))
    assert measured >= 20
    fractions = [f for r in reports if r.width in (1400, 1024) for _, f in r.widths]
    fonts = [s for r in reports if r.width in (1400, 1024) for _, s in r.fonts]
    print(f"charts at 1400/1024 px: width fraction min {min(fractions):.3f}, smallest text {min(fonts):.1f} px")


def test_chart_text_has_no_underscores(reader):
    _, _, reports = reader
    for r in reports:
        if r.width == 1400:
            bad = [t for t in r.chart_text if "_" in t]
            assert not bad, (r.page, bad[:5])


def test_no_display_equation_is_clipped(reader):
    _, _, reports = reader
    for r in reports:
        assert r.clipped == [], (r.page, r.width, r.clipped)


def test_no_internal_words(reader):
    _, _, reports = reader
    for r in reports:
        if r.width == 1400:
            found = INTERNAL_WORDS.findall(r.text)
            assert not found, (r.page, found)


def test_one_search_box_and_no_general_index(reader):
    root, html, reports = reader
    for r in reports:
        if r.width == 1400:
            assert r.search_boxes <= 1, (r.page, r.search_boxes)
            assert 'href="genindex.html"' not in r.html, r.page
    assert not (html / "genindex.html").exists()


def test_intro_lists_every_chapter(quick_book):
    root, html = quick_book
    intro = (html / "intro.html").read_text()
    for page in book_pages(root):
        if page not in ("intro.html",):
            assert f'href="{page}"' in intro, page


def test_explorer_controls_change_its_charts(quick_book):
    browser.require_chromium()
    _, html = quick_book
    # Stage 1: the alpha slider (first range input) from 0.8 to 2 picks another Behavioral objective.
    before, after = browser.control_changes_chart(html, "07_explorer.html", "hazardval-chart-explorer_stage1",
                                                  'input[type="range"]', 0, "2")
    assert "α=0.8, η=2" in before and before != after and "α=2, η=2" in after
    # The family radio buttons: Shannon (the first) shows Shannon's row.
    before, after = browser.control_changes_chart(html, "07_explorer.html", "hazardval-chart-explorer_stage1",
                                                  'input[type="radio"]', 0, "")
    assert before != after and "Shannon" in after
    # Stage 2: another structure is another scenario, hence another frontier list.
    before, after = browser.control_changes_chart(html, "07_explorer.html", "hazardval-chart-explorer_stage2",
                                                  "select", 0, "uniform")
    assert before != after


def _table(report, caption):
    """The rows (header first) of the table whose caption starts with ``caption``."""
    found = next((t for t in report.tables if caption in t["before"]), None)
    assert found is not None, (report.page, caption)
    return found["rows"]


def test_computed_sentences_match_their_tables(reader):
    _, _, reports = reader
    pages = {r.page: r for r in reports if r.width == 1400}
    theory = pages["01_theory.html"]
    sentence = re.search(r"Shannon picks path (\d+) \(", theory.text)
    assert sentence, "the theory page states Shannon's choice"
    header, *rows = _table(theory, "Top paths of each objective")
    at = {name: header.index(name) for name in ("objective", "rank", "path", "R")}
    first = [r for r in rows if r[at["rank"]] == "1"]
    chosen = {r[at["objective"]]: r[at["path"]] for r in first}
    risk = {r[at["objective"]]: float(r[at["R"]]) for r in first}
    assert chosen.get("Shannon") == sentence.group(1) and len(chosen) == 4
    for name, path in chosen.items():
        if name != "Shannon":
            said = f"{name} picks the same path" if path == chosen["Shannon"] else f"{name} picks path {path} ("
            assert said in theory.text, (name, path, said)
    safer = re.search(r"(\d+) of the 3 other objectives? picks? a path of lower risk", theory.text)
    assert safer, "the theory page counts the safer choices"
    lower = sum(risk[n] < risk["Shannon"] for n in chosen if n != "Shannon" and chosen[n] != chosen["Shannon"])
    assert int(safer.group(1)) == lower
    case = pages["02_case_study.html"]
    claimed = re.findall(r"(Shannon|Beh\. risk \([^)]*\)) observed (\d+/\d+) planned cells", case.text)
    assert len(claimed) == 2
    # One column per objective (by the paper's names), one row per quantity.
    header, *rows = _table(case, "The two plans")
    row = next(r for r in rows if r[0].startswith("observations"))
    observed = dict(zip(header[1:], row[1:]))
    for name, k_of_n in claimed:
        assert observed[name] == k_of_n, (name, k_of_n, observed)
    assert not any("(alpha=" in cell for cell in header), header  # no raw objective label


# --- the PDF supplement ------------------------------------------------------------------

#: The paper's figures and tables the PDF must hold.
PAPER_ITEMS = ("Fig. 1(b)", "Fig. 1(a, c)", "Fig. 2", "Fig. 3(a)", "Fig. 3(b)", "Fig. 3(c)", "Fig. 4", "Fig. 5(a)",
               "Fig. 5(b)", "Fig. 6", "Table 1", "Table 2", "Table 3")


@pytest.fixture(scope="module")
def pdf_text(quick_book):
    from pypdf import PdfReader

    _, html = quick_book
    reader = PdfReader(html / "hazardval-supplement.pdf")
    return reader, "\n".join(page.extract_text() for page in reader.pages)


def test_pdf_holds_every_figure_and_table(pdf_text, quick_book):
    reader, text = pdf_text
    flat = " ".join(text.split())
    for item in PAPER_ITEMS:
        assert f"{item}." in flat, item
    _, html = quick_book
    source = (html.parent / "pdf" / "source" / "supplement.typ")
    if source.exists():  # every figure from its static export
        assert source.read_text().count("#item-figure(") >= 10


def test_pdf_has_no_placeholder_code_json_or_controls(pdf_text):
    _, text = pdf_text
    assert "altair chart" not in text and "rendered offline" not in text
    assert not re.search(r"^\s*(import |from \S+ import |def |figures\.|>>> )", text, re.M)
    assert not re.search(r"\{\s*\"[a-z_]+\"\s*:", text)  # a JSON object
    assert not re.search(r"\b(hover|click|slider|drag|zoom|tooltip)s?\b", text, re.I)
    assert "Show code" not in text


def test_pdf_equations_8_and_14_have_no_stray_star(pdf_text):
    _, text = pdf_text
    flat = " ".join(text.split())
    assert flat.count("arg max") >= 2
    assert not re.search(r"[*∗]\s*arg\s*max", flat)  # "ζ* ∈ * arg max" was the old typesetting
    assert re.search(r"ζ\s*[*∗]\s*∈\s*arg\s*max", flat)


def test_pdf_title_page_and_length(pdf_text):
    from hazardval import __version__

    reader, text = pdf_text
    first = reader.pages[0].extract_text()
    assert "When Information is Worth the Risk" in first and __version__ in first and "Commit" in first
    assert "Contents" in reader.pages[1].extract_text()
    assert "Dataset fingerprints" in text and "Settings of this build" in text
    assert 15 <= len(reader.pages) <= 40, len(reader.pages)  # eight chapters, two appendices
    print(f"PDF supplement: {len(reader.pages)} pages")
