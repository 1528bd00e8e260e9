"""BibTeX from ``CITATION.cff``: the paper (the preferred citation) and this companion.

The cite page shows :func:`bibtex_entries` through the ``hazardval-bibtex`` directive
(:mod:`hazardval.book.directives`), so it is generated from the file at every build and
cannot drift from it. :func:`reproduction_note` is the citation of one exact
reproduction: the companion's version, the commit and the datasets' fingerprints.
"""

from __future__ import annotations

import re
from pathlib import Path

from ..errors import OutputError

_STOP_WORDS = {"a", "an", "the", "when", "is", "of", "for", "and", "to", "in", "on"}


def load_citation(path="CITATION.cff") -> dict:
    """Read a ``CITATION.cff`` file (YAML).

    Raises
    ------
    OutputError
        If the file is missing or has no ``title``.
    """
    import yaml

    path = Path(path)
    if not path.is_file():
        raise OutputError(f"citation file must exist; {path} is not a file")
    data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    if not data.get("title"):
        raise OutputError(f"citation file must have a title; {path} has none")
    return data


def _clean(text) -> str:
    return re.sub(r"\s+", " ", str(text)).strip()


def _persons(authors):
    from pybtex.database import Person

    people = []
    for author in authors or []:
        if "family-names" in author:
            given = author.get("given-names", "")
            people.append(Person(f"{author['family-names']}, {given}".strip(", ")))
        else:  # an entity: braces keep BibTeX from splitting it into first and last names
            people.append(Person(f"{{{_clean(author['name'])}}}"))
    return people


def _key(authors, title):
    first = authors[0] if authors else {}
    # A person's entry is keyed by the family name, an entity's by the title alone.
    who = first.get("family-names") or ""
    words = [w for w in re.findall(r"[a-z0-9]+", title.lower()) if w not in _STOP_WORDS][:3]
    return "_".join(([re.sub(r"[^a-z0-9]+", "", who.lower())] if who else []) + words)


def _date_fields(reference):
    date = reference.get("date-released") or reference.get("date-published")
    fields = {}
    if date:
        date = str(date)
        fields["year"], fields["month"] = date[:4], str(int(date[5:7])) if len(date) >= 7 else None
        fields["date"] = date
    elif reference.get("year"):
        fields["year"] = str(reference["year"])
    return {k: v for k, v in fields.items() if v}


def _entry(kind, reference, extra=()):
    from pybtex.database import BibliographyData, Entry

    title = _clean(reference["title"])
    fields = {"title": f"{{{title}}}"}
    for cff, bib in (("version", "version"), ("doi", "doi"), ("url", "url"), ("repository-code", "url"),
                     ("license", "license"), ("journal", "journal"), ("notes", "note")):
        if reference.get(cff) and bib not in fields:
            fields[bib] = _clean(reference[cff])
    fields.update(_date_fields(reference))
    fields.update(dict(extra))
    entry = Entry(kind, fields=list(fields.items()), persons={"author": _persons(reference.get("authors"))})
    data = BibliographyData({_key(reference.get("authors") or [], title): entry})
    return data.to_string("bibtex").strip()


_BIBTEX_TYPES = {"unpublished": "unpublished", "article": "article", "conference-paper": "inproceedings",
                 "software": "software", "report": "techreport", "thesis": "phdthesis"}


def bibtex_entries(citation: dict) -> dict:
    """BibTeX entries of ``CITATION.cff``.

    Parameters
    ----------
    citation : dict
        :func:`load_citation` output.

    Returns
    -------
    dict
        ``{"paper": ..., "software": ...}``: the preferred citation (the paper) and the
        software itself (``@software``, with its version and release date).

    Raises
    ------
    OutputError
        If the file has no ``preferred-citation``.
    """
    paper = citation.get("preferred-citation")
    if not paper:
        raise OutputError("citation file must have a preferred-citation (the paper)")
    kind = _BIBTEX_TYPES.get(paper.get("type", "article"), "misc")
    return {"paper": _entry(kind, paper), "software": _entry("software", citation)}


def find_citation_file(start=".") -> Path:
    """``CITATION.cff`` of the repository: in ``start`` or a parent folder, else beside the package.

    Raises
    ------
    OutputError
        If there is none.
    """
    start = Path(start).resolve()
    for folder in (start, *start.parents, Path(__file__).resolve().parents[2]):
        if (folder / "CITATION.cff").is_file():
            return folder / "CITATION.cff"
    raise OutputError(f"citation file must exist; no CITATION.cff in {start}, its parents or beside hazardval")


def reproduction_note(datasets, *, citation=None) -> str:
    """How to cite one exact reproduction: version, commit and dataset fingerprints (Markdown).

    Parameters
    ----------
    datasets : dict
        ``{title: xarray.Dataset}`` of the sweeps the reproduction rests on.
    citation : path-like, optional
        The ``CITATION.cff`` file (default: :func:`find_citation_file` from the working folder).

    Returns
    -------
    str
        A list of the identifying values and a BibTeX ``@software`` entry whose ``note``
        names the commit and the fingerprints.
    """
    from ..analysis import dataset_summary

    summary = dataset_summary(datasets)
    versions = sorted({str(v) for v in summary.loc["hazardval"]})
    commits = sorted({str(v) for v in summary.loc["git commit"]})
    prints = [f"{title}: {summary.loc['fingerprint', title]}" for title in summary.columns]
    cff = load_citation(citation if citation is not None else find_citation_file())
    note = f"commit {', '.join(commits)}; datasets {'; '.join(prints)}"
    entry = _entry("software", {**cff, "version": ", ".join(versions)}, extra=[("note", note)])
    lines = [f"- **hazardval version:** {', '.join(versions)}", f"- **commit:** `{', '.join(commits)}`"]
    lines += [f"- **{title} dataset fingerprint:** `{summary.loc['fingerprint', title]}`" for title in summary.columns]
    return "\n".join(lines) + "\n\n```bibtex\n" + entry + "\n```\n"
