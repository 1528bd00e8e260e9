"""BibTeX from ``CITATION.cff``: the paper (the preferred citation) and this companion.

The cite page shows :func:`bibtex_entries` through the ``hazardval-bibtex`` directive
(:mod:`hazardval.book.directives`), so it is generated from the file at every build and
cannot drift from it. :func:`reproduction_note` is the citation of one exact
reproduction: the companion's version, the commit and the datasets' fingerprints.

``CITATION.cff`` is the one place where the maintainer fills in the authors and the
repository URL (``repository-code``); the BibTeX entries and ``.zenodo.json``
(:func:`zenodo_json`; ``python -m hazardval.book.citation`` rewrites it) derive from
it, and :func:`unfilled` / :func:`citation_status` say what is still to be filled in.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from ..errors import OutputError

_STOP_WORDS = {"a", "an", "the", "when", "is", "of", "for", "and", "to", "in", "on"}

#: The author names CITATION.cff carries until the maintainer fills in the real ones.
PLACEHOLDER_AUTHORS = frozenset({"the hazardval authors", "hazardval developers"})

#: The fields classic BibTeX's standard styles (plain, ieeetr, ...) know, the ``@misc`` entry's only ones.
CLASSIC_FIELDS = frozenset({"address", "annote", "author", "booktitle", "chapter", "crossref", "edition", "editor",
                            "howpublished", "institution", "journal", "key", "month", "note", "number",
                            "organization", "pages", "publisher", "school", "series", "title", "type", "volume",
                            "year"})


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


def _bibtex(kind, reference, fields) -> str:
    """One BibTeX entry of ``reference`` (its authors, keyed by :func:`_key`) with ``fields``."""
    from pybtex.database import BibliographyData, Entry

    entry = Entry(kind, fields=list(fields.items()), persons={"author": _persons(reference.get("authors"))})
    key = _key(reference.get("authors") or [], _clean(reference["title"]))
    return BibliographyData({key: entry}).to_string("bibtex").strip()


def _entry(kind, reference, extra=()):
    fields = {"title": f"{{{_clean(reference['title'])}}}"}
    for cff, bib in (("version", "version"), ("doi", "doi"), ("url", "url"), ("repository-code", "url"),
                     ("license", "license"), ("journal", "journal"), ("notes", "note")):
        if reference.get(cff) and bib not in fields:
            fields[bib] = _clean(reference[cff])
    return _bibtex(kind, reference, {**fields, **_date_fields(reference), **dict(extra)})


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
        ``{"paper": ..., "software": ..., "classic": ...}``: the preferred citation (the paper),
        the software itself (``@software``, with its version and release date), and the software
        as a classic-BibTeX ``@misc`` entry (for ``ieeetr``, ``plain``, ...; keyed like the
        ``@software`` one: use one of the two) with only the fields classic BibTeX knows
        (:data:`CLASSIC_FIELDS`): ``howpublished`` is the repository URL in ``\\url{}`` once
        ``repository-code`` is filled in, else "Computer software", and a ``note`` gives the
        version, release date and license.

    Raises
    ------
    OutputError
        If the file has no ``preferred-citation``.
    """
    paper = citation.get("preferred-citation")
    if not paper:
        raise OutputError("citation file must have a preferred-citation (the paper)")
    kind = _BIBTEX_TYPES.get(paper.get("type", "article"), "misc")
    return {"paper": _entry(kind, paper), "software": _entry("software", citation), "classic": _classic(citation)}


def _classic(citation: dict) -> str:
    title = re.sub(r'"([^"]*)"', r"``\1''", _clean(citation["title"]))  # LaTeX quotes: '"' is no quote mark there
    url = citation.get("repository-code") or citation.get("url")
    note = ", ".join(filter(None, [f"version {_clean(citation['version'])}" if citation.get("version") else None,
                                   f"released {citation['date-released']}" if citation.get("date-released") else None,
                                   f"{_clean(citation['license'])} license" if citation.get("license") else None]))
    year = _date_fields(citation).get("year")
    fields = {"title": f"{{{title}}}", "howpublished": f"\\url{{{_clean(url)}}}" if url else "Computer software",
              **({"year": year} if year else {})}
    if note:
        fields["note"] = note[0].upper() + note[1:]
    return _bibtex("misc", citation, fields)


def unfilled(citation: dict) -> list:
    """The fields of ``CITATION.cff`` the maintainer has still to fill in: ``authors`` (while
    they are a placeholder such as "the hazardval authors") and ``repository-code`` (the URL)."""
    authors = citation.get("authors") or []
    missing = []
    if all("family-names" not in a and _clean(a.get("name", "")).lower() in PLACEHOLDER_AUTHORS for a in authors):
        missing.append("authors")  # also when there are none
    if not citation.get("repository-code"):
        missing.append("repository-code")
    return missing


def citation_status(citation: dict, file="CITATION.cff") -> str | None:
    """A plain sentence saying which fields are still unfilled and which file to edit, or None."""
    missing = unfilled(citation)
    if not missing:
        return None
    what = {"authors": "the authors (still the placeholder "
                       f"\"{_clean((citation.get('authors') or [{}])[0].get('name', ''))}\")",
            "repository-code": "the repository URL (no repository-code)"}
    return (f"Not filled in yet: {' and '.join(what[m] for m in missing)}. The maintainer fills them in one "
            f"place, the repository's {file} ({', '.join(missing)}); the cite page's BibTeX entries, .zenodo.json "
            f"and the archive of hazardval bundle follow from it.")


def zenodo_json(citation: dict) -> str:
    """The text of ``.zenodo.json`` (the deposit metadata) derived from ``CITATION.cff``.

    Parameters
    ----------
    citation : dict
        :func:`load_citation` output.

    Returns
    -------
    str
        Zenodo's fields as indented JSON ending in a newline: title, version, publication
        date, creators (the CFF authors), license, keywords, description, and the repository
        as a related identifier once ``repository-code`` is filled in.
    """
    creators = []
    for author in citation.get("authors") or []:
        if "family-names" in author:
            person = {"name": ", ".join(filter(None, [author["family-names"], author.get("given-names")]))}
            if author.get("affiliation"):
                person["affiliation"] = _clean(author["affiliation"])
            if author.get("orcid"):
                person["orcid"] = str(author["orcid"]).rstrip("/").rsplit("/", 1)[-1]
            creators.append(person)
        else:
            creators.append({"name": _clean(author["name"])})
    meta = {"upload_type": "software", "title": _clean(citation["title"]), "version": str(citation.get("version", "")),
            "publication_date": str(citation.get("date-released", "")), "creators": creators,
            "description": _clean(citation.get("abstract") or citation.get("message") or citation["title"]),
            "license": _clean(citation.get("license", "")), "access_right": "open",
            "keywords": [_clean(k) for k in citation.get("keywords") or []]}
    if citation.get("repository-code"):
        meta["related_identifiers"] = [{"identifier": _clean(citation["repository-code"]),
                                        "relation": "isSupplementTo", "scheme": "url"}]
    return json.dumps({k: v for k, v in meta.items() if v}, indent=2, ensure_ascii=False) + "\n"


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


def main(argv=None) -> int:
    """``python -m hazardval.book.citation [ROOT]``: rewrite ``ROOT/.zenodo.json`` from ``ROOT/CITATION.cff``."""
    from ..experiments.files import atomic_write

    root = Path((argv if argv is not None else sys.argv[1:] or ["."])[0])
    atomic_write(root / ".zenodo.json", zenodo_json(load_citation(root / "CITATION.cff")).encode())
    print(f"wrote {root / '.zenodo.json'} from {root / 'CITATION.cff'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
