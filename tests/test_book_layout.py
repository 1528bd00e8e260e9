"""The first screen and the tables of the quick book, in headless Chromium (slow tier).

- At 1400×900 the first chart of the theory, case-study, Stage 1, Stage 2 and own-objective pages starts
  within the first 900 px, after a lead of at most a few lines: the answer is on the first screen.
- At 1400 px no table is wider than its box, which is the column; at 390 px every table
  fits its box or scrolls inside it (``overflow-x: auto``), its first column fixed (sticky).
- No internal profile name ("Profile: defaults") and no raw objective label in the visible text.
"""

from __future__ import annotations

import re

import pytest

import browser  # tests/browser.py
from conftest import book_pages

pytestmark = pytest.mark.slow

#: The results pages whose first screen must show their main figure.
RESULTS = ("01_theory.html", "02_case_study.html", "03_stage1.html", "04_stage2.html", "08_your_objective.html")
#: A raw objective label (the paper's names read "Beh. risk (α=0.8, η=2)").
RAW_LABEL = re.compile(r"\b(?:behavioral|risk_penalized|chance_constrained)\((?:alpha|eta|delta)=")


@pytest.fixture(scope="module")
def desktop(quick_book):
    browser.require_chromium()
    root, html = quick_book
    return browser.layout_view(html, book_pages(root), width=1400, height=900)


@pytest.fixture(scope="module")
def phone(quick_book):
    browser.require_chromium()
    root, html = quick_book
    return browser.layout_view(html, book_pages(root), width=390, height=844)


def test_first_chart_is_on_the_first_screen(desktop):
    for page in RESULTS:
        top = desktop[page]["first_chart_top"]
        assert top is not None and top < 900, (page, top, desktop[page]["first_chart"])


def test_no_table_is_wider_than_its_column_at_1400(desktop):
    checked = 0
    for page, seen in desktop.items():
        for table in seen["tables"]:
            checked += 1
            assert table["table"] <= table["box"] + 1, (page, table)
            assert table["right"] <= table["column_right"] + 1, (page, table)
    assert checked >= 20


def test_tables_scroll_in_their_own_box_with_a_fixed_first_column_at_390(phone):
    for page, seen in phone.items():
        for table in seen["tables"]:
            if table["table"] > table["box"] + 1:  # wider than the phone's column: it scrolls, not cut
                assert table["overflow"] in ("auto", "scroll"), (page, table)
    boxed = [t for seen in phone.values() for t in seen["tables"] if t["overflow"] == "auto" and t["table"] > t["box"]]
    assert boxed and all(t["sticky"] for t in boxed if t["caption"]), boxed[:3]


def test_no_internal_profile_name_or_raw_objective_label(quick_book):
    browser.require_chromium()
    root, html = quick_book
    for report in browser.reader_view(html, [p for p in book_pages(root) if p[:2] in ("01", "02", "03", "04", "08")],
                                      widths=(1400,)):
        assert "Profile: defaults" not in report.text, report.page
        assert not re.search(r"\bspec\b", report.text.split("Provenance")[0]), report.page
        raw = RAW_LABEL.findall(report.text.split("\nProvenance\n")[0])
        assert not raw, (report.page, raw[:3])
