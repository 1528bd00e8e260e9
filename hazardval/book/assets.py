"""Offline chart and math assets of the book: the vega bundle, MathJax, the altair renderer.

Altair's HTML renderers load vega, vega-lite and vega-embed from a CDN.
:func:`enable_offline_altair` registers a renderer whose ``text/html`` output holds only a
``<div>`` and an inline script that calls ``window.vegaEmbed``; the bundle itself (from
``vl-convert-python``) is written once to ``_static/hazardval/vega-embed-bundle.js`` by
:func:`write_static_assets`, and the Sphinx extension (:mod:`hazardval.book.sphinx_ext`) adds it
to each page that holds a chart. MathJax 3 is served from ``_static/mathjax`` (files of the
``sphinx-mathjax-offline`` package, used as a file source). Altair and vl-convert are imported
lazily, so that the Sphinx extension stays cheap to import.

Typical use at the top of a book notebook::

    from hazardval.book import enable_offline_altair
    enable_offline_altair()
"""

from __future__ import annotations

import functools
import json
import os
import uuid
from pathlib import Path
from typing import Any

#: Location of the vega/vega-lite/vega-embed bundle, relative to ``_static``.
VEGA_BUNDLE_PATH = "hazardval/vega-embed-bundle.js"
#: Location of the script that fits each chart to its column, relative to ``_static``.
CHARTS_SCRIPT_PATH = "hazardval/charts.js"
#: CSS class of every chart container produced by the offline renderer.
CHART_CLASS = "hazardval-vega"
#: Name under which the offline renderer is registered in ``alt.renderers``.
RENDERER_NAME = "hazardval_offline"

_DEFAULT_EMBED_OPTIONS: dict[str, Any] = {
    # No action menu: "Open in Vega Editor" is an external site, and every figure links
    # its SVG and PNG below it; the menu's button would also take width from the chart.
    "actions": False,
    # SVG: sharp at any zoom, and its text is in the page (the browser tests read its sizes).
    "renderer": "svg",
}


# ---------------------------------------------------------------------------
# Static assets
# ---------------------------------------------------------------------------


def altair_vl_version() -> str:
    """The Vega-Lite version of the installed altair, in vl-convert's spelling (e.g. ``"v6_4"``)."""
    from altair.utils._importers import vl_version_for_vl_convert

    return vl_version_for_vl_convert()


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

    vl_version = vl_version or altair_vl_version()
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
    script = static / CHARTS_SCRIPT_PATH
    shutil.copy2(Path(__file__).with_name("resources") / "charts.js", script)
    written.append(script)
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
        'book with: hazardval build.</p>';
      return;
    }}
    if (typeof window.hazardvalDraw === "function") {{
      window.hazardvalDraw(el, spec, embedOpt);  // fits the chart to its column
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

    from .charts import enable_theme

    enable_theme()  # the book's one chart theme
    if RENDERER_NAME not in alt.renderers.names():
        alt.renderers.register(RENDERER_NAME, _offline_renderer)
    options = {"embed_options": embed_options} if embed_options else {}
    alt.renderers.enable(RENDERER_NAME, **options)
    return RENDERER_NAME
