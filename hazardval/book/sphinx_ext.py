"""The book's Sphinx extension (``sphinx.local_extensions`` in ``_config.yml``).

It ships the vega bundle and MathJax with the HTML, and folds the source of every code
cell (one click shows it), so that a page reads figures first; the notebooks carry no
tags for it. A parameters cell is folded under a one-line summary of its values.
Importing it stays cheap.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from docutils import nodes
from sphinx.transforms.post_transforms import SphinxPostTransform

from .assets import CHART_CLASS, CHARTS_SCRIPT_PATH, MATHJAX_PATH, VEGA_BUNDLE_PATH, write_static_assets


def _on_page_context(app, pagename, templatename, context, doctree) -> None:
    # Only pages that contain a chart load the bundle.  Sphinx (>= 3.5)
    # scopes add_js_file called here to the current page and computes the
    # right relative path ("../_static/..." for nested pages).
    if CHART_CLASS in (context.get("body") or ""):
        app.add_js_file(VEGA_BUNDLE_PATH, priority=400)
        app.add_js_file(CHARTS_SCRIPT_PATH, priority=401)


#: The fold's label of a code cell, closed and open.
SHOW_CODE, HIDE_CODE = "Show code", "Hide code"
#: Cells whose source is the page's settings (papermill's tags).
SETTINGS_TAGS = ("tag_parameters", "tag_injected-parameters")


def assignments(source: str) -> dict:
    """``{name: source text of its value}`` of the top-level assignments (annotated or not) of a
    cell's Python source; ``{}`` when it does not parse."""
    import ast

    try:
        tree = ast.parse(source)
    except SyntaxError:
        return {}
    values = {}
    for statement in tree.body:
        target = statement.target if isinstance(statement, ast.AnnAssign) else (
            statement.targets[0] if isinstance(statement, ast.Assign) else None)
        if isinstance(target, ast.Name) and statement.value is not None:
            values[target.id] = ast.get_source_segment(source, statement.value) or ""
    return values


def settings_summary(source: str, *, limit: int = 8) -> str:
    """One line naming the values a parameters cell assigns, e.g. ``seeds 6, profile None, …``.

    Parameters
    ----------
    source : str
        The cell's Python source (top-level assignments, annotated or not).
    limit : int
        Values named before "and N more".

    Returns
    -------
    str
    """
    values = {name: text if len(text) <= 24 else text[:21] + "…" for name, text in assignments(source).items()}
    shown = [f"{name} = {text}" for name, text in list(values.items())[:limit]]
    more = len(values) - len(shown)
    return ", ".join(shown) + (f" and {more} more" if more > 0 else "")


class FoldCodeCells(SphinxPostTransform):
    """Fold the source of every code cell in the HTML (before myst-nb wraps hidden cells)."""

    default_priority = 150  # myst-nb's HideInputCells runs at 199
    formats = ("html",)

    def run(self, **kwargs):
        for cell in self.document.findall(nodes.container):
            if cell.get("nb_element") != "cell_code" or cell.get("hide_mode") or not cell.children:
                continue
            if cell.children[0].get("nb_element") != "cell_code_source":
                continue  # the source is removed already
            show, hide = SHOW_CODE, HIDE_CODE
            if set(cell.get("classes", [])) & set(SETTINGS_TAGS):
                summary = settings_summary(cell.children[0].astext())
                injected = "tag_injected-parameters" in cell.get("classes", [])
                show = (f"{'Settings of this run' if injected else 'Settings'}: {summary} (show the cell)"
                        if summary else "Show the settings")
                hide = "Hide the settings"
            cell["hide_mode"] = "input"
            cell["prompt_show"], cell["prompt_hide"] = show, hide
        move_settings_cells(self.document)


def _settings_section(document):
    """The page's first section whose title starts with "Settings" (None if it has none)."""
    for section in document.findall(nodes.section):
        title = section.next_node(nodes.title)
        if title is not None and title.parent is section and title.astext().strip().startswith("Settings"):
            return section
    return None


def move_settings_cells(document) -> int:
    """Move the page's parameters cells (and papermill's injected one) into its Settings section.

    They go at the end of the section's own text (before any subsection), in their order.
    Only the display moves: the notebook, its execution and the PDF keep their order.

    Returns
    -------
    int
        The number of cells moved.
    """
    section = _settings_section(document)
    if section is None:
        return 0
    inside = {id(node) for node in section.findall(nodes.container)}
    cells = [c for c in document.findall(nodes.container)
             if c.get("nb_element") == "cell_code" and set(c.get("classes", [])) & set(SETTINGS_TAGS)
             and id(c) not in inside]
    if not cells:
        return 0
    position = next((i for i, child in enumerate(section.children) if isinstance(child, nodes.section)),
                    len(section.children))
    for offset, cell in enumerate(cells):
        cell.parent.remove(cell)
        section.insert(position + offset, cell)
    return len(cells)


def _on_build_finished(app, exc) -> None:
    # MathJax is copied only for the local mathjax_path that _config.yml sets.
    if exc is None and getattr(app.builder, "format", None) == "html":
        mathjax = app.config.mathjax_path == MATHJAX_PATH
        write_static_assets(Path(app.outdir) / "_static", mathjax=mathjax)


def setup(app) -> dict[str, Any]:
    """Sphinx entry point: ship the vega bundle and MathJax with the HTML, fold code cells.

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
    app.add_post_transform(FoldCodeCells)
    app.connect("html-page-context", _on_page_context)
    app.connect("build-finished", _on_build_finished)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}
