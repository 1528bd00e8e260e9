"""Figures and tables of the book: static export, the paper's numbers and captions, links.

:func:`figure` shows one altair chart in the built book as the paper's figure: the live
chart (HTML), its static image (exported with vl-convert as SVG and PNG beside its
dataset; the fallback where scripts do not run, in print and in the PDF), the paper's
number and caption, a line on what differs here, and links to the SVG, the PNG, the
dataset and the notebook. :func:`table` does the same for a table (the paper's number
and caption, a line on what differs, the table in its own labelled box).

Both return a small display object whose only rich output is MyST Markdown, which
``myst-nb`` parses with the page (``nb_render_markdown_format: myst`` in ``_config.yml``).
The output's metadata (key :data:`ITEM_KEY`) holds the same item as data (number, caption,
static image, table cells), which the PDF supplement (:mod:`hazardval.book.pdf`) typesets.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from ..errors import InputError
from .paper_numbering import figure_item, table_item

#: Width (CSS pixels) of a static image that fills the PDF's text column.
FULL_WIDTH_PX = 760
#: Key of the item (figure or table as data) in a notebook output's metadata.
ITEM_KEY = "hazardval"


class BookOutput:
    """A notebook output that the book renders from MyST Markdown.

    Parameters
    ----------
    markdown : str
        MyST Markdown (directives allowed).
    text : str
        Plain-text form (shown where Markdown is not rendered).
    item : dict, optional
        The figure or table as data, stored in the output's metadata for the PDF.
    """

    def __init__(self, markdown: str, text: str, item: dict | None = None):
        self.markdown = markdown
        self.text = text
        self.item = item

    def _repr_mimebundle_(self, include=None, exclude=None):
        return {"text/markdown": self.markdown, "text/plain": self.text}

    def _ipython_display_(self):
        from IPython.display import display

        display(self._repr_mimebundle_(), metadata={ITEM_KEY: self.item} if self.item else None, raw=True)

    def __repr__(self):
        return self.text


def export_chart(chart, stem, *, scale=2.0):
    """Write ``stem.svg`` and ``stem.png`` of an altair chart with vl-convert, atomically.

    Parameters
    ----------
    chart : altair.TopLevelMixin
    stem : path-like
        Path without suffix, e.g. ``data/fig5a``.
    scale : float, default 2
        Pixel density of the PNG (2: sharp on high-density screens and in print).

    Returns
    -------
    dict
        ``{"svg": Path, "png": Path, "width": float}``, ``width`` in CSS pixels.
    """
    import vl_convert

    from ..experiments.files import atomic_write
    from .assets import altair_vl_version
    from .charts import enable_theme

    enable_theme()  # the static export uses the book's theme, as the page does
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    spec = chart.to_dict()
    version = altair_vl_version()
    svg = vl_convert.vegalite_to_svg(spec, vl_version=version)
    png = vl_convert.vegalite_to_png(spec, vl_version=version, scale=scale)
    paths = {"svg": stem.with_suffix(".svg"), "png": stem.with_suffix(".png")}
    atomic_write(paths["svg"], lambda name: Path(name).write_text(svg, encoding="utf-8"))
    atomic_write(paths["png"], lambda name: Path(name).write_bytes(png))
    width = re.search(r'<svg[^>]*\swidth="([0-9.]+)', svg)
    return {**paths, "width": float(width.group(1)) if width else FULL_WIDTH_PX}


def _fence(text, char="`"):
    """A code fence longer than any run of ``char`` inside ``text``."""
    longest = max((len(m) for m in re.findall(f"{re.escape(char)}+", text)), default=0)
    return char * max(3, longest + 1)


def _links(files, *, notebook):
    """The links line (HTML) and the file list (PDF) under a figure."""
    shown = [f"{{download}}`{title} <{path}>`" for title, path in files]
    if notebook:
        shown.append(f"{{download}}`notebook <{notebook}.ipynb>`")
    listed = ", ".join(f"`{Path(path).name}`" for _, path in files)
    where = f"; notebook `notebooks/{notebook}.ipynb`" if notebook else ""
    return ("```{only} html\n" + "Files: " + " · ".join(shown) + "\n```\n\n"
            "```{only} not html\n" + f"Files (folder `book/data/` of the companion): {listed}{where}.\n```\n")


def text_of(number, panels, caption):
    """The caption of a figure: the paper's for one of its figures, else ``caption``."""
    return figure_item(number).full_caption(panels) if number is not None else caption


def _heading(number, panels, caption, differs):
    if number is not None:
        item = figure_item(number)
        title, text = item.name(panels), item.full_caption(panels)
    else:
        title, text = None, caption
    lines = [f"**{title}.** {text}" if title else text]
    if differs:
        lines.append(f"*Here:* {differs}")
    return title, "\n\n".join(line for line in lines if line)


def figure(chart, name, *, number=None, panels=None, caption=None, differs=None, dataset=None,
           notebook=None, data_dir="data", pdf=True):
    """Show an altair chart as a book figure, with its static export, caption and links.

    Parameters
    ----------
    chart : altair.TopLevelMixin
        A chart of :mod:`hazardval.book.charts`.
    name : str
        File stem of the exported images, e.g. ``"fig5a"`` (written to ``data_dir``).
    number : int, optional
        The paper's figure number (1-6); its caption comes from :mod:`hazardval.book.paper_numbering`.
    panels : str, optional
        The paper's panels this chart shows, e.g. ``"a"`` or ``"a, c"``.
    caption : str, optional
        Caption of a chart that is not one of the paper's figures (``number`` None).
    differs : str, optional
        What differs here from the paper's figure (one line, MyST inline markup).
    dataset : str, optional
        Path of the dataset behind the chart, relative to the page (``data/stage1.nc``).
    notebook : str, optional
        The page's notebook name (``03_stage1``), linked under the figure.
    data_dir : path-like, default "data"
        Folder of the exported images, relative to the working directory (the book folder).
    pdf : bool, default True
        Also in the PDF supplement (False: an auxiliary figure of the HTML page only).

    Returns
    -------
    BookOutput
    """
    from .assets import offline_chart_html

    if number is None and not caption:
        raise InputError("caption must be given for a chart that is not one of the paper's figures")
    title, text = _heading(number, panels, caption, differs)
    exported = export_chart(chart, Path(data_dir) / name)
    rel = Path(data_dir).as_posix()
    files = [("SVG", f"{rel}/{name}.svg"), ("PNG", f"{rel}/{name}.png")]
    if dataset:
        files.append(("dataset", dataset))
    live = offline_chart_html(chart.to_dict(), div_id=f"hazardval-chart-{name}")
    raw = _fence(live)
    width = min(100, round(100 * exported["width"] / FULL_WIDTH_PX))
    alt = (title or caption or name).replace("\n", " ").replace("`", "")
    markdown = (
        f":::{{container}} hazardval-figure\n:name: {name}\n\n"
        f"{raw}{{raw}} html\n{live}\n{raw}\n\n"
        f"```{{image}} {rel}/{name}.*\n:alt: {alt} (static image)\n:class: hazardval-static\n:width: {width}%\n```\n\n"
        f"{text}\n\n{_links(files, notebook=notebook)}\n:::\n"
    )
    item = {"kind": "figure", "name": name, "title": title, "caption": text_of(number, panels, caption),
            "differs": differs, "image": f"{rel}/{name}.svg", "dataset": dataset, "pdf": bool(pdf),
            "width_px": exported["width"]}
    return BookOutput(markdown, f"{title or name}: {rel}/{name}.svg", item)


def _label(key) -> str:
    """A row or column label as a reader reads it: the levels of a MultiIndex key joined by " · "."""
    return " · ".join(str(k) for k in key) if isinstance(key, tuple) else str(key)


def table(rows, *, number=None, caption=None, differs=None, header=None, align=None, label=None, notes=None,
          name=None, pdf=True, classes=None):
    """Show a table in the book: the paper's number and caption, the table in a labelled box.

    Parameters
    ----------
    rows : pandas.DataFrame or list of list
        The body. A DataFrame shows its index as the first column (named by
        ``index.name``) and its columns as the header, unless ``header`` is given.
    number : int, optional
        The paper's table number (1-3).
    caption : str, optional
        Caption of a table that is not one of the paper's.
    differs : str, optional
        What differs here from the paper's table (MyST inline markup).
    header : list of list, optional
        Header rows; a cell is text or ``[text, colspan, rowspan]``.
    align : list of str, optional
        ``"left"``, ``"right"`` or ``"center"`` per column (body cells).
    label : str, optional
        Accessible name of the scrolling box (default: the table's number or caption).
    notes : str, optional
        A line under the table (e.g. what a flag means).
    name : str, optional
        A short identifier of the table (its item's ``name`` for the PDF).
    pdf : bool, default True
        Also in the PDF supplement (False: an auxiliary table of the HTML page only).
    classes : str, optional
        CSS classes of the table (e.g. ``"compare-table"``, the compact layout of Tables 2 and 3).

    Body cells are text, ``[text, colspan, rowspan]`` or ``{"text": ..., "class": ...}``
    (a newline in ``text`` starts a new line of the cell).

    Returns
    -------
    BookOutput
    """
    import pandas as pd

    if isinstance(rows, pd.DataFrame):
        frame = rows
        body = [[_label(i)] + [str(v) for v in r] for i, r in zip(frame.index, frame.itertuples(index=False))]
        header = header or [[_label(tuple(n for n in frame.index.names if n)) or ""]
                            + [_label(c) for c in frame.columns]]
    else:
        body = [[v if isinstance(v, dict) else str(v) for v in r] for r in rows]
    if number is not None:
        item = table_item(number)
        title, text = item.name(), item.caption
        lead = f"**{title}.** {text}"
    elif caption:
        title, lead = None, caption
    else:
        raise InputError("caption must be given for a table that is not one of the paper's tables")
    spec = json.dumps({"header": header or [], "body": body, "align": align}, ensure_ascii=False)
    fence = _fence(spec)
    name = (label or title or caption).replace("\n", " ")
    parts = [lead]
    if differs:
        parts.append(f"*Here:* {differs}")
    options = f":label: {name}\n" + (f":class: {classes}\n" if classes else "")
    parts.append(f"{fence}{{hazardval-table}}\n{options}{spec}\n{fence}")
    if notes:
        parts.append(notes)
    plain = pd.DataFrame([[c["text"] if isinstance(c, dict) else c for c in r] for r in body]).to_string(
        index=False, header=False)
    item = {"kind": "table", "name": name, "title": title, "caption": text if number is not None else caption,
            "differs": differs, "header": header or [], "body": body, "align": align, "notes": notes,
            "pdf": bool(pdf)}
    return BookOutput("\n\n".join(parts) + "\n", f"{title or caption}\n{plain}", item)
