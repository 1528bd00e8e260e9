"""The book's Sphinx extension (``sphinx.local_extensions`` in ``_config.yml``).

It ships the vega bundle and MathJax with the HTML; importing it stays cheap.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .assets import CHART_CLASS, CHARTS_SCRIPT_PATH, MATHJAX_PATH, VEGA_BUNDLE_PATH, write_static_assets


def _on_page_context(app, pagename, templatename, context, doctree) -> None:
    # Only pages that contain a chart load the bundle.  Sphinx (>= 3.5)
    # scopes add_js_file called here to the current page and computes the
    # right relative path ("../_static/..." for nested pages).
    if CHART_CLASS in (context.get("body") or ""):
        app.add_js_file(VEGA_BUNDLE_PATH, priority=400)
        app.add_js_file(CHARTS_SCRIPT_PATH, priority=401)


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
    from . import directives

    directives.setup(app)
    app.connect("html-page-context", _on_page_context)
    app.connect("build-finished", _on_build_finished)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}
