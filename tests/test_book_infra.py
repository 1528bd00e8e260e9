"""Tests of the offline Jupyter Book infrastructure (hazardval.book).

The slow tests build a small self-made book (the repo's _config.yml, a
landing page and a freshly executed notebook with an interactive altair chart
and MyST math) into pytest's tmp_path, check that the HTML references nothing
remote, and open it in headless Chromium.  Only the browser test skips, and
only when Debian's chromium/chromium-driver are not installed.
"""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import pytest

from hazardval import book as hb
from hazardval.book.build import run_build

import browser  # tests/browser.py
from html_audit import remote_references  # tests/html_audit.py

REPO = Path(__file__).resolve().parents[1]

DEMO_MARKDOWN = r"""# Demo

The expected value of information is

$$
\mathrm{VOI}(y) = \mathbb{E}_{y}\Big[\max_{a} \mathbb{E}[u(a, \theta) \mid y]\Big]
 - \max_{a} \mathbb{E}[u(a, \theta)] \geq 0
$$ (eq-demo)

with inline math $p \in [0, 1]$; see {eq}`eq-demo`.
"""

DEMO_CODE = [
    "import altair as alt\nimport pandas as pd\n"
    "from hazardval.book import enable_offline_altair\n"
    "enable_offline_altair();",
    textwrap.dedent(
        """\
        df = pd.DataFrame({"risk": [0.1, 0.4, 0.7, 0.9, 0.3],
                           "info": [1.0, 2.5, 0.5, 3.0, 1.5],
                           "site": list("abcab")})
        brush = alt.selection_interval()
        pts = alt.Chart(df).mark_circle(size=80).encode(
            x="risk:Q", y="info:Q",
            color=alt.condition(brush, "site:N", alt.value("lightgray")),
            tooltip=["site:N", "risk:Q", "info:Q"],
        ).add_params(brush)
        bars = alt.Chart(df).mark_bar().encode(x="mean(info):Q", y="site:N"
        ).transform_filter(brush)
        pts & bars"""
    ),
]


def _make_book(root: Path, monkeypatch) -> Path:
    """Lay out a minimal book under ``root`` and execute its notebook."""
    import nbformat
    from nbclient import NotebookClient

    (root / "book").mkdir(parents=True)
    shutil.copy2(REPO / "_config.yml", root / "_config.yml")
    (root / "book" / "_toc.yml").write_text(
        "format: jb-book\nroot: intro\nchapters:\n  - file: demo\n"
    )
    (root / "book" / "intro.md").write_text("# Test book\n\nLanding page.\n")
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nb.cells = [nbformat.v4.new_markdown_cell(DEMO_MARKDOWN)] + [
        nbformat.v4.new_code_cell(src) for src in DEMO_CODE
    ]
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    NotebookClient(nb, timeout=120, kernel_name="python3",
                   resources={"metadata": {"path": str(root / "book")}}).execute()
    nbformat.write(nb, root / "book" / "demo.ipynb")
    return root


@pytest.fixture(scope="module")
def built_book(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    try:
        root = _make_book(tmp_path_factory.mktemp("book_src"), mp)
    finally:
        mp.undo()
    return run_build(root, source_dir=root / "book", config=root / "_config.yml",
                     output_base=tmp_path_factory.mktemp("book_out"))


# --------------------------------------------------------------------------
# fast unit tests
# --------------------------------------------------------------------------


def test_chart_html_is_self_contained():
    html = hb.offline_chart_html({"mark": "point", "data": {"values": [{"a": "</script>"}]}})
    assert hb.CHART_CLASS in html
    assert "<script src" not in html and "https://" not in html
    # the data string cannot close the script element early
    assert html.count("</script>") == 1


def test_enable_offline_altair_output():
    alt = pytest.importorskip("altair")
    hb.enable_offline_altair()
    try:
        bundle = alt.Chart({"values": [{"x": 1}]}).mark_point().encode(x="x:Q")
        out = bundle._repr_mimebundle_()
        out = out[0] if isinstance(out, tuple) else out
        assert hb.CHART_CLASS in out["text/html"]
        assert "cdn.jsdelivr" not in out["text/html"]
    finally:
        alt.renderers.enable("default")


def test_remote_references_detects(tmp_path):
    (tmp_path / "a.html").write_text(
        '<html><head><script src="https://cdn.example.org/x.js"></script>'
        '<link rel="stylesheet" href="//fonts.googleapis.com/css?family=Lato">'
        '<link rel="canonical" href="https://example.org/a.html">'
        '<script src="_static/local.js"></script></head><body>'
        '<a href="https://example.org">fine</a><img src="https://example.org/i.png">'
        '<div style="background: url(https://example.org/bg.png)"></div>'
        "</body></html>"
    )
    (tmp_path / "s.css").write_text(
        "@import 'https://example.org/a.css'; .x{background:url(data:image/png;base64,AA)}"
        "@font-face{src:url('https://example.org/f.woff2')}"
    )
    (tmp_path / "m.js").write_text('import("https://esm.sh/x"); const a = "local";')
    kinds = sorted((r.file.name, r.kind) for r in remote_references(tmp_path))
    assert kinds == [
        ("a.html", "img[src]"),
        ("a.html", "link[stylesheet]"),
        ("a.html", "script[src]"),
        ("a.html", "style attr url()"),
        ("m.js", "js load"),
        ("s.css", "css @import"),
        ("s.css", "css url()"),
    ]


# --------------------------------------------------------------------------
# slow end-to-end tests
# --------------------------------------------------------------------------


@pytest.mark.slow
def test_book_builds_offline(built_book):
    html = built_book
    assert (html / "demo.html").is_file()
    assert (html / "_static" / hb.VEGA_BUNDLE_PATH).is_file()
    assert (html / "_static" / hb.MATHJAX_PATH).is_file()
    demo = (html / "demo.html").read_text()
    assert hb.VEGA_BUNDLE_PATH in demo and hb.MATHJAX_PATH in demo
    assert hb.VEGA_BUNDLE_PATH not in (html / "intro.html").read_text()
    browser.assert_offline(html)


@pytest.mark.slow
def test_build_fails_on_warning(tmp_path):
    root = tmp_path / "src"
    (root / "book").mkdir(parents=True)
    shutil.copy2(REPO / "_config.yml", root / "_config.yml")
    (root / "book" / "_toc.yml").write_text("format: jb-book\nroot: intro\n")
    (root / "book" / "intro.md").write_text("# T\n\nSee {ref}`no-such-label`.\n")
    with pytest.raises(hb.BookBuildError, match="no-such-label"):
        run_build(root, source_dir=root / "book", config=root / "_config.yml", output_base=tmp_path / "out")


@pytest.mark.slow
def test_book_renders_in_chromium(built_book, tmp_path):
    browser.require_chromium()
    reports = browser.check_pages(built_book, ["intro.html", "demo.html"], tmp_path)
    by_page = {r.page: r for r in reports}
    demo = by_page["demo.html"]
    assert demo.charts == 1
    assert demo.math >= 2
    browser.assert_pages_ok(reports)
    assert browser.hover_shows_tooltip(built_book, "demo.html")
