"""A book built without some of its pages (``hazardval reproduce --skip`` / ``hazardval build --skip``).

:func:`book_without` writes a build source beside the run's other staged files, never in
``book/``: the book's files linked (or copied) into it but the left-out pages, and three
things generated for it:

* its ``_toc.yml``, the book's own without the left-out chapters (``book/_toc.yml`` is untouched);
* the links of the other pages to a left-out one, as plain text with "(left out of this build)"
  (a link to a page that is not built would fail the build, whose warnings are errors);
* a paragraph under the title of the root page (``intro.md``) naming each left-out chapter and
  why: "This build leaves out 06_calibration (Calibration): ...". It is plain Markdown, so the
  PDF supplement, typeset from the same source, says it too.

The book's content key (:func:`hazardval.book.provenance.book_digest`) is taken of this source,
so a later build of the whole book rebuilds the HTML and the PDF.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

#: What the build source never holds (as :class:`hazardval.book.reproduce.Staging` copies book/).
IGNORED = ("_build", "*.failed.ipynb", "*.partial", ".*")


def _link_or_copy(source, target):
    """A hard link where the filesystem allows one (the build only reads its source), else a copy."""
    try:
        os.link(source, target)
    except OSError:
        shutil.copy2(source, target)


def _replace(path: Path, text: str) -> None:
    """Write ``text`` as a new file at ``path`` (never through the link to the book's own file)."""
    path.unlink(missing_ok=True)
    path.write_text(text, encoding="utf-8")


def _without_chapters(entries, names):
    """The toc entries (chapters or sections, nested) that are not the pages ``names``."""
    kept = []
    for entry in entries:
        if Path(str(entry.get("file", ""))).with_suffix("").as_posix() in names:
            continue
        entry = dict(entry)
        for key in ("sections", "chapters"):
            if key in entry:
                entry[key] = _without_chapters(entry[key], names)
                if not entry[key]:
                    del entry[key]
        kept.append(entry)
    return kept


def toc_without(toc: dict, names) -> dict:
    """The table of contents ``toc`` (sphinx-external-toc) without the pages ``names``; a part left empty goes too."""
    toc = dict(toc)
    if "chapters" in toc:
        toc["chapters"] = _without_chapters(toc["chapters"], names)
    if "parts" in toc:
        parts = [dict(part, chapters=_without_chapters(part.get("chapters", []), names)) for part in toc["parts"]]
        toc["parts"] = [part for part in parts if part["chapters"]]
    return toc


def unlinked(text: str, names) -> str:
    """``text`` with its Markdown links to the pages ``names`` as plain text."""
    if not names:
        return text
    pattern = re.compile(r"\[([^\]]+)\]\(\s*(?:\./)?(" + "|".join(map(re.escape, names))
                         + r")(?:\.ipynb|\.md)(?:#[^)\s]*)?\s*\)")
    return pattern.sub(lambda m: f"{m.group(1)} (left out of this build)", text)


def page_title(page: Path) -> str | None:
    """The first heading of an executed notebook's Markdown cells (None if none can be read)."""
    import nbformat

    try:
        notebook = nbformat.read(str(page), as_version=4)
    except Exception:  # noqa: BLE001 - a damaged page has no title; the note names it without one
        return None
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            heading = re.search(r"^#+\s+(.+?)\s*$", cell.source, flags=re.M)
            if heading:
                return heading.group(1)
    return None


def note(left_out: dict, titles: dict) -> str:
    """The paragraph that names the left-out pages: ``{name: why}``, ``{name: title or None}``."""
    sentences = [f"This build leaves out {name}" + (f" ({titles[name]})" if titles.get(name) else "") + f": {why}."
                 for name, why in left_out.items()]
    return "**" + " ".join(sentences) + "** Without `--skip`, `hazardval reproduce` builds the whole book."


def _with_note(text: str, paragraph: str) -> str:
    """``text`` with ``paragraph`` under its first heading (at its top when it has none)."""
    lines = text.splitlines(keepends=True)
    at = next((i + 1 for i, line in enumerate(lines) if line.startswith("# ")), 0)
    return "".join(lines[:at]) + f"\n{paragraph}\n\n" + "".join(lines[at:])


def _unlink_notebook(path: Path, names) -> None:
    """Rewrite the Markdown cells of the notebook ``path`` without links to ``names`` (only if one has any)."""
    import nbformat

    notebook = nbformat.read(str(path), as_version=4)
    changed = False
    for cell in notebook.cells:
        if cell.cell_type == "markdown" and unlinked(cell.source, names) != cell.source:
            cell.source, changed = unlinked(cell.source, names), True
    if changed:
        path.unlink()
        nbformat.write(notebook, str(path))


def book_without(source, left_out: dict, target) -> Path:
    """Write into ``target`` (made; it must not exist) the build source of the book ``source`` without the pages
    of ``left_out`` (``{name: why}``; see the module docstring); return ``target``."""
    import yaml

    source, target, names = Path(source), Path(target), list(left_out)
    titles = {name: page_title(source / f"{name}.ipynb") for name in names if (source / f"{name}.ipynb").is_file()}
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copytree(source, target, symlinks=True, copy_function=_link_or_copy,
                    ignore=shutil.ignore_patterns(*IGNORED, *(f"{name}.ipynb" for name in names)))
    toc = yaml.safe_load((source / "_toc.yml").read_text(encoding="utf-8"))
    _replace(target / "_toc.yml", yaml.safe_dump(toc_without(toc, names), sort_keys=False))
    for page in sorted(target.rglob("*.md")):
        if page.is_file() and not page.is_symlink():
            text = page.read_text(encoding="utf-8")
            if unlinked(text, names) != text:
                _replace(page, unlinked(text, names))
    for page in sorted(target.glob("*.ipynb")):
        if page.is_file() and not page.is_symlink():
            _unlink_notebook(page, names)
    root = target / f"{Path(str(toc['root'])).with_suffix('')}.md"
    if root.is_file() and not root.is_symlink():
        _replace(root, _with_note(root.read_text(encoding="utf-8"), note(left_out, titles)))
    return target
