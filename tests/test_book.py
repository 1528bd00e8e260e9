"""The real book, end to end: ``hazardval reproduce --quick`` into a copy of the repo.

The copy holds the repo's notebooks, book pages, table of contents and configuration;
the command runs every notebook and builds the HTML with warnings as errors. The built
book must reference nothing remote, and every page, opened in headless Chromium, must
draw each chart, typeset each equation and log no console error (one screenshot per
page in pytest's tmp_path). Only the browser test skips, and only without chromium.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from hazardval.cli import main

import browser  # tests/browser.py

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


def _pages(root: Path) -> list[str]:
    toc = (root / "book" / "_toc.yml").read_text()
    files = re.findall(r"^\s*(?:root|-\s*file):\s*(\S+)", toc, flags=re.M)
    return [f"{f}.html" for f in files]


@pytest.fixture(scope="module")
def quick_book(tmp_path_factory):
    root = tmp_path_factory.mktemp("repo")
    shutil.copytree(REPO / "notebooks", root / "notebooks")
    shutil.copy2(REPO / "_config.yml", root / "_config.yml")
    (root / "book").mkdir()
    for page in (REPO / "book").iterdir():
        if page.suffix in (".md", ".yml"):
            shutil.copy2(page, root / "book" / page.name)
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--quick", "--workers", "2", "--no-progress", "--root", str(root)])
    assert done.value.code == 0
    return root, root / "book" / "_build" / "html"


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
