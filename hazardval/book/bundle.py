"""The supplement as one zip archive (``hazardval bundle``) and its check (``hazardval bundle --check``).

:func:`write_bundle` puts the built HTML book, its PDF, the datasets, the executed notebooks,
the lock file, ``CITATION.cff``, ``LICENSE``, ``.zenodo.json``, a README of the archive and a
SHA-256 manifest of every file (``MANIFEST.sha256``, in ``sha256sum`` format) into one folder
of one zip file. :func:`check_bundle` verifies an archive against its manifest.
"""

from __future__ import annotations

import hashlib
import os
import platform
import zipfile
import zlib
from pathlib import Path

from ..errors import InputError

#: The largest archive, unpacked.
MAX_BYTES = 100 * 1024 ** 2
MANIFEST = "MANIFEST.sha256"
#: The repository's files the archive carries as they are.
ROOT_FILES = ("requirements.lock", "CITATION.cff", "LICENSE", ".zenodo.json")


def _clean(text):
    return " ".join(str(text).split())


def default_name(version) -> str:
    """The archive's default file name (and its top folder): ``hazardval-supplement-<version>.zip``."""
    return f"hazardval-supplement-{version}.zip"


def check_book(root) -> None:
    """Refuse, in one line, a book that is not built or has a missing or failed page.

    Raises
    ------
    hazardval.errors.InputError
    """
    from .pdf import PDF_NAME
    from .provenance import page_failure
    from .reproduce import NOTEBOOKS

    book = Path(root) / "book"
    html = book / "_build" / "html"
    if not (html / "index.html").is_file():
        raise InputError(f"the book must be built before it is bundled; {html / 'index.html'} is missing; "
                         "run hazardval reproduce (or hazardval build)")
    if not (html / f"{PDF_NAME}.pdf").is_file():
        raise InputError(f"the PDF must be built before it is bundled; {html / (PDF_NAME + '.pdf')} is missing; "
                         "run hazardval build --pdf")
    for name in NOTEBOOKS:
        page = book / f"{name}.ipynb"
        if not page.is_file():
            raise InputError(f"every page must be there to bundle the book; {page} is missing; "
                             f"run hazardval reproduce --only {name}")
        failure = page_failure(page)
        if failure:
            raise InputError(f"{page} is a failed run ({failure}); rerun it: hazardval reproduce --only {name}")
    for name in ROOT_FILES:
        if not (Path(root) / name).is_file():
            raise InputError(f"{name} must be in the repository to be bundled; {Path(root) / name} is missing")


def _tree(folder, prefix):
    """``(name in the archive, path)`` of every file under ``folder``; anything but a regular file is refused."""
    out = []
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames.sort()
        for name in sorted(filenames):
            path = Path(dirpath) / name
            if not path.is_file():  # a FIFO, a socket, a dangling link: never read through it
                raise InputError(f"only regular files can be bundled; {path} is not one")
            out.append((f"{prefix}/{path.relative_to(folder).as_posix()}", path))
    return out


def collect(root) -> list:
    """What the archive holds: ``[(name in the archive, path)]``, the README and the manifest aside.

    The HTML book as ``html/`` (the PDF inside it, where the book links to it, and again at the
    top), the datasets as ``data/``, the executed notebooks as ``notebooks/`` and the
    repository's :data:`ROOT_FILES`.
    """
    from .pdf import PDF_NAME

    book = Path(root) / "book"
    files = _tree(book / "_build" / "html", "html")
    files.append((f"{PDF_NAME}.pdf", book / "_build" / "html" / f"{PDF_NAME}.pdf"))
    if (book / "data").is_dir():
        files += _tree(book / "data", "data")
    files += [(f"notebooks/{page.name}", page) for page in sorted(book.glob("[0-9][0-9]_*.ipynb"))
              if not page.name.endswith(".failed.ipynb")]
    files += [(name, Path(root) / name) for name in ROOT_FILES]
    return files


def check_size(files, extra=0) -> int:
    """The unpacked size of ``files`` plus ``extra`` bytes; more than :data:`MAX_BYTES` is refused in one line."""
    total = extra + sum(path.stat().st_size for _, path in files)
    if total > MAX_BYTES:
        raise InputError(f"the archive must unpack to at most {MAX_BYTES // 1024 ** 2} MiB; these files make "
                         f"{total / 1024 ** 2:.1f} MiB (largest: {max(files, key=lambda f: f[1].stat().st_size)[0]})")
    return total


def archive_readme(version, files) -> str:
    """The README of the archive: what is inside, how to check it, how to cite it, the versions."""
    from .citation import bibtex_entries, citation_status, load_citation

    citation = load_citation(dict(files)["CITATION.cff"])
    status, entries = citation_status(citation), bibtex_entries(citation)
    data = sorted(name for name, _ in files if name.startswith("data/"))
    pages = sorted(name for name, _ in files if name.startswith("notebooks/"))
    lines = [
        f"# hazardval {version}: the supplement",
        "",
        _clean(citation["title"]),
        "",
        "## What is inside",
        "",
        "- `html/`: the companion book; open `html/index.html` in a browser (it works offline).",
        f"- `{next(n for n, _ in files if n.endswith('.pdf') and '/' not in n)}`: the PDF supplement.",
        f"- `data/`: the datasets ({len(data)} files; netCDF, each with a content checksum).",
        f"- `notebooks/`: the executed notebooks the book is built from ({len(pages)}).",
        "- `requirements.lock`: the exact versions of the environment (Python 3.11, Linux x86_64);",
        "  `pip install -r requirements.lock` then `pip install --no-deps -e .` in the source recreates it.",
        "- `CITATION.cff`, `.zenodo.json`, `LICENSE` (MIT).",
        f"- `{MANIFEST}`: the SHA-256 of every other file.",
        "",
        "## How to check it",
        "",
        f"In this folder: `sha256sum -c {MANIFEST}`; or, with hazardval installed, "
        "`hazardval bundle --check` on the zip file.",
        "",
        "## How to cite",
        "",
        "Cite the paper (the preferred citation of `CITATION.cff`) and this companion (classic BibTeX; the",
        "book's \"How to cite\" page also gives a biblatex entry):",
        "",
        "```bibtex",
        entries["paper"],
        "",
        entries["classic"],
        "```",
        "",
        *([status, ""] if status else []),
        "## Versions",
        "",
        f"- hazardval {version}",
        f"- bundled with Python {platform.python_version()} on {platform.system()} {platform.machine()}",
        "- every package of the environment: `requirements.lock`; every dataset records its own",
        "  versions and commit (its attributes).",
        "",
    ]
    return "\n".join(lines)


def manifest_text(digests) -> str:
    """``sha256sum``'s format: ``<hex>  <name>`` per file, sorted by name."""
    return "".join(f"{digest}  {name}\n" for name, digest in sorted(digests.items()))


def write_bundle(root=".", out=None, *, version=None) -> dict:
    """Write the supplement archive (the Python form of ``hazardval bundle``).

    Parameters
    ----------
    root : path-like
        The repository root (``book/`` with the built book in it).
    out : path-like, optional
        The zip file (default: :func:`default_name` in ``root``); a regular file or a new path.
    version : str, optional
        The version named in the archive (default: ``hazardval.__version__``).

    Returns
    -------
    dict
        ``out``, ``files`` (the number of files, the manifest included) and ``bytes`` (unpacked).

    Raises
    ------
    hazardval.errors.InputError
        Before any work: the book is not built, a page is missing or failed, or the archive
        would unpack to more than :data:`MAX_BYTES`.
    hazardval.errors.OutputError
        ``out`` cannot be written, or is not a regular file or a new path.
    """
    from .. import __version__
    from ..experiments.files import atomic_write, check_writable

    root = Path(root)
    version = version or __version__
    out = check_writable(Path(out) if out is not None else root / default_name(version), "--out")
    check_book(root)
    files = collect(root)
    readme = archive_readme(version, files).encode()
    total = check_size(files, extra=len(readme) + 100 * (len(files) + 2))  # the manifest: ~100 bytes a line
    top = default_name(version).removesuffix(".zip")

    def write(temporary):
        with zipfile.ZipFile(temporary, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            archive.writestr(f"{top}/README.md", readme)
            digests = {"README.md": hashlib.sha256(readme).hexdigest()}
            for name, path in files:  # read once: the manifest is of the bytes archived (at most MAX_BYTES)
                data = path.read_bytes()
                archive.writestr(zipfile.ZipInfo.from_file(path, f"{top}/{name}"), data, zipfile.ZIP_DEFLATED)
                digests[name] = hashlib.sha256(data).hexdigest()
            archive.writestr(f"{top}/{MANIFEST}", manifest_text(digests))

    atomic_write(out, write)
    return {"out": out, "files": len(files) + 2, "bytes": total}


def _open_archive(path):
    """The zip file at ``path``; a missing, unreadable or non-zip file is refused in one line."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"archive must be an existing zip file; {path} "
                         f"{'is not a regular file' if path.exists() else 'does not exist'}")
    try:
        return zipfile.ZipFile(path)
    except zipfile.BadZipFile:
        raise InputError(f"archive must be a zip file; {path} is not one") from None
    except OSError as error:
        raise InputError(f"archive must be readable; cannot read {path} ({error.strerror or error})") from None


def read_manifest(archive, path) -> tuple:
    """``(top folder, {name: sha256})`` from the archive's :data:`MANIFEST`; refused in one line if it has none."""
    manifests = [n for n in archive.namelist() if n.count("/") == 1 and n.endswith("/" + MANIFEST)]
    if len(manifests) != 1:
        raise InputError(f"archive must hold one {MANIFEST} in its top folder; {path} has {len(manifests)}")
    top = manifests[0].rsplit("/", 1)[0]
    digests = {}
    for number, line in enumerate(archive.read(manifests[0]).decode("utf-8", "replace").splitlines(), 1):
        digest, sep, name = line.partition("  ")
        if not sep or len(digest) != 64 or not name:
            raise InputError(f"{path}: {MANIFEST} line {number} is not '<sha256>  <file>': {line[:80]!r}")
        digests[name] = digest.lower()
    return top, digests


def check_bundle(path) -> dict:
    """Verify an archive against its manifest (the Python form of ``hazardval bundle --check``).

    Parameters
    ----------
    path : path-like
        The zip file.

    Returns
    -------
    dict
        ``files`` (how many were verified) and ``top`` (the archive's folder).

    Raises
    ------
    hazardval.errors.InputError
        In one line naming the file: the archive is missing, unreadable or no zip file, has
        no manifest, a member differs from its SHA-256 (tampered or damaged), a file the
        manifest lists is not in the archive, or a file in the archive is not in the manifest.
    """
    with _open_archive(path) as archive:
        top, digests = read_manifest(archive, path)
        members = {n.removeprefix(top + "/") for n in archive.namelist() if not n.endswith("/")}
        members.discard(MANIFEST)
        missing, extra = sorted(set(digests) - members), sorted(members - set(digests))
        if missing:
            raise InputError(f"{path}: {missing[0]} is listed in {MANIFEST} but missing from the archive")
        if extra:
            raise InputError(f"{path}: {extra[0]} is in the archive but not in {MANIFEST}")
        for name in sorted(digests):
            try:
                with archive.open(f"{top}/{name}") as member:
                    digest = hashlib.file_digest(member, "sha256").hexdigest()
            except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as error:
                raise InputError(f"{path}: {top}/{name} cannot be read from the archive (damaged: {error})") from None
            if digest != digests[name]:
                raise InputError(f"{path}: {name} does not match its SHA-256 in {MANIFEST} (tampered or damaged)")
    return {"files": len(digests), "top": top}
