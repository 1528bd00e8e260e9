"""``hazardval bundle``: the supplement archive, its manifest, and ``--check`` of a good, tampered or bad archive.

Every test builds a small fake built book in tmp_path (a few files), so none runs a notebook.
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import zipfile
from pathlib import Path

import nbformat
import pytest

from hazardval import __version__, cli
from hazardval.book import bundle
from hazardval.book.reproduce import NOTEBOOKS
from hazardval.errors import InputError, OutputError

REPO = Path(__file__).resolve().parents[1]


def invoke(capsys, *args):
    """Run ``hazardval ARGS`` in this process: ``(status, stdout, stderr)``."""
    with pytest.raises(SystemExit) as done:
        cli.main(list(args))
    out = capsys.readouterr()
    return done.value.code, out.out, out.err


@pytest.fixture
def root(tmp_path):
    """A repository with a built book: HTML, PDF, every page (a successful run), two datasets."""
    root = tmp_path / "repo"
    html = root / "book" / "_build" / "html"
    (html / "_static").mkdir(parents=True)
    (html / "index.html").write_text("<html><body>hazardval</body></html>\n")
    (html / "_static" / "hazardval.css").write_text("body { margin: 0 }\n")
    (html / "hazardval-supplement.pdf").write_bytes(b"%PDF-1.7\n" + bytes(range(256)) * 4)
    (root / "book" / "data").mkdir()
    (root / "book" / "data" / "stage1.nc").write_bytes(b"\x89HDF\r\n" + b"\0" * 2000)
    (root / "book" / "data" / "stage2.nc").write_bytes(b"\x89HDF\r\n" + b"\1" * 2000)
    for name in NOTEBOOKS:
        page = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1 + 1", execution_count=1)])
        nbformat.write(page, str(root / "book" / f"{name}.ipynb"))
    for name in bundle.ROOT_FILES:
        shutil.copy(REPO / name, root / name)
    return root


def leftovers(folder):
    """Hidden files in ``folder`` but the bundled .zenodo.json: temporaries a writer left."""
    return [p for p in folder.iterdir() if p.name.startswith(".") and p.name != ".zenodo.json"]


def written(root, tmp_path):
    return bundle.write_bundle(root, tmp_path / "out.zip")["out"]


def rezip(source, target, change):
    """Copy the archive ``source`` to ``target``; ``change(name, data)`` gives each member's bytes (None: drop it)."""
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w") as new:
        for info in old.infolist():
            data = change(info.filename, old.read(info))
            if data is not None:
                new.writestr(info, data)


def test_the_archive_holds_every_part_in_one_folder_and_checks(root, tmp_path):
    out = written(root, tmp_path)
    top = bundle.default_name(__version__).removesuffix(".zip")
    with zipfile.ZipFile(out) as archive:
        names = archive.namelist()
        readme = archive.read(f"{top}/README.md").decode()
    assert all(name.startswith(top + "/") for name in names)
    inside = {name.removeprefix(top + "/") for name in names}
    assert {"README.md", "MANIFEST.sha256", "html/index.html", "html/_static/hazardval.css",
            "html/hazardval-supplement.pdf", "hazardval-supplement.pdf", "data/stage1.nc", "data/stage2.nc",
            "requirements.lock", "CITATION.cff", "LICENSE", ".zenodo.json"} <= inside
    assert {f"notebooks/{name}.ipynb" for name in NOTEBOOKS} <= inside
    for part in ("What is inside", "How to check it", "sha256sum -c MANIFEST.sha256", "How to cite", "@misc",
                 "Versions", f"hazardval {__version__}"):
        assert part in readme
    assert bundle.check_bundle(out) == {"files": len(inside) - 1, "top": top}


def test_the_manifest_is_sha256sum_format_of_every_other_file(root, tmp_path):
    out = written(root, tmp_path)
    with zipfile.ZipFile(out) as archive:
        archive.extractall(tmp_path / "unpacked")
    folder = tmp_path / "unpacked" / bundle.default_name(__version__).removesuffix(".zip")
    lines = (folder / "MANIFEST.sha256").read_text().splitlines()
    files = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())
    assert sorted(line.split("  ", 1)[1] for line in lines) == [f for f in files if f != "MANIFEST.sha256"]
    for line in lines:
        digest, name = line.split("  ", 1)
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest
    if shutil.which("sha256sum"):
        done = subprocess.run(["sha256sum", "--quiet", "-c", "MANIFEST.sha256"], cwd=folder, capture_output=True,
                              text=True)
        assert done.returncode == 0, done.stdout + done.stderr


def test_a_tampered_member_is_named(root, tmp_path):
    out = written(root, tmp_path)
    tampered = tmp_path / "tampered.zip"

    def flip(name, data):
        if name.endswith("data/stage2.nc"):
            return data[:10] + bytes([data[10] ^ 1]) + data[11:]
        return data

    rezip(out, tampered, flip)
    with pytest.raises(InputError, match=r"tampered.zip: data/stage2.nc does not match its SHA-256"):
        bundle.check_bundle(tampered)


def test_a_byte_flipped_in_the_zip_file_itself_is_named(root, tmp_path):
    out = written(root, tmp_path)
    with zipfile.ZipFile(out) as archive:
        info = next(i for i in archive.infolist() if i.filename.endswith("LICENSE"))
    data = bytearray(out.read_bytes())
    at = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra) + 5  # inside the member's data
    data[at] ^= 0xFF
    out.write_bytes(bytes(data))
    with pytest.raises(InputError, match=r"LICENSE (cannot be read|does not match)"):
        bundle.check_bundle(out)


def test_a_file_the_manifest_lists_but_the_archive_lacks_is_named(root, tmp_path):
    out = written(root, tmp_path)
    short = tmp_path / "short.zip"
    rezip(out, short, lambda name, data: None if name.endswith("html/index.html") else data)
    with pytest.raises(InputError, match=r"html/index.html is listed in MANIFEST.sha256 but missing"):
        bundle.check_bundle(short)


def test_a_file_the_manifest_does_not_list_is_named(root, tmp_path):
    out = written(root, tmp_path)
    with zipfile.ZipFile(out, "a") as archive:
        archive.writestr(f"{bundle.default_name(__version__).removesuffix('.zip')}/extra.txt", "planted\n")
    with pytest.raises(InputError, match=r"extra.txt is in the archive but not in MANIFEST.sha256"):
        bundle.check_bundle(out)


def test_the_cli_round_trip_and_the_default_name(root, capsys, monkeypatch):
    status, out, err = invoke(capsys, "bundle", "--root", str(root))
    assert status == 0, err
    made = root / bundle.default_name(__version__)
    assert made.is_file() and f"wrote {made}" in out
    assert not leftovers(root)
    status, out, err = invoke(capsys, "bundle", "--check", str(made))
    assert status == 0 and "match" in out, err


@pytest.mark.parametrize("make, message", [
    (lambda p: None, "does not exist"),
    (lambda p: p.write_text("not a zip\n"), "is not one"),
    (lambda p: p.mkdir(), "is a directory"),  # click's check of --check
])
def test_a_missing_or_non_zip_archive_is_one_line_and_exit_2(tmp_path, capsys, make, message):
    path = tmp_path / "archive.zip"
    make(path)
    status, out, err = invoke(capsys, "bundle", "--check", str(path))
    assert status == 2 and out == ""
    assert err.startswith("hazardval: error: ") and message in err and str(path) in err
    assert len(err.strip().splitlines()) == 1


def test_a_tampered_archive_is_one_line_naming_the_file_via_the_cli(root, tmp_path, capsys):
    out = written(root, tmp_path)
    tampered = tmp_path / "tampered.zip"
    rezip(out, tampered, lambda name, data: data + b"\n" if name.endswith("CITATION.cff") else data)
    status, _, err = invoke(capsys, "bundle", "--check", str(tampered))
    assert status == 2 and len(err.strip().splitlines()) == 1 and "CITATION.cff does not match" in err


@pytest.mark.parametrize("spoil, message", [
    (lambda root: (root / "book" / "_build" / "html" / "index.html").unlink(), "the book must be built"),
    (lambda root: (root / "book" / "_build" / "html" / "hazardval-supplement.pdf").unlink(), "the PDF must be built"),
    (lambda root: (root / "book" / f"{NOTEBOOKS[2]}.ipynb").unlink(), f"{NOTEBOOKS[2]}.ipynb is missing"),
    (lambda root: (root / "LICENSE").unlink(), "LICENSE must be in the repository"),
])
def test_an_unbuilt_or_incomplete_book_is_refused_before_any_work(root, capsys, spoil, message):
    spoil(root)
    status, out, err = invoke(capsys, "bundle", "--root", str(root))
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not list(root.glob("*.zip")) and not leftovers(root)


def test_a_failed_page_is_refused(root, tmp_path):
    page = root / "book" / f"{NOTEBOOKS[0]}.ipynb"
    notebook = nbformat.read(str(page), as_version=4)
    notebook.cells[0].outputs = [nbformat.v4.new_output("error", ename="ValueError", evalue="boom", traceback=[])]
    nbformat.write(notebook, str(page))
    with pytest.raises(InputError, match=f"{NOTEBOOKS[0]}.ipynb is a failed run"):
        bundle.write_bundle(root, tmp_path / "out.zip")
    assert not (tmp_path / "out.zip").exists()


def test_an_archive_over_100_mib_is_refused_before_it_is_written(root, tmp_path, monkeypatch):
    monkeypatch.setattr(bundle, "MAX_BYTES", 4096)
    with pytest.raises(InputError, match=r"at most 0 MiB; these files make .* MiB \(largest: "):
        bundle.write_bundle(root, tmp_path / "out.zip")
    assert not list(tmp_path.glob("*.zip")) and not list(tmp_path.glob(".*"))


def test_the_output_must_be_a_regular_file_or_a_new_path(root, tmp_path):
    (tmp_path / "folder.zip").mkdir()
    with pytest.raises(OutputError, match="must be a regular file or a new path"):
        bundle.write_bundle(root, tmp_path / "folder.zip")
    (tmp_path / "link.zip").symlink_to(tmp_path / "elsewhere.zip")
    with pytest.raises(OutputError, match="is a symbolic link"):
        bundle.write_bundle(root, tmp_path / "link.zip")
    assert not (tmp_path / "elsewhere.zip").exists()
