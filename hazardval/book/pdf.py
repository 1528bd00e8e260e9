"""The PDF supplement: a concise document generated from the executed book and typeset by Typst.

The PDF is not the HTML printed. :func:`supplement_source` writes one Typst source from
what the book's pages hold: a title page (the paper, its authors, this package's version,
the commit and the date), contents, the model page (its equations converted to Typst math
by :mod:`hazardval.book.typst_markup`, under the paper's numbers), then per chapter its
lead, every figure from its static SVG export (at text width, a narrow chart in proportion
to its export, never taller than 60% of the page) and every table (the items
:func:`hazardval.book.figures.figure` and :func:`~hazardval.book.figures.table` store in
the notebook outputs' metadata; a chart shown without them is exported from its
Vega-Lite spec), among them the claims with their verdicts and the calibration summary; and
two appendices: the settings of each page in this build and the fingerprints of the
datasets. It holds no code, no JSON and no words about controls a print does not have.

Why Typst: the ``typst`` package (a wheel with the compiler inside, installed by
``pip install -e ".[book]"``) typesets this document in well under a second of CPU per
page, where rinohtype needed 77-180 s for the Sphinx build of the whole book; nothing
is fetched and no system package is needed.

The entry points: :func:`build_pdf` (returns the PDF's path) and :func:`publish_pdf` (copies it
beside the HTML pages, which link it).
"""

from __future__ import annotations

import json
import re
import shutil
import time
from datetime import datetime, timezone
from pathlib import Path

from ..errors import BuildError
from ..experiments.files import sha256_of
from .typst_markup import blocks, escape, inline

#: File name (without suffix) of the PDF.
PDF_NAME = "hazardval-supplement"
#: The layout (preamble) of the Typst source.
TEMPLATE = Path(__file__).with_name("resources") / "supplement.typ"
#: Pages of the table of contents the PDF leaves out (the introduction, the how-to pages
#: and the explorer, whose controls a print does not have).
LEFT_OUT = ("intro", "rerun", "cite", "07_explorer")
#: Sections of a chapter the PDF leaves out (their content is in the appendices or is code).
LEFT_OUT_SECTIONS = ("Provenance", "Data", "Settings", "The sweep")
#: Words about controls of the HTML page; a sentence holding one is left out of the PDF.
INTERACTION_WORDS = re.compile(r"\b(hover\w*|click\w*|drag\w*|slider\w*|buttons?|zoom\w*|scroll\w*|"
                               r"double-click\w*|drop-downs?|tooltips?)\b", re.I)
#: Columns of a table beyond which it gets a landscape page when its text is wide.
WIDE_COLUMNS = 9
#: Fill colours of the error classes of Tables 2 and 3 (:data:`hazardval.book.paper_tables.ERROR_CLASSES`).
CELL_FILLS = {"err-small": "#e5f5e0", "err-mid": "#fff7bc", "err-large": "#fdd0a2", "err-huge": "#fcbba1",
              "verdict-holds": "#e5f5e0", "verdict-fails": "#fcbba1", "verdict-undecided": "#f0f0f0"}


class PdfBuildError(BuildError, RuntimeError):
    """The PDF could not be typeset; the message says why."""


# --------------------------------------------------------------------------- text


def without_interaction(text: str) -> str:
    """``text`` without the sentences that speak of the page's controls (hover, click, sliders...)."""
    if not text or not INTERACTION_WORDS.search(text):
        return text or ""
    sentences = re.split(r"(?<=[.;])\s+(?=[A-Z(*])", text)
    kept = [s for s in sentences if not INTERACTION_WORDS.search(s)]
    return " ".join(kept)


def _markup(text: str) -> str:
    return inline(without_interaction(text))


def _cell_text(cell):
    from .directives import cell_parts

    return cell_parts(cell)


def _typst_cell(cell, *, header=False, upright=False):
    from .directives import breakable, verdict_class

    text, cols, rows, classes = _cell_text(cell)
    # Long words (setting names) may break after _ = /, as in the HTML: a narrow column wraps them.
    body = " \\ ".join(inline(breakable(line)) for line in text.split("\n"))
    if header:
        body = f"#strong[{body}]"
        if upright:  # a grid's header, turned to read upwards, so that its columns stay narrow
            body = f"#rotate(-90deg, reflow: true)[{body}]"
    else:
        classes = f"{classes} {verdict_class(text)}"
    options = []
    if cols > 1:
        options.append(f"colspan: {cols}")
    if rows > 1:
        options.append(f"rowspan: {rows}")
    fill = next((CELL_FILLS[c] for c in str(classes).split() if c in CELL_FILLS), None)
    if fill:
        options.append(f'fill: rgb("{fill}")')
    return f"table.cell({', '.join(options)})[{body}]" if options else f"[{body}]"


def _plain_width(cell) -> int:
    text = _cell_text(cell)[0]
    text = re.sub(r"\$[^$]*\$", "xxxx", re.sub(r"[*`]", "", text))
    return max((len(line) for line in text.split("\n")), default=0)


#: Width of a letter of a word, in em, for a column's minimum (letters run wider than the 0.45 em of digits).
WORD_EM = 0.56


def _longest_word(cell) -> int:
    """The longest run of a cell's text that cannot wrap (Typst breaks at spaces; long words also after _ = /)."""
    text = re.sub(r"\$[^$]*\$", "xxxx", re.sub(r"[*`]", "", _cell_text(cell)[0]))
    return max((len(word) for word in re.split(r"[\s_=/]+", text)), default=0)


def _shares(widths, minima, capacity):
    """Column widths (characters) in proportion to ``widths`` filling ``capacity``, none under its minimum: a
    column whose share would cut its longest word gets that word's width, the others share the rest."""
    fixed = {}
    while True:
        free = [k for k in range(len(widths)) if k not in fixed]
        room = capacity - sum(fixed.values())
        total = sum(widths[k] for k in free) or 1
        short = [k for k in free if widths[k] * room / total < minima[k]]
        if not short or len(short) == len(free):
            break
        fixed.update({k: minima[k] for k in short})
    if not fixed:
        return widths  # the text's own proportions
    return [round(fixed[k], 1) if k in fixed else round(widths[k] * room / total, 1) for k in range(len(widths))]


def table_source(item) -> tuple[str, bool]:
    """A table item as Typst: ``(source, landscape)``.

    Columns get widths from their longest line; a table of more than :data:`WIDE_COLUMNS`
    columns whose text does not fit the portrait text width gets a landscape page. When the
    text does not fit, the columns share the width in proportion to their longest lines, but
    none narrower than its longest word (a verdict such as "undecidable" is never hyphenated).
    Body text is 8 pt in tables of 6 columns or more, else 9 pt.
    """
    header, body = item.get("header") or [], item.get("body") or []
    columns = sum(_cell_text(c)[1] for c in header[0]) if header else max((len(r) for r in body), default=1)
    widths, minima = [1] * columns, [1] * columns
    for row in body:
        at = 0
        for cell in row:
            span = _cell_text(cell)[1]
            if span == 1 and at < columns:
                widths[at] = max(widths[at], min(_plain_width(cell), 60))
                minima[at] = max(minima[at], _longest_word(cell) * WORD_EM / 0.45)
            at += span
    for row in header:  # a header wraps between its words, never inside one (bold: a little wider)
        at = 0
        for cell in row:
            text, span = _cell_text(cell)[0], _cell_text(cell)[1]
            if span == 1 and at < columns:
                words = str(text).replace("\n", " ").split()
                widths[at] = max(widths[at], max((len(w) for w in words), default=0) + 3)
                minima[at] = max(minima[at], (max((len(w) for w in words), default=0) + 1) * WORD_EM / 0.45)
            at += span
    from .directives import many_short_columns

    grid = many_short_columns(body, columns)  # many narrow columns: headers upright, the page portrait
    if grid:
        widths = [widths[0]] + [2] * (columns - 1)
    size = 8 if columns >= 6 else 9
    estimate = sum(widths) * size * 0.45 + columns * 6  # points, at about 0.45 em per character (digits)
    landscape = columns >= WIDE_COLUMNS and estimate > 480 and not grid
    fits = estimate <= (760 if landscape else 480)
    if not fits and not grid:  # the characters that fit beside the cells' insets, at about 0.45 em each
        capacity = ((760 if landscape else 480) - columns * 6) / (size * 0.45)
        widths = _shares([max(w, 4) for w in widths], minima, capacity)
    spec = ", ".join("auto" if fits else f"{max(w, 4):g}fr" for w in widths)
    align = item.get("align") or []
    aligns = ", ".join({"right": "right", "center": "center"}.get(a, "left") for a in align) if align else ""
    lines = [f"#text(size: {size}pt, table(columns: ({spec},)" + (f", align: ({aligns},)" if aligns else ""),
             ", fill: (x, y) => if y < " + str(len(header)) + " { luma(235) },"]
    if header:
        lines.append("  table.header(" + ", ".join(_typst_cell(c, header=True, upright=grid and k > 0)
                                                   for row in header for k, c in enumerate(row)) + "),")
    for row in body:
        lines.append("  " + ", ".join(_typst_cell(c) for c in row) + ",")
    lines.append("))")
    return "\n".join(lines), landscape


#: The PDF's text width and the tallest figure it prints (points; A4, 2 cm margins).
TEXT_WIDTH_PT = 481.9
FIGURE_MAX_HEIGHT_PT = 560.0
#: The smallest text a figure may print (points).
MIN_FIGURE_TEXT_PT = 7.0


def figure_size(width_px, height_px=None) -> float:
    """The printed width (points) of a figure exported ``width_px`` × ``height_px`` CSS pixels.

    Every figure prints at one scale, the text width over :data:`~hazardval.book.figures.FULL_WIDTH_PX`
    (so the charts' 12 px text prints at 7.6 pt), never wider than the text and never taller than
    :data:`FIGURE_MAX_HEIGHT_PT`: a narrow chart keeps its text at the size of the others.
    """
    from .figures import FULL_WIDTH_PX

    if not width_px:
        return TEXT_WIDTH_PT
    scale = TEXT_WIDTH_PT / FULL_WIDTH_PX
    width = min(TEXT_WIDTH_PT, float(width_px) * scale)
    if height_px:
        height = float(height_px) * width / float(width_px)
        if height > FIGURE_MAX_HEIGHT_PT:
            width *= FIGURE_MAX_HEIGHT_PT / height
    return round(width, 1)


def svg_size(path) -> tuple:
    """``(width, height, smallest font size)`` of an SVG in CSS pixels (None where it does not say)."""
    head = Path(path).read_text(encoding="utf-8", errors="replace")
    width = re.search(r'<svg[^>]*\swidth="([0-9.]+)', head)
    height = re.search(r'<svg[^>]*\sheight="([0-9.]+)', head)
    fonts = [float(f) for f in re.findall(r'font-size[=:]\s*"?([0-9.]+)px', head)]
    return (float(width.group(1)) if width else None, float(height.group(1)) if height else None,
            min(fonts) if fonts else None)


def figure_text_pt(path) -> float | None:
    """The smallest text of a figure as printed (points), from its SVG and :func:`figure_size`."""
    width, height, font = svg_size(path)
    if not (width and font):
        return None
    return font * figure_size(width, height) / width


def _caption(item):
    title, caption, differs = item.get("title"), item.get("caption") or "", item.get("differs")
    text = f"#strong[{escape(title)}.] {_markup(caption)}" if title else _markup(caption)
    if differs and without_interaction(differs):
        text += f" #emph[Here:] {_markup(differs)}"
    return f"[{text}]"


# --------------------------------------------------------------------------- pages


def _toc_files(book_dir: Path) -> list[str]:
    """The book's pages in the order of its table of contents (the root page first)."""
    from sphinx_external_toc.parsing import parse_toc_yaml

    return [str(Path(name).with_suffix("")) for name in parse_toc_yaml(book_dir / "_toc.yml")]


def _cells(path: Path) -> list:
    """The cells of a notebook, their sources and outputs as text (nbformat joins the stored lines)."""
    import nbformat

    return nbformat.read(path, as_version=4).cells


class _Chapter:
    """The Typst blocks of one notebook page, written lazily per section."""

    def __init__(self, work: Path, book_dir: Path, page: str):
        self.work, self.book_dir, self.page = work, book_dir, page
        self.out, self.section, self.pending, self.skip = [], None, None, False
        self.charts = 0

    def heading(self, text):
        self.pending = text
        self.skip = any(text.strip().startswith(s) for s in LEFT_OUT_SECTIONS)

    def emit(self, block, *, item=False):
        if self.skip and not item:  # a figure or table is never left out with its section's prose
            return
        if self.pending is not None:
            self.out.append("== " + inline(self.pending) + "\n")
            self.pending = None
        self.out.append(block)

    def image(self, relative) -> str:
        source = (self.book_dir / relative).resolve()
        target = self.work / "img" / f"{self.page}-{source.name}"
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, target)
        return f"img/{target.name}"

    def chart(self, html) -> str | None:
        """The static SVG of a chart shown without :func:`hazardval.book.figures.figure`."""
        import vl_convert

        from .assets import altair_vl_version

        found = re.search(r"var spec = (\{.*?\});\n", html, re.S)
        if not found:
            return None
        self.charts += 1
        spec = json.loads(found.group(1).replace("<\\/", "</").replace("<\\!--", "<!--"))
        target = self.work / "img" / f"{self.page}-chart{self.charts}.svg"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(vl_convert.vegalite_to_svg(spec, vl_version=altair_vl_version()), encoding="utf-8")
        return f"img/{target.name}"

    def item(self, item):
        if not item.get("pdf", True):
            return  # an auxiliary item of the HTML page
        if item["kind"] == "figure":
            image = self.image(item["image"])
            width, height, _ = svg_size(self.work / image) if image.endswith(".svg") else (item.get("width_px"), None,
                                                                                           None)
            self.emit(f'#item-figure("{image}", {_caption(item)}, {figure_size(width or item.get("width_px"), height)}pt)\n',
                      item=True)
            return
        source, landscape = table_source(item)
        notes = f"[{_markup(item['notes'])}]" if item.get("notes") else "none"
        block = f"#item-table({_caption(item)}, [\n{source}\n], {notes})\n"
        self.emit(f"#page(flipped: true)[\n{block}]\n" if landscape else block, item=True)


#: The page's robustness headline, a directive the HTML build fills in (:mod:`hazardval.book.directives`).
HEADLINE_FENCE = re.compile(r"```\{hazardval-headline\}\s*```")


def robustness_headline(book_dir: Path) -> str:
    """The headline sentence the HTML page shows, from the calibration page's claims × readings matrix."""
    from ..analysis.verdicts import headline_from_csv

    path = book_dir / "data" / "claims_robustness.csv"
    if not path.is_file():
        return "The robustness headline is computed by the calibration page, which this build has not run."
    return headline_from_csv(path)


def notebook_chapter(path: Path, book_dir: Path, work: Path) -> list[str]:
    """The Typst blocks of one executed notebook: title, lead, and each section's items.

    Parameters
    ----------
    path : pathlib.Path
        The executed notebook (``book/NN_name.ipynb``).
    book_dir : pathlib.Path
        The book folder (the items' images are relative to it).
    work : pathlib.Path
        Where the images the Typst source uses are copied or exported.

    Returns
    -------
    list of str
    """
    from .figures import ITEM_KEY

    chapter = _Chapter(work, book_dir, path.stem)
    title = None
    for cell in _cells(path):
        if cell.get("cell_type") == "markdown":
            text = cell.source
            if title is None:
                found = re.search(r"^#\s+(.+)$", text, re.M)
                title = found.group(1) if found else path.stem
                chapter.out.append("= " + inline(title) + "\n")
                lead = re.split(r"\n\s*\n", text[found.end():].strip() if found else text, maxsplit=2)
                for paragraph in lead[:2]:
                    if HEADLINE_FENCE.fullmatch(paragraph.strip()):
                        chapter.out += blocks(robustness_headline(book_dir))
                    elif paragraph.strip() and not paragraph.lstrip().startswith(("*", "-", "$$", "(")):
                        chapter.out += blocks(without_interaction(paragraph))
                continue
            for heading in re.findall(r"^##\s+(.+)$", text, re.M):
                chapter.heading(heading)
            continue
        if cell.get("cell_type") != "code":
            continue
        for output in cell.get("outputs", []):
            item = output.get("metadata", {}).get(ITEM_KEY)
            html = output.get("data", {}).get("text/html") or ""
            if item:
                chapter.item(item)
            elif "hazardval-vega" in html:
                image = chapter.chart(html)
                if image:
                    name = chapter.pending or chapter.section or "Chart"
                    chapter.emit(f'#item-figure("{image}", [#emph[{inline(name)}.]], 100%)\n')
    return chapter.out


def settings_of(path: Path) -> dict:
    """The settings of one executed notebook: its parameters cell, with papermill's injected values over it."""
    from .sphinx_ext import assignments

    cells = _cells(path)
    values = {}
    for tag in ("parameters", "injected-parameters"):
        for cell in cells:
            if tag in cell.get("metadata", {}).get("tags", []):
                values.update(assignments(cell.source))
    return values


def _short(text, limit=48):
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit - 1] + "…"


def settings_appendix(pages: list[Path]) -> list[str]:
    """Appendix: every page's settings in this build (name and value, four columns)."""
    out = ["= Settings of this build\n",
           "Every page of the book is a notebook run with these settings (its defaults, with the values this "
           "build passed over them).\n"]
    for path in pages:
        values = settings_of(path)
        if not values:
            continue
        cells = [f"[{escape(k.replace('_', ' '))}], [{escape(_short(v))}]" for k, v in values.items()]
        out.append(f"== {escape(path.stem.split('_', 1)[-1].replace('_', ' ').capitalize())}\n"
                   f"#text(size: 8pt, table(columns: (auto, 1fr, auto, 1fr), stroke: 0.3pt + luma(200),\n"
                   + ",\n".join(cells) + "))\n")
    return out


def fingerprints(data_dir: Path) -> list[dict]:
    """Per dataset of the build: file, stage, sweep fingerprint, identity and the file's SHA-256 (16 hex)."""
    import xarray as xr

    from .provenance import dataset_identity

    rows = []
    for path in sorted(data_dir.glob("*.nc")):
        with xr.open_dataset(path) as dataset:
            rows.append({"file": path.name, "stage": str(dataset.attrs.get("stage", "")),
                         "fingerprint": str(dataset.attrs.get("fingerprint", "—")),
                         "identity": dataset_identity(dataset), "sha256": sha256_of(path)[:16],
                         "commit": str(dataset.attrs.get("git_commit", ""))})
    return rows


def fingerprint_appendix(rows) -> list[str]:
    cells = [", ".join(f"[{escape(r[k])}]" if k != "fingerprint" else f"[#raw(\"{r[k]}\")]"
                       for k in ("file", "stage", "fingerprint", "sha256")) for r in rows]
    return ["= Dataset fingerprints\n",
            "The datasets behind every number of this document. The fingerprint of a sweep is the hash of "
            "every setting and of the code that made it; SHA-256 is that of the file (first 16 hex digits).\n",
            "#text(size: 8pt, table(columns: (auto, auto, auto, auto), table.header([*file*], [*stage*], "
            "[*fingerprint*], [*SHA-256*]),\n" + ",\n".join(cells) + "))\n"]


# --------------------------------------------------------------------------- the document


def _commit(rows, repo_root) -> str:
    from ..experiments.environment import git_commit

    commits = sorted({r["commit"] for r in rows if r["commit"]})
    return ", ".join(c[:12] for c in commits) if commits else git_commit(repo_root)[:12]


def _meta(repo_root, rows):
    from .. import __version__
    from .citation import find_citation_file, load_citation

    try:
        cff = load_citation(find_citation_file(repo_root))
        paper = cff.get("preferred-citation", {})
        authors = [f"{a.get('given-names', '')} {a.get('family-names', '')}".strip() for a in paper.get("authors", [])]
        title = paper.get("title") or cff.get("title")
    except (OSError, BuildError, ValueError, KeyError):
        authors, title = [], None
    return {"title": title or "When Information is Worth the Risk: Behavioral Valuation for Hazardous Robotic "
                              "Exploration",
            "short_title": "When Information is Worth the Risk: supplementary material",
            "authors": authors or ["A. K. Srivastava", "A. Suresh", "C. Nieto-Granda", "P. Dames"],
            "version": __version__, "commit": _commit(rows, repo_root),
            "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "datasets": f"{len(rows)} netCDF files (fingerprints in the last appendix)",
            "note": "Generated by hazardval from the executed notebooks of the companion book; the interactive "
                    "book (HTML) holds the same figures with their data, and the code of every figure."}


def supplement_source(book_dir, work_dir, *, repo_root=".", data_dir="data") -> Path:
    """Write the Typst source of the supplement (and its images) into ``work_dir``.

    Parameters
    ----------
    book_dir : path-like
        The executed book (``book/`` or a staging copy): ``_toc.yml``, the pages, ``data/``.
    work_dir : path-like
        Folder for ``supplement.typ``, ``meta.json`` and ``img/`` (created).
    repo_root : path-like
        The repository (``CITATION.cff``, the commit when no dataset records one).
    data_dir : str
        The datasets' folder inside ``book_dir``.

    Returns
    -------
    pathlib.Path
        The Typst source.
    """
    book, work = Path(book_dir).resolve(), Path(work_dir).resolve()
    if work.exists():
        shutil.rmtree(work)
    (work / "img").mkdir(parents=True)
    rows = fingerprints(book / data_dir)
    (work / "meta.json").write_text(json.dumps(_meta(repo_root, rows), ensure_ascii=False), encoding="utf-8")
    parts = [TEMPLATE.read_text(encoding="utf-8")]
    notebooks = []
    for page in _toc_files(book):
        if page in LEFT_OUT:
            continue
        markdown, notebook = book / f"{page}.md", book / f"{page}.ipynb"
        if notebook.is_file():
            notebooks.append(notebook)
            parts += notebook_chapter(notebook, book, work)
        elif markdown.is_file():
            parts += blocks(without_interaction(markdown.read_text(encoding="utf-8")))
    parts.append("#counter(heading).update(0)\n#set heading(numbering: \"A.1\")\n")
    parts += settings_appendix(notebooks)
    parts += fingerprint_appendix(rows)
    source = work / "supplement.typ"
    source.write_text("\n".join(parts), encoding="utf-8")
    return source


def build_pdf(repo_root=".", *, book_dir="book", output_dir=None) -> Path:
    """Typeset the supplement with Typst from the executed book.

    Parameters
    ----------
    repo_root : path-like, default "."
    book_dir : path-like
        The executed book, relative to ``repo_root`` (or absolute).
    output_dir : path-like, optional
        Where ``_build/pdf/`` goes (default: ``book_dir``).

    Returns
    -------
    pathlib.Path
        The PDF (``<output_dir>/_build/pdf/hazardval-supplement.pdf``).

    Raises
    ------
    PdfBuildError
        When Typst is not installed or the source does not compile (its first error).
    """
    try:
        import typst
    except ImportError as error:
        raise PdfBuildError(f"typst is not installed ({error})",
                            remedy="pip install -e \".[book]\" (the typst package)") from None
    root = Path(repo_root).resolve()
    book = (root / book_dir).resolve()
    out_base = Path(output_dir).resolve() if output_dir is not None else book
    work = out_base / "_build" / "pdf"
    source = supplement_source(book, work / "source", repo_root=root)
    pdf = work / f"{PDF_NAME}.pdf"
    try:
        typst.compile(str(source), output=str(pdf), root=str(source.parent))
    except Exception as error:  # typst.TypstError and its build errors
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise PdfBuildError(f"Typst could not typeset the supplement: {first}",
                            remedy=f"see {source}") from None
    _drop_false_suspects(pdf)
    return pdf


def _drop_false_suspects(pdf) -> bool:
    """Remove ``/Suspects false`` from the catalog's ``/MarkInfo`` (its default value).

    Typst writes it; poppler (``pdftotext``, ``pdfinfo``) reports "Syntax Error: Suspects object is
    wrong type (boolean)" for any value but true. Without the key the PDF means the same.

    Returns
    -------
    bool
        True when the file was rewritten.
    """
    from pypdf import PdfReader, PdfWriter

    reader = PdfReader(str(pdf))
    mark = reader.trailer["/Root"].get("/MarkInfo")
    mark = mark.get_object() if mark is not None else None
    if mark is None or "/Suspects" not in mark or bool(getattr(mark["/Suspects"], "value", mark["/Suspects"])):
        return False
    from ..experiments.files import atomic_write

    writer = PdfWriter(clone_from=reader)
    del writer._root_object["/MarkInfo"].get_object()["/Suspects"]
    atomic_write(pdf, lambda temporary: writer.write(str(temporary)))
    return True


def publish_pdf(repo_root=".", html_dir=None, *, book_dir="book", output_dir=None, echo=print):
    """Build the PDF and copy it beside the HTML book's pages (the intro page links it).

    The HTML book stays complete when the PDF cannot be made: the failure is reported in
    one line saying how to get the PDF, and None is returned.

    Parameters
    ----------
    repo_root : path-like
    html_dir : path-like, optional
        The built HTML (default ``book/_build/html``).
    book_dir, output_dir : path-like
        As in :func:`build_pdf` (``hazardval reproduce`` typesets its staging copy).
    echo : callable
        Where the one-line report goes.

    Returns
    -------
    dict or None
        ``{"pdf": Path, "seconds": float, "pages": int}``, or None.
    """
    from pypdf import PdfReader

    from ..experiments.files import atomic_write

    root = Path(repo_root).resolve()
    html_dir = Path(html_dir) if html_dir is not None else root / "book" / "_build" / "html"
    start = time.perf_counter()
    try:
        pdf = build_pdf(root, book_dir=book_dir, output_dir=output_dir)
    except PdfBuildError as error:
        echo(f"PDF supplement not written: {error.one_line() if hasattr(error, 'one_line') else error}")
        return None
    target = html_dir / pdf.name
    atomic_write(target, lambda name: shutil.copyfile(pdf, name))
    return {"pdf": target, "seconds": time.perf_counter() - start, "pages": len(PdfReader(target).pages)}
