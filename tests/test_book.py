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
import sys
from pathlib import Path

import pytest

from hazardval.book import remote_references
from hazardval.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parent))
import browser  # noqa: E402  (tests/browser.py)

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
    html = root / "book" / "_build" / "html"
    assert (html / "index.html").is_file()
    return root, html


def test_quick_book_is_complete_and_offline(quick_book):
    root, html = quick_book
    for page in _pages(root):
        assert (html / page).is_file(), page
    for name in ("stage1.nc", "stage2.nc"):
        assert list((html / "_downloads").rglob(name)), f"{name} is not downloadable from the book"
    remote = remote_references(html)
    assert remote == [], "\n".join(f"{r.file}: {r.kind}: {r.url}" for r in remote)


def test_quick_book_renders_in_chromium(quick_book, tmp_path):
    if browser.find_chromium() is None:
        reason = "chromium/chromedriver not installed (apt-get install chromium chromium-driver)"
        print(f"SKIP: {reason}")
        pytest.skip(reason)
    root, html = quick_book
    reports = browser.check_pages(html, _pages(root), tmp_path)
    by_page = {r.page: r for r in reports}
    assert by_page["03_stage1.html"].charts >= 2
    assert by_page["04_stage2.html"].charts >= 1
    assert by_page["model.html"].math >= 10
    for r in reports:
        assert r.charts_drawn == r.charts, r
        assert r.math_typeset == r.math, r
        assert r.console_errors == [], r
        assert r.remote_requests == [], r
        assert r.screenshot is not None and r.screenshot.stat().st_size > 10_000, r
    print(f"screenshots in {tmp_path}")
