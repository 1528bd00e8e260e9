"""The book's Sphinx directives: wide tables with spanning headers, and BibTeX from CITATION.cff.

``hazardval-table``
    A table given as JSON (header rows whose cells may span columns and rows, body rows,
    column alignment). It becomes an ordinary docutils table, so the HTML and the PDF
    builders both typeset it; in HTML it sits in its own labelled box that scrolls
    sideways when the table is wider than the column. Cells are MyST inline markup.
    Notebooks emit it through :func:`hazardval.book.figures.table`.

``hazardval-bibtex``
    The BibTeX entry of the paper (``paper``) or of this companion (``software``, biblatex;
    ``classic``, a classic-BibTeX ``@misc``), generated at build time from the repository's
    ``CITATION.cff`` by :mod:`hazardval.book.citation`, so the cite page cannot drift from the file.

``hazardval-citation-status``
    A note naming the fields of ``CITATION.cff`` the maintainer has still to fill in (the
    authors, the repository URL) and the file to edit; nothing once they are filled in.

``hazardval-headline``
    The robustness headline ("N of M claims hold under every reading we tried; ..."),
    computed at build time by :func:`hazardval.analysis.verdicts.headline_from_csv` from the
    claims x readings matrix the calibration page wrote (``data/claims_robustness.csv``), with
    a link to that matrix; a note when this build has no matrix.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.util.docutils import SphinxDirective


def cell_parts(cell):
    """``(text, colspan, rowspan, classes)`` of one table cell given as text, ``[text, colspan, rowspan]``
    or ``{"text": ..., "cols": ..., "rows": ..., "class": ...}``."""
    if isinstance(cell, dict):
        return str(cell.get("text", "")), int(cell.get("cols", 1)), int(cell.get("rows", 1)), str(cell.get("class", ""))
    if isinstance(cell, list):
        text, cols, rows = (list(cell) + [1, 1])[:3]
        return str(text), int(cols), int(rows), ""
    return str(cell), 1, 1, ""


#: Cell texts that are verdicts, and their class (a coloured grid in the HTML).
VERDICTS = (("holds", "verdict-holds"), ("✓", "verdict-holds"), ("fails", "verdict-fails"),
            ("✗", "verdict-fails"), ("does not hold", "verdict-fails"), ("?", "verdict-undecided"),
            ("undecid", "verdict-undecided"))


def verdict_class(text) -> str:
    """The CSS class of a cell whose text is a verdict ("holds", "fails (...)", "undecidable",
    "✓", "✗"), else ""."""
    text = str(text).strip().lower()
    for word, name in VERDICTS:
        if text == word or text.startswith(word + " (") or (word == "undecid" and text.startswith(word)
                                                             and len(text) < 40):
            return name
    return ""


def many_short_columns(body, columns) -> bool:
    """A table of many columns holding short values (a grid): its headers are set upright."""
    cells = [cell_parts(c)[0] for row in body for c in row[1:]]
    if columns < 10 or not cells:
        return False
    return sorted(len(str(c)) for c in cells)[len(cells) // 2] <= 3


#: Where a long header word may break (after these characters, outside math and code).
_BREAK_AFTER = re.compile(r"(?<=[_=/])(?=\w)")
_LONG_WORD = re.compile(r"\S{13,}")


def breakable(text: str) -> str:
    """``text`` with a zero-width break opportunity after ``_``, ``=`` and ``/`` inside words of
    13 characters or more (a header such as ``hazard_strikes=every_visit`` then wraps), outside
    ``$math$`` and ```code```."""
    parts = re.split(r"(\$[^$]*\$|`[^`]*`)", str(text))
    return "".join(p if p[:1] in ("$", "`") else _LONG_WORD.sub(lambda m: _BREAK_AFTER.sub("\u200b", m.group(0)), p)
                   for p in parts)


def _row(cells, directive, align):
    row = nodes.row()
    column = 0
    for cell in cells:
        text, cols, rows, classes = cell_parts(cell)
        text = breakable(text)  # long words may break after _ = / (headers and body alike)
        verdict = verdict_class(text)
        # A token too long to break at a word boundary (a commit hash) may break anywhere in its cell.
        long = ["long-token"] if re.search(r"[^\s\u200b]{30,}", re.sub(r"\$[^$]*\$", "", text)) else []
        entry = nodes.entry(classes=classes.split() + ([verdict] if verdict else []) + long)
        if cols > 1:
            entry["morecols"] = cols - 1
        if rows > 1:
            entry["morerows"] = rows - 1
        if align and column < len(align) and align[column] != "left":
            entry["classes"].append(f"text-{align[column]}")
        for line in text.split("\n"):  # each line a paragraph of MyST inline markup
            parsed, messages = directive.state.inline_text(line, directive.lineno)
            entry += nodes.paragraph("", "", *parsed, *messages)
        row += entry
        column += cols
    return row


class HazardvalTable(SphinxDirective):
    """A table from JSON ``{"header": [...rows], "body": [...rows], "align": [...]}``."""

    has_content = True
    option_spec = {"label": directives.unchanged, "class": directives.class_option}

    def run(self):
        spec = json.loads("\n".join(self.content))
        header, body, align = spec.get("header", []), spec["body"], spec.get("align")
        columns = sum(cell_parts(c)[1] for c in header[0]) if header else len(body[0])
        grid = ["many-columns"] if many_short_columns(body, columns) else []
        table = nodes.table(classes=["hazardval-table"] + self.options.get("class", []) + grid)
        group = nodes.tgroup(cols=columns)
        table += group
        for _ in range(columns):
            group += nodes.colspec(colwidth=1)
        if header:
            head = nodes.thead()
            head.extend(_row(r, self, None) for r in header)
            group += head
        rows = nodes.tbody()
        rows.extend(_row(r, self, align) for r in body)
        group += rows
        label = self.options.get("label", "table")
        # The scrolling box is HTML only; the PDF builder ignores raw HTML.
        opening = nodes.raw("", f'<div class="hazardval-table-box" role="region" tabindex="0" '
                                f'aria-label="{html.escape(label, quote=True)}">', format="html")
        closing = nodes.raw("", "</div>", format="html")
        return [opening, table, closing]


def _citation_file(directive) -> Path:
    """The ``CITATION.cff`` the book is built from (recorded as a dependency of the page)."""
    from .citation import find_citation_file

    path = (Path(directive.env.srcdir) / directive.config.hazardval_citation_file).resolve()
    if not path.is_file():  # a staged copy of book/ (hazardval reproduce): the repository's, above it
        path = find_citation_file(directive.env.srcdir)
    directive.env.note_dependency(str(path))
    return path


class HazardvalBibtex(SphinxDirective):
    """The BibTeX entry ``paper``, ``software`` or ``classic`` generated from ``CITATION.cff``."""

    required_arguments = 1
    option_spec = {"key": directives.unchanged}

    def run(self):
        from .citation import bibtex_entries, load_citation

        which = self.arguments[0]
        entries = bibtex_entries(load_citation(_citation_file(self)))
        if which not in entries:
            raise self.error(f"hazardval-bibtex takes one of {', '.join(entries)}; got {which!r}")
        block = nodes.literal_block(entries[which], entries[which], language="bibtex")
        return [block]


class HazardvalCitationStatus(SphinxDirective):
    """A note on the fields of ``CITATION.cff`` still unfilled (:func:`hazardval.book.citation.citation_status`)."""

    def run(self):
        from .citation import citation_status, load_citation

        status = citation_status(load_citation(_citation_file(self)))
        if status is None:
            return []
        note = nodes.note()
        note += nodes.paragraph(status, status)
        return [note]


class HazardvalHeadline(SphinxDirective):
    """The robustness headline from ``data/claims_robustness.csv`` (a dependency of the page), as a paragraph."""

    option_spec = {"matrix": directives.unchanged}

    def run(self):
        from ..analysis.verdicts import headline_from_csv

        srcdir = Path(self.env.srcdir)
        path = srcdir / self.options.get("matrix", "data/claims_robustness.csv")
        self.env.note_dependency(str(path))
        if not path.is_file():
            text = ("The robustness headline is computed by the calibration page, which this build has not run "
                    f"({path.relative_to(srcdir)} is missing).")
        else:
            text = headline_from_csv(path) + (" The {ref}`claims × readings matrix <claims-readings>` shows every "
                                              "verdict.")
        parsed, messages = self.state.inline_text(text, self.lineno)
        return [nodes.paragraph("", "", *parsed, classes=["hazardval-computed"]), *messages]


def setup(app):
    """Register the directives (called from :mod:`hazardval.book.sphinx_ext`)."""
    app.add_config_value("hazardval_citation_file", "../CITATION.cff", "env")
    app.add_directive("hazardval-table", HazardvalTable)
    app.add_directive("hazardval-bibtex", HazardvalBibtex)
    app.add_directive("hazardval-citation-status", HazardvalCitationStatus)
    app.add_directive("hazardval-headline", HazardvalHeadline)
