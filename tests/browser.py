"""Headless-Chromium checks of built book pages (helper for the book tests).

Drives Debian's ``chromium`` through ``/usr/bin/chromedriver`` with selenium
(no browser download).  Pages are served from a loopback ``http.server``;
every non-loopback host name is made unresolvable inside the browser
(``--host-resolver-rules``), so a page that tries to fetch anything remote
shows it as a console error and in ``PageReport.remote_requests``.

Install: ``apt-get install -y chromium chromium-driver`` and
``pip install selenium``.

The book tests use :func:`require_chromium`, :func:`assert_pages_ok` and
:func:`assert_offline`.
"""

from __future__ import annotations

import contextlib
import functools
import http.server
import json
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator
from urllib.parse import urlsplit

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: Smallest size of a page screenshot that shows something (a blank page is smaller).
MIN_SCREENSHOT_BYTES = 10_000

CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser")
CHROMEDRIVER_CANDIDATES = ("/usr/bin/chromedriver",)

CHROMIUM_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-dev-shm-usage",
    "--disable-quic",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-default-apps",
    "--metrics-recording-only",
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1",
)

# Chart containers: the offline renderer's div and anything vega-embed drew.
_MEASURE_JS = r"""
const charts = new Set([...document.querySelectorAll('.hazardval-vega, .vega-embed')]
  .filter(el => !el.parentElement || !el.parentElement.closest('.hazardval-vega, .vega-embed')));
let drawn = 0;
for (const el of charts) {
  const m = el.querySelector('svg.marks, canvas.marks');
  if (m) { const r = m.getBoundingClientRect(); if (r.width > 0 && r.height > 0) drawn++; }
}
const maths = [...document.querySelectorAll('.math')];
const typeset = maths.filter(el => el.querySelector('mjx-container')).length;
// A chart sticks out of its column when its drawing is wider than its container (the column).
const outside = [];
for (const el of charts) {
  const m = el.querySelector('svg.marks, canvas.marks');
  if (!m) continue;
  const box = el.getBoundingClientRect(), r = m.getBoundingClientRect();
  if (r.right > box.right + 1 || r.left < box.left - 1) outside.push(el.id + ': ' + Math.round(r.width) +
      ' px in ' + Math.round(box.width) + ' px');
}
const root = document.documentElement;
return {
  charts: charts.size, drawn: drawn, outside: outside,
  math: maths.length, typeset: typeset,
  backslashes: document.querySelectorAll('mjx-container mjx-c.mjx-c5C').length,
  scroll_x: Math.max(0, root.scrollWidth - root.clientWidth),
  text: document.body.innerText,
  mathjax_loaded: !!(window.MathJax && window.MathJax.startup),
  height: Math.max(document.body.scrollHeight, document.documentElement.scrollHeight),
  title: document.title,
};
"""

_WAIT_MATHJAX_JS = r"""
const done = arguments[arguments.length - 1];
if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
  MathJax.startup.promise.then(() => done(true), () => done(false));
} else { done(null); }
"""


@dataclass
class PageReport:
    """What headless Chromium saw on one page.

    Attributes
    ----------
    page : str
        Page path relative to the HTML root.
    charts : int
        Number of chart containers.
    charts_drawn : int
        Containers holding a drawn, non-empty ``svg.marks``/``canvas.marks``.
    math : int
        Number of math elements (``.math``).
    math_typeset : int
        Math elements containing MathJax output (``mjx-container``).
    console_errors : list of str
        Browser console messages of level SEVERE.
    console_warnings : list of str
        Browser console messages of level WARNING (e.g. Vega's "Infinite extent").
    charts_outside : list of str
        Charts whose drawing is wider than their column.
    scroll_x : int
        How far the page scrolls sideways (0: not at all).
    math_backslashes : int
        Backslashes typeset by MathJax (``mjx-c5C``): a literal ``\\`` in an equation.
    width : int
        Window width of the check.
    text : str
        The page's visible text.
    remote_requests : list of str
        URLs the page requested from a host other than the loopback server.
    screenshot : pathlib.Path or None
        PNG written for the page.
    """

    page: str
    charts: int = 0
    charts_drawn: int = 0
    math: int = 0
    math_typeset: int = 0
    console_errors: list[str] = field(default_factory=list)
    remote_requests: list[str] = field(default_factory=list)
    screenshot: Path | None = None
    width: int = 0
    console_warnings: list[str] = field(default_factory=list)
    charts_outside: list[str] = field(default_factory=list)
    scroll_x: int = 0
    math_backslashes: int = 0
    text: str = ""


def find_chromium() -> tuple[str, str] | None:
    """Return ``(chromium, chromedriver)`` paths, or None if not installed."""
    browser = next((p for p in CHROMIUM_CANDIDATES if Path(p).exists()), None)
    browser = browser or shutil.which("chromium")
    driver = next((p for p in CHROMEDRIVER_CANDIDATES if Path(p).exists()), None)
    driver = driver or shutil.which("chromedriver")
    if browser and driver:
        return browser, driver
    return None


def require_chromium() -> None:
    """Skip the calling test (saying why on stdout) when chromium / chromedriver are missing.

    Under CI (``CI`` set, as ``.ci/run`` and GitHub Actions run), where ``.ci/run`` has
    installed them, a missing browser fails the test instead: a skip would hide it.
    """
    import os

    import pytest

    if find_chromium() is None:
        reason = "chromium/chromedriver not installed (apt-get install chromium chromium-driver)"
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail(f"{reason}, under CI")
        print(f"SKIP: {reason}")
        pytest.skip(reason)


def assert_pages_ok(reports: Iterable[PageReport]) -> None:
    """Every page drew each chart, typeset each equation, logged no console error,
    requested nothing remote and has a non-blank PNG screenshot."""
    for r in reports:
        assert r.charts_drawn == r.charts, r
        assert r.math_typeset == r.math, r
        assert r.console_errors == [], r
        assert r.remote_requests == [], r
        data = Path(r.screenshot).read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > MIN_SCREENSHOT_BYTES, (r, len(data))


def assert_offline(html_dir: str | Path) -> None:
    """The built HTML references nothing remote (:func:`hazardval.book.remote_references`)."""
    from html_audit import remote_references

    remote = remote_references(html_dir)
    assert remote == [], "\n".join(f"{r.file}: {r.kind}: {r.url}" for r in remote)


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002
        pass


@contextlib.contextmanager
def serve_directory(root: str | Path) -> Iterator[str]:
    """Serve ``root`` on 127.0.0.1 (random port) and yield the base URL."""
    handler = functools.partial(_QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


@contextlib.contextmanager
def chromium_driver(width: int = 1280, height: int = 900):
    """Start headless Chromium under selenium; yield the WebDriver."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    found = find_chromium()
    if found is None:
        raise RuntimeError("chromium / chromedriver not installed")
    browser, driver_path = found
    profile = tempfile.mkdtemp(prefix="hazardval-chromium-")
    opts = webdriver.ChromeOptions()
    opts.binary_location = browser
    for flag in CHROMIUM_FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--user-data-dir={profile}")
    opts.add_argument(f"--window-size={width},{height}")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=driver_path), options=opts)
    try:
        driver.set_page_load_timeout(60)
        driver.set_script_timeout(60)
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def _requested_urls(driver) -> list[str]:
    urls = []
    for entry in driver.get_log("performance"):
        try:
            msg = json.loads(entry["message"])["message"]
        except (KeyError, ValueError):
            continue
        if msg.get("method") == "Network.requestWillBeSent":
            urls.append(msg["params"]["request"]["url"])
    return urls


def check_pages(
    html_dir: str | Path,
    pages: Iterable[str],
    screenshot_dir: str | Path,
    *,
    settle_timeout: float = 30.0,
    width: int = 1280,
    max_height: int = 16000,
    per_width: bool = False,
) -> list[PageReport]:
    """Open built pages in headless Chromium and measure what rendered.

    Parameters
    ----------
    html_dir : path-like
        Built HTML root (served over loopback HTTP).
    pages : iterable of str
        Page paths relative to ``html_dir`` (e.g. ``"demo_offline.html"``).
    screenshot_dir : path-like
        Folder for one full-page PNG per page (created if missing).
    settle_timeout : float, default 30
        Seconds to wait for MathJax and for every chart to be drawn.
    width, max_height : int
        Screenshot width and height cap in pixels.
    per_width : bool
        Name screenshots ``<page>@<width>.png``.

    Returns
    -------
    list of PageReport
        One report per page, in order.
    """
    shots = Path(screenshot_dir)
    shots.mkdir(parents=True, exist_ok=True)
    reports = []
    with serve_directory(html_dir) as base, chromium_driver(width=width) as driver:
        local_schemes = ("data:", "blob:", "about:", "chrome")
        for page in pages:
            driver.get_log("browser")
            driver.get_log("performance")  # drop entries of earlier pages
            driver.set_window_size(width, 900)
            driver.get(base + page.lstrip("/"))
            deadline = time.monotonic() + settle_timeout
            driver.execute_async_script(_WAIT_MATHJAX_JS)
            while True:
                m = driver.execute_script(_MEASURE_JS)
                if m["drawn"] >= m["charts"] and m["typeset"] >= m["math"]:
                    break
                if time.monotonic() > deadline:
                    break
                time.sleep(0.25)
            time.sleep(0.5)  # let transitions/fonts finish before the screenshot
            m = driver.execute_script(_MEASURE_JS)
            logged = driver.get_log("browser")
            errors = [
                e["message"]
                for e in logged
                if e.get("level") == "SEVERE"
                # Chromium asks the server root for /favicon.ico by itself.
                and not ("/favicon.ico" in e["message"] and "404" in e["message"])
            ]
            warnings = [e["message"] for e in logged if e.get("level") == "WARNING"]
            remote = [u for u in _requested_urls(driver) if not u.startswith(local_schemes)
                      and urlsplit(u).hostname not in ("127.0.0.1", "localhost")]
            driver.set_window_size(width, min(max(int(m["height"]) + 100, 600), max_height))
            time.sleep(0.3)
            name = Path(page).with_suffix("").as_posix().replace("/", "__")
            shot = shots / (f"{name}@{width}.png" if per_width else f"{name}.png")
            driver.save_screenshot(str(shot))
            reports.append(
                PageReport(
                    page=page,
                    charts=m["charts"],
                    charts_drawn=m["drawn"],
                    math=m["math"],
                    math_typeset=m["typeset"],
                    console_errors=errors,
                    remote_requests=remote,
                    screenshot=shot,
                    width=width,
                    console_warnings=warnings,
                    charts_outside=m["outside"],
                    scroll_x=int(m["scroll_x"]),
                    math_backslashes=int(m["backslashes"]),
                    text=m["text"],
                )
            )
    return reports


#: The window widths of the layout checks: desktop, laptop, tablet, phone.
WIDTHS = (1400, 1024, 768, 390)


def check_widths(html_dir, pages, screenshot_dir, widths=WIDTHS, **options) -> list[PageReport]:
    """:func:`check_pages` at each width (screenshots ``<page>@<width>.png``), then a gallery.

    Returns
    -------
    list of PageReport
        One per page and width; ``screenshot_dir/index.html`` shows them all.
    """
    reports = []
    for width in widths:
        reports += check_pages(html_dir, pages, screenshot_dir, width=width, per_width=True, **options)
    write_gallery(reports, screenshot_dir)
    return reports


def write_gallery(reports, screenshot_dir) -> Path:
    """An ``index.html`` of the screenshots, one row per page, one column per width."""
    import html

    shots = Path(screenshot_dir)
    rows = {}
    for r in reports:
        rows.setdefault(r.page, []).append(r)
    parts = ["<!doctype html><meta charset='utf-8'><title>hazardval book screenshots</title>",
             "<style>td{vertical-align:top;padding:4px}img{width:300px;border:1px solid #ccc}</style><table>"]
    for page, shown in rows.items():
        cells = "".join(f"<td>{r.width} px<br><a href='{html.escape(Path(r.screenshot).name)}'>"
                        f"<img src='{html.escape(Path(r.screenshot).name)}'></a></td>" for r in shown)
        parts.append(f"<tr><th>{html.escape(page)}</th>{cells}</tr>")
    parts.append("</table>")
    index = shots / "index.html"
    index.write_text("\n".join(parts), encoding="utf-8")
    return index


def assert_layout_ok(reports) -> None:
    """At every width: charts drawn inside their column, no sideways page scroll, no
    console error or warning, no backslash typeset in math."""
    problems = []
    for r in reports:
        where = f"{r.page} @ {r.width} px"
        if r.charts_drawn != r.charts:
            problems.append(f"{where}: {r.charts_drawn} of {r.charts} charts drawn")
        problems += [f"{where}: chart wider than its column: {c}" for c in r.charts_outside]
        if r.scroll_x:
            problems.append(f"{where}: the page scrolls sideways by {r.scroll_x} px")
        problems += [f"{where}: console: {m}" for m in r.console_errors + r.console_warnings]
        if r.math_backslashes:
            problems.append(f"{where}: {r.math_backslashes} backslashes typeset in math")
        if r.math_typeset != r.math:
            problems.append(f"{where}: {r.math_typeset} of {r.math} equations typeset")
    assert not problems, "\n".join(problems)


def hover_shows_tooltip(html_dir: str | Path, page: str) -> bool:
    """Hover over the marks of the first chart and report whether a tooltip appears.

    Parameters
    ----------
    html_dir : path-like
        Built HTML root.
    page : str
        Page path relative to ``html_dir``.

    Returns
    -------
    bool
        True if vega-tooltip's ``#vg-tooltip-element`` became visible.
    """
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    with serve_directory(html_dir) as base, chromium_driver() as driver:
        driver.get(base + page)
        end = time.monotonic() + 30
        while not driver.find_elements(By.CSS_SELECTOR, "svg.marks path, canvas.marks"):
            if time.monotonic() > end:
                return False
            time.sleep(0.25)
        marks = driver.find_elements(By.CSS_SELECTOR, "svg.marks g.mark-symbol path")
        if not marks:
            return False
        for mark in marks[:20]:
            driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", mark)
            ActionChains(driver).move_to_element(mark).perform()
            time.sleep(0.3)
            visible = driver.execute_script(
                "const t = document.getElementById('vg-tooltip-element');"
                "return !!t && t.classList.contains('visible') && t.textContent.length > 0;"
            )
            if visible:
                return True
        return False


# --- what a reader sees: folded code, chart widths and fonts, equations, the explorer ------

_READER_JS = r"""
const column = el => el.getBoundingClientRect().width;
const charts = [...document.querySelectorAll('.hazardval-vega')];
const widths = [], fonts = [];
for (const el of charts) {
  const svg = el.querySelector('svg.marks');
  if (!svg) continue;
  const box = svg.getBoundingClientRect();
  widths.push([el.id, box.width / column(el)]);
  const scale = box.width / (parseFloat(svg.getAttribute('width')) || box.width);
  let smallest = Infinity;
  for (const t of svg.querySelectorAll('text')) {
    if (!t.textContent.trim()) continue;
    const size = parseFloat(getComputedStyle(t).fontSize) * scale;
    if (size < smallest) smallest = size;
  }
  fonts.push([el.id, smallest]);
}
const inputs = [...document.querySelectorAll('div.cell_input')];
const folded = inputs.filter(i => { const d = i.closest('details'); return d && !d.open; }).length;
const clipped = [];
for (const m of document.querySelectorAll('mjx-container[display="true"]')) {
  const math = m.querySelector('mjx-math');
  if (!math) continue;
  // The glyphs themselves (a numbered equation's mjx-math is as wide as its box).
  const box = m.getBoundingClientRect(), column = (m.closest('div.math') || m.parentElement).getBoundingClientRect();
  const glyphs = [...m.querySelectorAll('mjx-c')].map(c => c.getBoundingClientRect()).filter(g => g.width > 0);
  const left = Math.min(...glyphs.map(g => g.left)), right = Math.max(...glyphs.map(g => g.right));
  const style = getComputedStyle(m);
  const scrolls = m.scrollWidth > m.clientWidth + 1;
  if (left < Math.max(box.left, column.left) - 1 || box.right > column.right + 1
      || (scrolls && !['auto', 'scroll'].includes(style.overflowX)) || (!scrolls && right > box.right + 1)) {
    clipped.push(m.textContent.slice(0, 40));
  }
}
const text = [...document.querySelectorAll('.vega-embed svg text')].map(t => t.textContent);
const tables = [...document.querySelectorAll('div.hazardval-table-box')].map(box => {
  let before = '', el = box.previousElementSibling;
  for (let k = 0; k < 2 && el; k++, el = el.previousElementSibling) before = el.innerText + ' ' + before;
  const rows = [...box.querySelectorAll('tr')].map(tr => [...tr.children].map(c => c.innerText.trim()));
  return {before: before, rows: rows};
});
return {widths: widths, fonts: fonts, inputs: inputs.length, folded: folded, clipped: clipped,
        chart_text: text, tables: tables, search_boxes: [...document.querySelectorAll('input[type="search"], .search-button-field, form.bd-search')]
          .filter(e => e.getBoundingClientRect().width > 0 && getComputedStyle(e).visibility !== 'hidden').length};
"""


@dataclass
class ReaderReport:
    """What a reader sees on one page at one width (see :func:`reader_view`)."""

    page: str
    width: int
    widths: list = field(default_factory=list)
    fonts: list = field(default_factory=list)
    inputs: int = 0
    folded: int = 0
    clipped: list = field(default_factory=list)
    chart_text: list = field(default_factory=list)
    search_boxes: int = 0
    tables: list = field(default_factory=list)
    text: str = ""
    html: str = ""


def _settle(driver, timeout=30.0):
    deadline = time.monotonic() + timeout
    driver.execute_async_script(_WAIT_MATHJAX_JS)
    while time.monotonic() < deadline:
        m = driver.execute_script(_MEASURE_JS)
        if m["drawn"] >= m["charts"] and m["typeset"] >= m["math"]:
            break
        time.sleep(0.25)
    time.sleep(0.8)  # a chart's second layout pass (charts.js) after its first drawing


def reader_view(html_dir, pages, widths=WIDTHS) -> list[ReaderReport]:
    """Open each page at each width and measure what :class:`ReaderReport` holds.

    ``widths``/``fonts``: per chart its drawing's width over its column's, and its
    smallest text in CSS pixels as drawn; ``inputs``/``folded``: code cells and how many
    are folded; ``clipped``: display equations cut off at the left or right.
    """
    reports = []
    with serve_directory(html_dir) as base, chromium_driver() as driver:
        for width in widths:
            for page in pages:
                driver.set_window_size(width, 900)
                driver.get(base + page)
                _settle(driver)
                m = driver.execute_script(_READER_JS)
                reports.append(ReaderReport(page=page, width=width, widths=m["widths"], fonts=m["fonts"],
                                            inputs=m["inputs"], folded=m["folded"], clipped=m["clipped"],
                                            chart_text=m["chart_text"], search_boxes=m["search_boxes"],
                                            tables=m["tables"],
                                            text=driver.execute_script("return document.body.innerText;"),
                                            html=driver.page_source))
    return reports


_CHART_TEXT_JS = r"""
const el = document.getElementById(arguments[0]);
return [...el.querySelectorAll('svg text')].map(t => t.textContent).join('|');
"""

_SET_CONTROL_JS = r"""
const el = document.getElementById(arguments[0]);
const controls = [...el.querySelectorAll(arguments[1])];
const control = controls[arguments[2]];
if (!control) return false;
if (control.type === 'radio') { control.checked = true; control.dispatchEvent(new Event('change', {bubbles: true})); }
else { control.value = arguments[3]; control.dispatchEvent(new Event('input', {bubbles: true}));
       control.dispatchEvent(new Event('change', {bubbles: true})); }
return true;
"""


def control_changes_chart(html_dir, page, chart_id, selector, index, value, width=1400) -> tuple[str, str]:
    """The text of a chart before and after setting one of its controls.

    Parameters
    ----------
    html_dir : path-like
    page : str
    chart_id : str
        Id of the chart's container (``hazardval-chart-<name>``).
    selector : str
        CSS selector of the controls (e.g. ``input[type="range"]``, ``select``).
    index : int
        Which of the matching controls.
    value : str
        The value set (ignored for a radio button, which is checked).

    Returns
    -------
    tuple of str
        The chart's SVG text before and after.
    """
    with serve_directory(html_dir) as base, chromium_driver(width=width) as driver:
        driver.get(base + page)
        _settle(driver)
        before = driver.execute_script(_CHART_TEXT_JS, chart_id)
        assert driver.execute_script(_SET_CONTROL_JS, chart_id, selector, index, value), (selector, index)
        time.sleep(1.0)
        after = driver.execute_script(_CHART_TEXT_JS, chart_id)
    return before, after


# --- the first screen and the tables' widths ------------------------------------------------

_FIRST_SCREEN_JS = r"""
const top = el => el.getBoundingClientRect().top + window.scrollY;
const charts = [...document.querySelectorAll('.hazardval-vega')].filter(el => el.querySelector('svg.marks, canvas.marks'));
const first = charts.length ? charts[0] : null;
const main = document.querySelector('article.bd-article, main, body');
const column = main.getBoundingClientRect().width;
const tables = [...document.querySelectorAll('div.hazardval-table-box, div.cell_output table, article table')]
  .filter(el => el.tagName !== 'TABLE' || !el.closest('div.hazardval-table-box'))
  .map(el => {
    const table = el.tagName === 'TABLE' ? el : el.querySelector('table');
    if (!table) return null;
    const box = el.getBoundingClientRect(), t = table.getBoundingClientRect();
    let caption = '', p = el.previousElementSibling;
    if (p) caption = p.innerText.slice(0, 60);
    const scroller = el.tagName === 'TABLE' ? null : el;
    const scrolls = scroller ? scroller.scrollWidth > scroller.clientWidth + 1 : false;
    const overflowX = scroller ? getComputedStyle(scroller).overflowX : 'visible';
    const cell = table.querySelector('tbody tr td:first-child, tbody tr th:first-child');
    const sticky = cell ? getComputedStyle(cell).position === 'sticky' : false;
    return {caption: caption, table: Math.round(t.width), box: Math.round(box.width), column: Math.round(column),
            right: Math.round(t.right), column_right: Math.round(main.getBoundingClientRect().right),
            scrolls: scrolls, overflow: overflowX, sticky: sticky};
  }).filter(x => x);
return {first_chart_top: first ? Math.round(top(first)) : null, first_chart: first ? first.id : null,
        tables: tables, column: Math.round(column)};
"""


def layout_view(html_dir, pages, width=1400, height=900) -> dict:
    """Per page at one window width: the top offset (CSS px from the page's top) of the first
    drawn chart, and every table's width against its box and the column.

    Returns
    -------
    dict
        ``{page: {"first_chart_top": int or None, "first_chart": id, "column": px,
        "tables": [{"caption", "table", "box", "column", "scrolls", "overflow", "sticky"}, ...]}}``.
    """
    found = {}
    with serve_directory(html_dir) as base, chromium_driver(width=width, height=height) as driver:
        for page in pages:
            driver.set_window_size(width, height)
            driver.get(base + page)
            _settle(driver)
            found[page] = driver.execute_script(_FIRST_SCREEN_JS)
    return found


def screenshots(html_dir, pages, shots_dir, widths=(1400, 390), height=900, segment=None) -> list[Path]:
    """PNGs of ``pages`` at each width: the whole page (``<page>@<width>.png``), or with
    ``segment`` (px) the page in consecutive screens of that height (``<page>@<width>-<k>.png``)."""
    shots = Path(shots_dir)
    shots.mkdir(parents=True, exist_ok=True)
    written = []
    with serve_directory(html_dir) as base, chromium_driver(width=widths[0], height=height) as driver:
        for width in widths:
            for page in pages:
                driver.set_window_size(width, height)
                driver.get(base + page)
                _settle(driver)
                full = int(driver.execute_script("return Math.max(document.body.scrollHeight, "
                                                 "document.documentElement.scrollHeight);"))
                name = Path(page).with_suffix("").as_posix().replace("/", "__")
                if segment:
                    driver.set_window_size(width, segment)
                    time.sleep(0.8)
                    inner = int(driver.execute_script("return window.innerHeight;"))
                    for k, y in enumerate(range(0, full, inner)):
                        driver.execute_script("window.scrollTo(0, arguments[0]);", y)
                        time.sleep(0.3)
                        shot = shots / f"{name}@{width}-{k}.png"
                        driver.save_screenshot(str(shot))
                        written.append(shot)
                    continue
                driver.set_window_size(width, min(max(full + 100, 600), 16000))
                time.sleep(0.8)
                shot = shots / f"{name}@{width}.png"
                driver.save_screenshot(str(shot))
                written.append(shot)
    return written


# --- the explorer's sliders, dragged ----------------------------------------------------------

_SLIDERS_JS = r"""
const el = document.getElementById(arguments[0]);
return [...el.querySelectorAll('input[type="range"]')].map(i => ({name: i.name, min: i.min, max: i.max,
  step: i.step, value: i.value}));
"""

_PICK_RADIO_JS = r"""
const el = document.getElementById(arguments[0]);
const radio = [...el.querySelectorAll('input[type="radio"]')].find(r => r.value === arguments[1]);
if (!radio) return false;
radio.click();
return true;
"""


def drag_sliders(html_dir, page, chart_id, drags, width=1400) -> list[dict]:
    """Drag range sliders of a chart with the mouse and read the chart after each drag.

    Parameters
    ----------
    drags : list of tuple
        ``(family or None, slider name, fraction)``: choose that radio option first (if given),
        then press the slider's thumb and drag it to ``fraction`` (0-1) of its track.

    Returns
    -------
    list of dict
        Per drag: ``{"sliders": [...] before, "after": [...] (name, min, max, step, value),
        "before_text", "text"}`` (the chart's SVG text before and after).
    """
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    found = []
    with serve_directory(html_dir) as base, chromium_driver(width=width) as driver:
        driver.get(base + page)
        _settle(driver)
        for family, name, fraction in drags:
            if family is not None:
                assert driver.execute_script(_PICK_RADIO_JS, chart_id, family), family
                time.sleep(0.6)
            before = driver.execute_script(_SLIDERS_JS, chart_id)
            before_text = driver.execute_script(_CHART_TEXT_JS, chart_id)
            slider = driver.find_element(By.CSS_SELECTOR, f'#{chart_id} input[type="range"][name="{name}"]')
            driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", slider)
            time.sleep(0.2)
            box = driver.execute_script("const r = arguments[0].getBoundingClientRect(); return [r.width, r.height];",
                                        slider)
            value = next(s for s in before if s["name"] == name)
            low, high = float(value["min"]), float(value["max"])
            at = (float(value["value"]) - low) / (high - low) if high > low else 0.5
            # Press the thumb where it is (offsets from the slider's centre), then drag along the track.
            start = (at - 0.5) * (box[0] - 16)
            end = (fraction - 0.5) * (box[0] - 16)
            ActionChains(driver).move_to_element_with_offset(slider, int(start), 0).click_and_hold().move_by_offset(
                int(end - start), 0).release().perform()
            time.sleep(1.0)
            found.append({"sliders": before, "after": driver.execute_script(_SLIDERS_JS, chart_id),
                          "before_text": before_text, "text": driver.execute_script(_CHART_TEXT_JS, chart_id)})
    return found
