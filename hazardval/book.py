"""Offline Jupyter Book (v1) helpers for the hazardval companion book.

The book must work without any network access: no script, stylesheet, font or
image may be fetched from a remote host.  Two things normally break that rule
and are handled here:

* **Altair charts.**  Altair's HTML renderers load vega, vega-lite and
  vega-embed from a CDN.  :func:`enable_offline_altair` registers a renderer
  whose ``text/html`` output contains only a ``<div>`` and an inline script that
  calls ``window.vegaEmbed``.  The JavaScript bundle itself (vega + vega-lite +
  vega-embed, from ``vl-convert-python``) is written once to
  ``_static/hazardval/vega-embed-bundle.js`` by :func:`write_static_assets` and
  added by Sphinx, with the correct relative path, to each page that holds a
  chart.  Charts keep their interactivity (tooltips, selections).
* **MathJax.**  Served from ``_static/mathjax``: the MathJax 3 files shipped by the
  ``sphinx-mathjax-offline`` package (used as a file source, not as a Sphinx
  extension) are copied there by :func:`write_static_assets` when ``mathjax_path``
  is :data:`MATHJAX_PATH`, as the top-level ``_config.yml`` sets it.

This module is also a Sphinx extension (``sphinx.local_extensions`` in
``_config.yml``); importing it must stay cheap, so altair, vl-convert and
Sphinx are imported lazily.

Typical use at the top of a book notebook::

    from hazardval.book import enable_offline_altair
    enable_offline_altair()

and, to build (from the repository root)::

    python -c "from hazardval.book import build_book; build_book('.')"
"""

from __future__ import annotations

import functools
import html.parser
import json
import os
import re
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

__all__ = [
    "BookBuildError",
    "RemoteReference",
    "VEGA_BUNDLE_PATH",
    "MATHJAX_PATH",
    "KNOWN_HARMLESS",
    "mathjax_source_dir",
    "CHART_CLASS",
    "RENDERER_NAME",
    "vega_bundle",
    "write_static_assets",
    "offline_chart_html",
    "enable_offline_altair",
    "build_book",
    "remote_references",
    "setup",
]

#: Location of the vega/vega-lite/vega-embed bundle, relative to ``_static``.
VEGA_BUNDLE_PATH = "hazardval/vega-embed-bundle.js"
#: CSS class of every chart container produced by the offline renderer.
CHART_CLASS = "hazardval-vega"
#: Name under which the offline renderer is registered in ``alt.renderers``.
RENDERER_NAME = "hazardval_offline"

_DEFAULT_EMBED_OPTIONS: dict[str, Any] = {
    # No "Open in Vega Editor" (an external site); export/source stay.
    "actions": {"export": True, "source": True, "compiled": False, "editor": False},
}


class BookBuildError(RuntimeError):
    """Raised when ``jupyter-book build`` fails (including warnings with ``-W``)."""


@dataclass(frozen=True)
class RemoteReference:
    """One reference to a remote resource found in built HTML/CSS/JS.

    Attributes
    ----------
    file : pathlib.Path
        File in which the reference was found.
    kind : str
        What loads it, e.g. ``"script[src]"``, ``"link[stylesheet]"``,
        ``"css url()"``, ``"js cdn"``.
    url : str
        The remote URL (or the matched text).
    """

    file: Path
    kind: str
    url: str


# ---------------------------------------------------------------------------
# Static assets
# ---------------------------------------------------------------------------


@functools.lru_cache(maxsize=4)
def vega_bundle(vl_version: str | None = None) -> str:
    """Return the vega + vega-lite + vega-embed JavaScript bundle.

    Parameters
    ----------
    vl_version : str, optional
        Vega-Lite version in vl-convert's spelling (e.g. ``"v6_4"``).  Defaults
        to the version matching the installed altair.

    Returns
    -------
    str
        Self-contained classic script (wrapped in a function scope) that
        defines ``window.vegaEmbed``, ``window.vega`` and ``window.vegaLite``
        (about 0.9 MB).
    """
    import vl_convert

    if vl_version is None:
        from altair.utils._importers import vl_version_for_vl_convert

        vl_version = vl_version_for_vl_convert()
    bundle = vl_convert.javascript_bundle(vl_version=vl_version)
    # The bundle is written for <script type="module">-like isolation: its
    # top-level ``const _`` etc. collide with Sphinx's globals (doctools.js
    # defines ``_``) in a classic script.  A function scope isolates it; it
    # still publishes window.vegaEmbed / window.vega / window.vegaLite.
    return (
        f"/* vega + vega-lite {vl_version} + vega-embed, from vl-convert-python */\n"
        f"(function () {{\n{bundle}\n}})();\n"
    )


#: Location of MathJax relative to ``_static`` (Sphinx ``mathjax_path``).
MATHJAX_PATH = "mathjax/tex-chtml.js"
# Parts of the MathJax 3 distribution that tex-chtml.js may load at run time
# (TeX extensions via autoload/\\require, CHTML fonts, menu, accessibility
# and speech).  The other 17 MB (other combined components, latest.js, which
# is a CDN loader, node-main.js) are not copied.
_MATHJAX_PARTS = (
    "tex-chtml.js",
    "input/tex/extensions",
    "output/chtml",
    "a11y",
    "ui",
    "sre",
)


def mathjax_source_dir() -> Path:
    """Return the MathJax 3 distribution shipped by ``sphinx-mathjax-offline``.

    Returns
    -------
    pathlib.Path
        Folder containing ``tex-chtml.js``.

    Raises
    ------
    ModuleNotFoundError
        If ``sphinx-mathjax-offline`` is not installed.
    """
    import importlib.util

    spec = importlib.util.find_spec("sphinx-mathjax-offline")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError(
            "sphinx-mathjax-offline is not installed (pip install 'hazardval[book]')"
        )
    return Path(list(spec.submodule_search_locations)[0]) / "static" / "mathjax"


def write_static_assets(
    static_dir: str | os.PathLike, *, mathjax: bool = True
) -> list[Path]:
    """Write the offline chart and math assets into a ``_static`` directory.

    Parameters
    ----------
    static_dir : path-like
        Directory served as ``_static`` (for example
        ``book/_build/html/_static``).  Created if missing.
    mathjax : bool, default True
        Also copy the needed part of MathJax 3 to ``mathjax/`` (about 7 MB).

    Returns
    -------
    list of pathlib.Path
        Top-level files/folders written.

    Notes
    -----
    The Sphinx extension in this module calls this automatically at the end
    of every HTML build, so a normal ``jupyter-book build`` needs no extra
    step.
    """
    import shutil

    static = Path(static_dir)
    target = static / VEGA_BUNDLE_PATH
    target.parent.mkdir(parents=True, exist_ok=True)
    text = vega_bundle()
    if not target.exists() or target.read_text(encoding="utf-8") != text:
        target.write_text(text, encoding="utf-8")
    written = [target]
    if mathjax:
        src = mathjax_source_dir()
        dst = static / Path(MATHJAX_PATH).parent
        for part in _MATHJAX_PARTS:
            s, d = src / part, dst / part
            d.parent.mkdir(parents=True, exist_ok=True)
            if s.is_dir():
                shutil.copytree(s, d, dirs_exist_ok=True)
            else:
                shutil.copy2(s, d)
        written.append(dst)
    return written


# ---------------------------------------------------------------------------
# Altair renderer
# ---------------------------------------------------------------------------

_CHART_TEMPLATE = """\
<div class="{cls}" id="{div_id}"></div>
<script type="text/javascript">
(function () {{
  var spec = {spec};
  var embedOpt = {embed_options};
  function draw() {{
    var el = document.getElementById("{div_id}");
    if (!el) {{ return; }}
    if (typeof window.vegaEmbed !== "function") {{
      el.innerHTML = '<p style="color:#b00">Chart not shown: the offline Vega ' +
        'bundle (_static/{bundle}) is not loaded on this page. Build the ' +
        'book with hazardval.book.build_book.</p>';
      return;
    }}
    window.vegaEmbed(el, spec, embedOpt).catch(function (err) {{
      el.innerHTML = '<p style="color:#b00">Chart error: ' + err.message + '</p>';
      console.error(err);
    }});
  }}
  if (document.readyState === "loading") {{
    document.addEventListener("DOMContentLoaded", draw);
  }} else {{
    draw();
  }}
}})();
</script>
"""


def _json_for_script(obj: Any) -> str:
    # "</" would end the <script> element early; "<!--" could open a comment.
    text = json.dumps(obj, separators=(",", ":"))
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")


def offline_chart_html(
    spec: dict, embed_options: dict | None = None, div_id: str | None = None
) -> str:
    """Return the HTML snippet that draws one Vega-Lite spec offline.

    Parameters
    ----------
    spec : dict
        Vega-Lite specification (``chart.to_dict()``).
    embed_options : dict, optional
        Options passed to ``vegaEmbed``; defaults hide the external
        "Open in Vega Editor" action.
    div_id : str, optional
        Id of the container ``<div>``; a random one by default.

    Returns
    -------
    str
        A ``<div class="hazardval-vega">`` plus an inline ``<script>``; no
        external references.  Needs ``window.vegaEmbed`` from
        :data:`VEGA_BUNDLE_PATH` on the page.
    """
    opts = dict(_DEFAULT_EMBED_OPTIONS)
    opts.update(embed_options or {})
    opts.setdefault("mode", "vega-lite")
    return _CHART_TEMPLATE.format(
        cls=CHART_CLASS,
        div_id=div_id or f"hazardval-vega-{uuid.uuid4().hex}",
        spec=_json_for_script(spec),
        embed_options=_json_for_script(opts),
        bundle=VEGA_BUNDLE_PATH,
    )


def _offline_renderer(spec: dict, **metadata: Any) -> dict[str, str]:
    embed_options = metadata.get("embed_options")
    return {
        "text/html": offline_chart_html(spec, embed_options=embed_options),
        "text/plain": "<altair chart: rendered offline by hazardval.book>",
    }


def enable_offline_altair(embed_options: dict | None = None) -> str:
    """Make altair charts render offline in the built book.

    Call once at the top of each book notebook, before displaying a chart.

    Parameters
    ----------
    embed_options : dict, optional
        Default ``vegaEmbed`` options for every chart (merged over the
        module defaults).

    Returns
    -------
    str
        The name of the enabled renderer (:data:`RENDERER_NAME`).

    Notes
    -----
    The stored notebook output is a small ``text/html`` snippet (the spec plus
    about 1 kB of script); the 0.9 MB JavaScript bundle is shared by all
    pages.  In live JupyterLab the chart shows a notice instead, since the
    bundle is only present in the built book.
    """
    import altair as alt

    if RENDERER_NAME not in alt.renderers.names():
        alt.renderers.register(RENDERER_NAME, _offline_renderer)
    options = {"embed_options": embed_options} if embed_options else {}
    alt.renderers.enable(RENDERER_NAME, **options)
    return RENDERER_NAME


# ---------------------------------------------------------------------------
# Sphinx extension
# ---------------------------------------------------------------------------


def _on_page_context(app, pagename, templatename, context, doctree) -> None:
    # Only pages that contain a chart load the bundle.  Sphinx (>= 3.5)
    # scopes add_js_file called here to the current page and computes the
    # right relative path ("../_static/..." for nested pages).
    if CHART_CLASS in (context.get("body") or ""):
        app.add_js_file(VEGA_BUNDLE_PATH, priority=400)


def _on_build_finished(app, exc) -> None:
    # MathJax is copied only for the local mathjax_path that _config.yml sets.
    if exc is None and getattr(app.builder, "format", None) == "html":
        mathjax = app.config.mathjax_path == MATHJAX_PATH
        write_static_assets(Path(app.outdir) / "_static", mathjax=mathjax)


def setup(app) -> dict[str, Any]:
    """Sphinx entry point: ship the vega bundle and MathJax with the HTML.

    Adds the vega bundle to pages that contain an offline chart and writes it
    to ``_static`` after the build, with MathJax when ``mathjax_path`` is
    :data:`MATHJAX_PATH` (``_config.yml`` sets it; a book without it gets
    Sphinx's default, a CDN URL, which :func:`remote_references` reports).

    Parameters
    ----------
    app : sphinx.application.Sphinx
        The Sphinx application.

    Returns
    -------
    dict
        Extension metadata.
    """
    app.connect("html-page-context", _on_page_context)
    app.connect("build-finished", _on_build_finished)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}


# ---------------------------------------------------------------------------
# Build
# ---------------------------------------------------------------------------


def build_book(
    repo_root: str | os.PathLike = ".",
    *,
    book_dir: str | os.PathLike = "book",
    config: str | os.PathLike = "_config.yml",
    output_dir: str | os.PathLike | None = None,
    warnings_as_errors: bool = True,
    keep_going: bool = True,
    all_pages: bool = True,
    timeout: float | None = 1800,
    quiet: bool = True,
) -> Path:
    """Build the Jupyter Book to HTML and return the HTML directory.

    Runs ``jupyter-book build <book_dir> --config <config> --path-output
    <output_dir> -W --keep-going --all`` in a subprocess (with the
    repository root on ``PYTHONPATH``).  Notebooks
    are not executed (``execute_notebooks: off`` in ``_config.yml``).

    Parameters
    ----------
    repo_root : path-like, default "."
        Repository root; ``book_dir`` and ``config`` are relative to it.
    book_dir : path-like, default "book"
        Folder with ``_toc.yml`` and the pages.
    config : path-like, default "_config.yml"
        The Jupyter Book configuration file.
    output_dir : path-like, optional
        Where ``_build/`` goes; default ``book_dir`` (``book/_build/html``).
        Note that plain ``jupyter-book build book --config _config.yml``
        without ``--path-output`` writes ``_build/`` next to the config file
        (the repo root) instead.
    warnings_as_errors : bool, default True
        Pass ``-W`` so that any Sphinx warning fails the build.
    keep_going : bool, default True
        With ``-W``, report all warnings before failing.
    all_pages : bool, default True
        Rebuild every page (``--all``), not only changed ones.
    timeout : float, optional
        Seconds before the build is killed.
    quiet : bool, default True
        Pass ``-q`` (warnings are still printed and captured).

    Returns
    -------
    pathlib.Path
        The built HTML directory (``.../_build/html``).

    Raises
    ------
    BookBuildError
        If the build fails or produces no ``index.html``; the message contains
        the warnings and the tail of the build log.
    """
    root = Path(repo_root).resolve()
    book = (root / book_dir).resolve()
    cfg = (root / config).resolve()
    if not (book / "_toc.yml").is_file():
        raise BookBuildError(f"no _toc.yml in {book}")
    if not cfg.is_file():
        raise BookBuildError(f"config file not found: {cfg}")
    out_base = Path(output_dir).resolve() if output_dir is not None else book

    cmd = [
        sys.executable,
        "-c",
        "import sys; from jupyter_book.cli.main import main; sys.exit(main())",
        "build",
        str(book),
        "--config",
        str(cfg),
        "--toc",
        str(book / "_toc.yml"),
        "--path-output",
        str(out_base),
        "--builder",
        "html",
    ]
    if warnings_as_errors:
        cmd.append("-W")
        if keep_going:
            cmd.append("--keep-going")
    if all_pages:
        cmd.append("--all")
    if quiet:
        cmd.append("-q")

    env = dict(os.environ)
    # The repo root (for the book's own imports) and the folder holding this
    # hazardval package (for the hazardval.book Sphinx extension).
    paths = [str(root), str(Path(__file__).resolve().parents[1])]
    if env.get("PYTHONPATH"):
        paths.append(env["PYTHONPATH"])
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    env.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            cmd, cwd=root, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired as err:
        raise BookBuildError(f"jupyter-book build timed out after {timeout} s") from err
    elapsed = time.perf_counter() - t0
    html_dir = out_base / "_build" / "html"
    log = (proc.stdout or "") + (proc.stderr or "")
    warnings = [ln for ln in log.splitlines() if re.search(r"WARNING|ERROR", ln)]
    if proc.returncode != 0 or warnings_as_errors and warnings:
        tail = "\n".join(log.splitlines()[-40:])
        raise BookBuildError(
            f"jupyter-book build failed (exit {proc.returncode}, {elapsed:.1f} s)\n"
            f"command: {' '.join(cmd)}\n"
            f"warnings/errors:\n  " + "\n  ".join(warnings or ["(none)"]) + "\n"
            f"log tail:\n{tail}"
        )
    if not (html_dir / "index.html").is_file():
        raise BookBuildError(f"build finished but {html_dir}/index.html is missing")
    return html_dir


# ---------------------------------------------------------------------------
# Offline check
# ---------------------------------------------------------------------------

_REMOTE_RE = re.compile(r"^\s*(?:[a-zA-Z][a-zA-Z0-9+.-]*:)?//", re.ASCII)
_LOCAL_SCHEMES = ("data:", "blob:", "file:", "about:", "javascript:", "mailto:", "#")
# <link rel=...> values that do not make the browser fetch anything.
_NONLOADING_RELS = {
    "canonical", "alternate", "author", "license", "help", "next", "prev",
    "index", "search", "me", "bookmark", "nofollow", "noopener", "noreferrer",
    "external", "tag", "first", "last", "up", "contents", "top", "start",
}
_CSS_URL_RE = re.compile(r"""url\(\s*(['"]?)([^'")]+)\1\s*\)""", re.I)
_CSS_IMPORT_RE = re.compile(r"""@import\s+(['"])([^'"]+)\1""", re.I)
# Hosts of CDNs, web fonts and trackers; any mention in JS is suspicious.
_CDN_HOST_RE = re.compile(
    r"(?:cdn\.jsdelivr\.net|unpkg\.com|cdnjs\.cloudflare\.com|fonts\.googleapis\.com|"
    r"fonts\.gstatic\.com|kit\.fontawesome\.com|use\.fontawesome\.com|"
    r"ka-f\.fontawesome\.com|code\.jquery\.com|ajax\.googleapis\.com|polyfill\.io|"
    r"googletagmanager\.com|google-analytics\.com|plausible\.io|esm\.sh|"
    r"cdn\.skypack\.dev|stackpath\.bootstrapcdn\.com|maxcdn\.bootstrapcdn\.com|"
    r"cdn\.mathjax\.org|requirejs\.org|hypothes\.is|utteranc\.es|mybinder\.org)",
    re.I,
)
_JS_LOAD_RE = re.compile(
    r"""(?:\bimport\s*\(\s*|\bimportScripts\s*\(\s*|\bfrom\s*|\.src\s*=\s*)"""
    r"""(['"`])((?:https?:)?//[^'"`]+)\1""",
    re.I,
)


def _is_remote(url: str | None) -> bool:
    if not url:
        return False
    u = url.strip()
    if u.lower().startswith(_LOCAL_SCHEMES):
        return False
    return bool(_REMOTE_RE.match(u))


def _scan_css(text: str, file: Path, kind: str = "css") -> list[RemoteReference]:
    found = []
    for m in _CSS_URL_RE.finditer(text):
        if _is_remote(m.group(2)):
            found.append(RemoteReference(file, f"{kind} url()", m.group(2)))
    for m in _CSS_IMPORT_RE.finditer(text):
        if _is_remote(m.group(2)):
            found.append(RemoteReference(file, f"{kind} @import", m.group(2)))
    return found


def _scan_js(text: str, file: Path, kind: str = "js") -> list[RemoteReference]:
    matches = list(_JS_LOAD_RE.finditer(text))
    found = [RemoteReference(file, f"{kind} load", m.group(2)) for m in matches]
    loads = [m.span(2) for m in matches]
    seen = set()
    for m in _CDN_HOST_RE.finditer(text):
        if any(a <= m.start() < b for a, b in loads):
            continue  # already reported as a load
        snippet = text[max(0, m.start() - 40) : m.end() + 40].replace("\n", " ")
        if snippet not in seen:
            seen.add(snippet)
            found.append(RemoteReference(file, f"{kind} cdn", snippet))
    return found


class _HTMLScanner(html.parser.HTMLParser):
    _SRC_TAGS = {
        "script": "src", "img": "src", "iframe": "src", "frame": "src",
        "source": "src", "video": "src", "audio": "src", "track": "src",
        "embed": "src", "input": "src", "object": "data",
    }

    def __init__(self, file: Path) -> None:
        super().__init__(convert_charrefs=True)
        self.file = file
        self.found: list[RemoteReference] = []
        self._in: str | None = None

    def _add(self, kind: str, url: str) -> None:
        self.found.append(RemoteReference(self.file, kind, url))

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k.lower(): (v or "") for k, v in attrs}
        attr = self._SRC_TAGS.get(tag)
        if attr and _is_remote(a.get(attr)):
            self._add(f"{tag}[{attr}]", a[attr])
        if tag == "video" and _is_remote(a.get("poster")):
            self._add("video[poster]", a["poster"])
        for key in ("srcset", "imagesrcset"):
            for part in a.get(key, "").split(","):
                url = part.strip().split(" ")[0] if part.strip() else ""
                if _is_remote(url):
                    self._add(f"{tag}[{key}]", url)
        if tag == "link" and _is_remote(a.get("href")):
            rels = set(a.get("rel", "").lower().split())
            if not rels or rels - _NONLOADING_RELS:
                self._add(f"link[{a.get('rel', '')}]", a["href"])
        if "style" in a:
            self.found.extend(_scan_css(a["style"], self.file, "style attr"))
        if tag in ("script", "style"):
            self._in = tag

    def handle_endtag(self, tag: str) -> None:
        if tag == self._in:
            self._in = None

    def handle_data(self, data: str) -> None:
        if self._in == "style":
            self.found.extend(_scan_css(data, self.file, "<style>"))
        elif self._in == "script":
            self.found.extend(_scan_js(data, self.file, "<script>"))


#: URL fragments that :func:`remote_references` skips by default: default
#: paths inside MathJax's bundled speech-rule-engine that MathJax overrides
#: with its local ``sre/`` folder, or that only Internet Explorer uses.
KNOWN_HARMLESS: tuple[str, ...] = (
    "cdn.jsdelivr.net/npm/speech-rule-engine@",
    "cdn.jsdelivr.net/npm/sre-mathmaps-ie@",
    "cdn.jsdelivr.net/npm/wicked-good-xpath@",
)


def remote_references(
    html_dir: str | os.PathLike, ignore: Iterable[str] = KNOWN_HARMLESS
) -> list[RemoteReference]:
    """List references to remote resources in a built HTML tree.

    Scans every ``.html``, ``.css``, ``.js`` and ``.mjs`` file for resources
    a browser would fetch from another host: ``<script src>``, loading
    ``<link href>`` (stylesheets, fonts, icons, preloads), ``<img>``,
    ``<iframe>``, media ``src``/``srcset``, CSS ``url()``/``@import``, and in
    JavaScript dynamic ``import()``/``importScripts``/``.src =`` with remote
    URLs or any mention of well-known CDN / web-font / analytics hosts.
    Plain hyperlinks (``<a href>``) are not reported.

    Parameters
    ----------
    html_dir : path-like
        The built HTML directory (e.g. returned by :func:`build_book`).
    ignore : iterable of str, default KNOWN_HARMLESS
        Substrings; references whose URL contains one of them are dropped.
        Pass ``()`` to see everything.

    Returns
    -------
    list of RemoteReference
        Empty when the build is fully offline.
    """
    root = Path(html_dir)
    found: list[RemoteReference] = []
    for path in sorted(root.rglob("*")):
        suffix = path.suffix.lower()
        if not path.is_file() or suffix not in {".html", ".htm", ".css", ".js", ".mjs"}:
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        rel = path.relative_to(root)
        if suffix in {".html", ".htm"}:
            scanner = _HTMLScanner(rel)
            scanner.feed(text)
            scanner.close()
            found.extend(scanner.found)
        elif suffix == ".css":
            found.extend(_scan_css(text, rel))
        else:
            found.extend(_scan_js(text, rel))
    ignore = tuple(ignore)
    return [r for r in found if not any(s in r.url for s in ignore)]
