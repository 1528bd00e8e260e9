"""Cached pages, the PDF's own switch and failed runs (issue 15 items 2, 4 and 6).

The notebooks are replaced by a stand-in that records each execution and writes what the
real notebook would (an executed page, a small dataset made by a real sweep), the HTML
build by one that writes an index page, the PDF by one that writes a file: what is under
test is which of them run, and what reaches ``book/``.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import nbformat
import pytest

from hazardval.book import provenance
from hazardval.book import reproduce as rp
from hazardval.cli import main
from hazardval.experiments import run_sweep
from hazardval.experiments.stages import stage

import sweep_helpers as H

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"


def _root(tmp_path):
    root = tmp_path / "repo"
    shutil.copytree(NOTEBOOKS, root / "notebooks")
    (root / "book").mkdir()
    (root / "book" / "intro.md").write_text("# intro\n")
    shutil.copy2(REPO / "_config.yml", root / "_config.yml")
    return root


class Fakes:
    """Stand-ins for papermill, ``jupyter-book build`` and the PDF, recording their calls."""

    def __init__(self, monkeypatch):
        self.executed, self.builds, self.pdfs = [], [], []
        self.fail = set()  # notebooks that fail (after writing their page and a torn first dataset)
        self.sources = []  # (_toc.yml, root page) of each build's source, as the build saw them
        monkeypatch.setattr(rp, "run_notebook", self.run_notebook)
        monkeypatch.setattr("hazardval.book.build.run_build", self.run_build)
        monkeypatch.setattr("hazardval.book.pdf.publish_pdf", self.publish_pdf)

    def run_notebook(self, name, parameters, *, notebooks_dir, book_dir, output, progress=True):
        self.executed.append(name)
        notebook = nbformat.read(str(Path(notebooks_dir) / f"{name}.ipynb"), as_version=4)
        notebook.metadata["papermill"] = {"parameters": dict(parameters), "exception": None}
        nbformat.write(notebook, str(output))
        if name in self.fail:
            torn = Path(book_dir) / "data" / rp.WRITES.get(name, ("torn.nc",))[0]
            torn.parent.mkdir(parents=True, exist_ok=True)
            torn.write_text("torn")
            raise rp.NotebookFailed(name, "StaleProfileError", "the shipped profile is not what this machine finds",
                                    output, cell=9, line="check_profile(found)")
        for file in rp.WRITES.get(name, ()):
            target = Path(book_dir) / "data" / file
            target.parent.mkdir(parents=True, exist_ok=True)
            if name in ("03_stage1", "04_stage2"):  # a real dataset: its identity follows the seeds
                sweep = stage(file[:-3], seeds=int(parameters.get("seeds") or 1), structures=["uniform"],
                              densities=[0.1], lethalities=[0.7], scenario=H.TINY)
                run_sweep(sweep, out=target, workers=1, progress=False)
            else:
                target.write_text(json.dumps(parameters, default=str))
        return output

    def run_build(self, root, *, source_dir, config, output_base, **options):
        self.builds.append(Path(source_dir))
        self.sources.append(tuple((Path(source_dir) / f).read_text() if (Path(source_dir) / f).is_file() else None
                                  for f in ("_toc.yml", "intro.md")))
        html = Path(output_base) / "_build" / "html"
        html.mkdir(parents=True, exist_ok=True)
        (html / "index.html").write_text(f"built {len(self.builds)}")

    def publish_pdf(self, root, html_dir, *, book_dir, output_dir, echo=print):
        self.pdfs.append(Path(book_dir))
        pdf = Path(html_dir) / "hazardval-supplement.pdf"
        pdf.write_text(f"pdf {len(self.pdfs)}")
        return {"pdf": pdf, "seconds": 0.0, "pages": 1}


def _reproduce(capsys, root, *args):
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--root", str(root), "--no-progress", *args])
    captured = capsys.readouterr()
    assert done.value.code == 0, captured.err
    return captured.out


def test_a_second_run_executes_nothing_and_builds_nothing(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    _reproduce(capsys, root)
    assert fakes.executed == list(rp.NOTEBOOKS) and len(fakes.builds) == 1 and len(fakes.pdfs) == 1
    pages = {name: (root / "book" / f"{name}.ipynb").read_bytes() for name in rp.NOTEBOOKS}
    html = (root / "book" / "_build" / "html" / "index.html").read_text()

    out = _reproduce(capsys, root)
    assert fakes.executed == list(rp.NOTEBOOKS), "a second run re-executed a notebook"
    assert len(fakes.builds) == 1 and len(fakes.pdfs) == 1
    assert "no notebook executed" in out and "book/_build/html is up to date" in out
    assert {name: (root / "book" / f"{name}.ipynb").read_bytes() for name in rp.NOTEBOOKS} == pages
    assert (root / "book" / "_build" / "html" / "index.html").read_text() == html
    assert sorted(p.name for p in root.iterdir()) == ["_config.yml", "book", "notebooks"]  # nothing left


def test_each_page_records_its_key_and_one_parameter_reruns_its_page_and_readers(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    _reproduce(capsys, root)
    keys = {name: provenance.recorded_key(root / "book" / f"{name}.ipynb") for name in rp.NOTEBOOKS}
    assert all(keys.values()) and len(set(keys.values())) == len(keys)
    fakes.executed.clear()
    _reproduce(capsys, root, "-p", "04_stage2:seeds=2")
    assert fakes.executed == ["04_stage2", "05_reproduction_report", "07_explorer", "08_your_objective"]  # the readers of stage2.nc
    assert len(fakes.builds) == 2 and len(fakes.pdfs) == 2  # a page the PDF holds changed
    # The workers are how a page runs, not what it shows: no rerun.
    fakes.executed.clear()
    _reproduce(capsys, root, "-p", "04_stage2:seeds=2", "-p", "04_stage2:workers=1")
    assert fakes.executed == []
    # Back to the default: Stage 2's key is its first one again, and it reruns with its reader.
    _reproduce(capsys, root)
    assert fakes.executed == ["04_stage2", "05_reproduction_report", "07_explorer", "08_your_objective"]
    assert provenance.recorded_key(root / "book" / "04_stage2.ipynb") == keys["04_stage2"]


def test_an_unchanged_rerun_of_a_writer_leaves_its_readers_alone(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    _reproduce(capsys, root)
    fakes.executed.clear()
    _reproduce(capsys, root, "--only", "03_stage1", "--force")
    # Stage 1 ran again and wrote the same numbers: the report's key did not change.
    assert fakes.executed == ["03_stage1"]


def test_a_source_or_code_change_changes_the_key(tmp_path, monkeypatch):
    root = _root(tmp_path)
    source = root / "notebooks" / "03_stage1.ipynb"
    values = {"seeds": None, "workers": None}
    key = provenance.page_key(source, values, {})
    assert provenance.page_key(source, {"seeds": None, "workers": 4}, {}) == key
    assert provenance.page_key(source, {"seeds": 3, "workers": None}, {}) != key
    assert provenance.page_key(source, values, {"data/stage1.nc": "abc"}) != key
    notebook = nbformat.read(str(source), as_version=4)
    notebook.cells[-1].source += "\n# changed"
    nbformat.write(notebook, str(source))
    assert provenance.page_key(source, values, {}) != key
    nbformat.write(nbformat.read(str(NOTEBOOKS / "03_stage1.ipynb"), as_version=4), str(source))
    assert provenance.page_key(source, values, {}) == key
    monkeypatch.setattr(provenance, "code_digest", lambda **options: "other code")
    assert provenance.page_key(source, values, {}) != key


def test_a_prose_edit_keeps_the_key_a_code_edit_changes_it(tmp_path):
    root = _root(tmp_path)
    source = root / "notebooks" / "03_stage1.ipynb"
    key = provenance.page_key(source, {}, {})
    notebook = nbformat.read(str(source), as_version=4)
    markdown = next(i for i, cell in enumerate(notebook.cells) if cell.cell_type == "markdown")
    notebook.cells[markdown].source += "\n\nA new sentence."
    nbformat.write(notebook, str(source))
    assert provenance.page_key(source, {}, {}) == key
    code = next(i for i, cell in enumerate(notebook.cells) if cell.cell_type == "code")
    notebook.cells[code].source += "\n"
    nbformat.write(notebook, str(source))
    assert provenance.page_key(source, {}, {}) != key


def test_the_build_only_modules_are_out_of_the_page_key_but_in_the_books(monkeypatch, tmp_path):
    package = REPO / "hazardval"
    for name in provenance.BUILD_ONLY:  # every listed file exists (a renamed one would be keyed again)
        assert (package / name).is_file(), name
    copy = tmp_path / "hazardval"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    monkeypatch.setattr(provenance, "__file__", str(copy / "book" / "provenance.py"))
    pages, book = provenance.code_digest(pages=True), provenance.code_digest()
    (copy / "book" / "pdf.py").write_text((copy / "book" / "pdf.py").read_text() + "\n# typesetting only\n")
    assert provenance.code_digest(pages=True) == pages and provenance.code_digest() != book
    (copy / "book" / "charts.py").write_text((copy / "book" / "charts.py").read_text() + "\n# a chart\n")
    assert provenance.code_digest(pages=True) != pages


def test_a_markdown_edit_is_published_without_executing_the_page(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    _reproduce(capsys, root)
    page = root / "book" / "03_stage1.ipynb"
    key = provenance.recorded_key(page)
    source = root / "notebooks" / "03_stage1.ipynb"
    notebook = nbformat.read(str(source), as_version=4)
    index = next(i for i, cell in enumerate(notebook.cells) if cell.cell_type == "markdown")
    notebook.cells[index].source += "\n\nA sentence added by hand."
    nbformat.write(notebook, str(source))
    fakes.executed.clear()
    out = _reproduce(capsys, root)
    assert fakes.executed == [] and "03_stage1: code up to date" in out and "prose refreshed" in out
    # the summary line counts what ran: nothing executed, one page's prose refreshed
    assert "(no notebook executed, the prose of 1 page(s) refreshed)" in out
    assert len(fakes.builds) == 2  # the page changed: the HTML is built again
    published = nbformat.read(str(page), as_version=4)
    assert "A sentence added by hand." in "".join(c.source for c in published.cells if c.cell_type == "markdown")
    assert provenance.recorded_key(page) == key
    out = _reproduce(capsys, root)  # and then it is up to date
    assert fakes.executed == [] and "prose refreshed" not in out and len(fakes.builds) == 2


def test_the_pdf_has_its_own_switch(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    pdf = root / "book" / "_build" / "html" / "hazardval-supplement.pdf"
    _reproduce(capsys, root, "--no-pdf")
    assert len(fakes.builds) == 1 and fakes.pdfs == [] and not pdf.exists()
    # Nothing changed, but the PDF is not the book's: it is typeset, the HTML is not rebuilt.
    _reproduce(capsys, root)
    assert len(fakes.builds) == 1 and len(fakes.pdfs) == 1 and pdf.read_text() == "pdf 1"
    _reproduce(capsys, root)
    assert len(fakes.pdfs) == 1
    _reproduce(capsys, root, "--pdf")
    assert len(fakes.builds) == 1 and len(fakes.pdfs) == 2 and pdf.read_text() == "pdf 2"
    # A page changed: HTML and PDF again, unless --no-pdf (then the last PDF is kept, with its own key).
    (root / "book" / "intro.md").write_text("# intro, changed\n")
    _reproduce(capsys, root, "--no-pdf")
    assert len(fakes.builds) == 2 and len(fakes.pdfs) == 2 and pdf.read_text() == "pdf 2"
    with pytest.raises(SystemExit) as done:
        main(["build", "--root", str(root)])
    assert done.value.code == 0
    assert len(fakes.builds) == 2 and len(fakes.pdfs) == 3 and pdf.read_text() == "pdf 3"


def test_build_refuses_a_failed_page_in_one_line_and_keeps_the_last_good_book(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    _reproduce(capsys, root)
    index = (root / "book" / "_build" / "html" / "index.html").read_text()
    # What a misspelt plain-papermill run (-p seed 20) writes: papermill's record and an error.
    page = root / "book" / "03_stage1.ipynb"
    notebook = nbformat.read(str(page), as_version=4)
    notebook.metadata["papermill"]["exception"] = True
    check = next(i for i, c in enumerate(notebook.cells) if "from_names(globals())" in c.source)
    notebook.cells[check].outputs = [nbformat.v4.new_output(
        "error", ename="InputError", evalue="notebook 03_stage1 has no parameter 'seed'; allowed: seeds, ...",
        traceback=[])]
    nbformat.write(notebook, str(page))
    with pytest.raises(SystemExit) as done:
        main(["build", "--root", str(root)])
    err = capsys.readouterr().err
    assert done.value.code == 2
    H.one_line_error_text(err, "03_stage1.ipynb is a failed run", f"cell {check}", "has no parameter 'seed'",
                          "hazardval reproduce --only 03_stage1")
    assert (root / "book" / "_build" / "html" / "index.html").read_text() == index
    assert len(fakes.builds) == 1
    # reproduce does not take the failed page for a cached one: it runs the notebook again.
    fakes.executed.clear()
    _reproduce(capsys, root, "--only", "03_stage1")
    assert fakes.executed == ["03_stage1"] and provenance.page_failure(page) is None


def test_a_failed_run_leaves_no_empty_checkpoint_behind(tmp_path):
    root = _root(tmp_path)
    staging = rp.Staging(root).prepare()
    (staging.copy / "data" / "stage1.nc.partial").mkdir(parents=True)
    (staging.copy / "data" / "stage1.nc.partial" / "manifest.json").write_text("{}")
    staging.salvage_checkpoints()
    staging.close()
    assert not (root / "book" / "data" / "stage1.nc.partial").exists()


# --------------------------------------------------------------------------- a failed page, --skip, --no-pdf
# (issue 20 items 3 and 6)
def _fail(capsys, root, *args, command="reproduce"):
    with pytest.raises(SystemExit) as done:
        main([command, "--root", str(root), *(["--no-progress"] if command == "reproduce" else []), *args])
    captured = capsys.readouterr()
    assert done.value.code == 2, captured
    return captured.out, captured.err


def _book_root(tmp_path):
    """A root whose book has the repository's own table of contents and intro page (their links included)."""
    root = _root(tmp_path)
    for name in ("_toc.yml", "intro.md"):
        shutil.copy2(REPO / "book" / name, root / "book" / name)
    return root


def _chapters(toc_text):
    import yaml

    toc = yaml.safe_load(toc_text)
    return [chapter["file"] for part in toc["parts"] for chapter in part["chapters"]]


def test_a_failed_page_keeps_the_good_ones_and_the_next_run_executes_only_it(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    book = root / "book"
    fakes.fail = {"06_calibration"}
    out, err = _fail(capsys, root)
    # The explorer reads only Stage 1 and 2: it still ran, after the calibration failed.
    assert fakes.executed == list(rp.NOTEBOOKS) and fakes.builds == [] and fakes.pdfs == []
    H.one_line_error_text(err, "notebook 06_calibration failed in cell 9", "StaleProfileError",
                          "06_calibration.failed.ipynb",
                          "rerun it after the fix: hazardval reproduce --only 06_calibration",
                          "or build the book without it: hazardval reproduce --skip 06_calibration")
    assert "not building the book: 06_calibration failed" in out
    good = [name for name in rp.NOTEBOOKS if name != "06_calibration"]
    assert all(provenance.recorded_key(book / f"{name}.ipynb") for name in good)
    assert not (book / "06_calibration.ipynb").exists() and (book / "06_calibration.failed.ipynb").is_file()
    assert (book / "data" / "stage1.nc").is_file() and (book / "data" / "case_study.nc").is_file()
    assert not (book / "data" / "calibration.nc").exists()  # what the failed run began to write is not published
    assert not (book / "_build").exists()
    assert sorted(p.name for p in root.iterdir()) == ["_config.yml", "book", "notebooks"]
    # After the fix, the plain command executes the failed page only, then builds the book.
    fakes.fail, fakes.executed = set(), []
    _reproduce(capsys, root)
    assert fakes.executed == ["06_calibration"] and len(fakes.builds) == 1
    assert not (book / "06_calibration.failed.ipynb").exists()


def test_the_readers_of_a_failed_page_are_not_run_and_run_after_the_fix(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    fakes.fail = {"04_stage2"}
    out, err = _fail(capsys, root)
    assert fakes.executed == ["01_theory", "02_case_study", "03_stage1", "04_stage2", "06_calibration"]
    assert ("not running 05_reproduction_report: it reads data/stage2.nc, which 04_stage2 would have written "
            "(04_stage2 failed)") in out
    assert "not running 07_explorer: it reads data/stage2.nc" in out
    assert "not running 08_your_objective: it reads data/stage2.nc" in out
    H.one_line_error_text(err, "notebook 04_stage2 failed", "hazardval reproduce --only 04_stage2",
                          "hazardval reproduce --skip 04_stage2")
    assert (root / "book" / "data" / "stage1.nc").is_file() and not (root / "book" / "data" / "stage2.nc").exists()
    fakes.fail, fakes.executed = set(), []
    _reproduce(capsys, root)
    assert fakes.executed == ["04_stage2", "05_reproduction_report", "07_explorer", "08_your_objective"]


def test_two_failed_pages_are_named_in_the_one_line_and_in_its_remedy(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    fakes.fail = {"02_case_study", "06_calibration"}
    _, err = _fail(capsys, root)
    assert fakes.executed == list(rp.NOTEBOOKS)
    H.one_line_error_text(err, "notebook 02_case_study failed in cell 9", "06_calibration failed too",
                          "06_calibration.failed.ipynb",
                          "rerun them after the fix: hazardval reproduce --only 02_case_study --only 06_calibration",
                          "or build the book without them: hazardval reproduce --skip 02_case_study --skip "
                          "06_calibration")
    fakes.fail, fakes.executed = set(), []
    _reproduce(capsys, root)
    assert fakes.executed == ["02_case_study", "06_calibration"]


def test_skip_leaves_a_page_out_of_the_run_and_the_book_names_it(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _book_root(tmp_path)
    toc, intro = ((root / "book" / name).read_text() for name in ("_toc.yml", "intro.md"))
    out = _reproduce(capsys, root, "--skip", "06_calibration")
    assert fakes.executed == [n for n in rp.NOTEBOOKS if n != "06_calibration"] and len(fakes.builds) == 1
    built_toc, built_intro = fakes.sources[0]
    assert "06_calibration" not in _chapters(built_toc) and "07_explorer" in _chapters(built_toc)
    assert "This build leaves out 06_calibration" in built_intro
    assert "left out with --skip 06_calibration" in built_intro
    assert "(06_calibration.ipynb)" not in built_intro and "Calibration (left out of this build)" in built_intro
    assert "[Explorer](07_explorer.ipynb)" in built_intro
    # The repository's own files are untouched, and nothing is left beside them.
    assert (root / "book" / "_toc.yml").read_text() == toc and (root / "book" / "intro.md").read_text() == intro
    assert sorted(p.name for p in root.iterdir()) == ["_config.yml", "book", "notebooks"]
    assert "building the book without 06_calibration" in out
    # The whole book again: only the skipped page runs, and the book is rebuilt with it.
    fakes.executed.clear()
    _reproduce(capsys, root)
    assert fakes.executed == ["06_calibration"] and len(fakes.builds) == 2
    assert "06_calibration" in _chapters(fakes.sources[1][0])


def test_skip_takes_along_the_readers_whose_data_is_missing_only(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _book_root(tmp_path)
    out = _reproduce(capsys, root, "--skip", "03_stage1")
    assert fakes.executed == ["01_theory", "02_case_study", "04_stage2", "06_calibration"]
    assert "leaving out 05_reproduction_report too: it reads data/stage1.nc, which 03_stage1 writes" in out
    assert "leaving out 07_explorer too" in out and "leaving out 08_your_objective too" in out
    chapters = _chapters(fakes.sources[0][0])
    assert not {"03_stage1", "05_reproduction_report", "07_explorer", "08_your_objective"} & set(chapters)
    for name in ("03_stage1", "05_reproduction_report", "07_explorer", "08_your_objective"):
        assert f"This build leaves out {name}" in fakes.sources[0][1]
    # With Stage 1's data in book/, its readers run (and are built) though Stage 1 itself is left out.
    _reproduce(capsys, root)
    fakes.executed.clear()
    _reproduce(capsys, root, "--skip", "03_stage1", "-p", "04_stage2:seeds=2")
    assert fakes.executed == ["04_stage2", "05_reproduction_report", "07_explorer", "08_your_objective"]
    chapters = _chapters(fakes.sources[-1][0])
    assert "03_stage1" not in chapters and "05_reproduction_report" in chapters and "07_explorer" in chapters
    assert "08_your_objective" in chapters


def test_a_bad_skip_is_one_line_before_any_work(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    _, err = _fail(capsys, root, "--skip", "06_calib")
    H.one_line_error_text(err, "--skip names an unknown page '06_calib'", "allowed: 01_theory", "07_explorer")
    _, err = _fail(capsys, root, "--skip", "nope", command="build")
    H.one_line_error_text(err, "--skip names an unknown page 'nope'", "allowed:")
    _, err = _fail(capsys, root, "--skip", "03_stage1", "--only", "03_stage1")
    H.one_line_error_text(err, "--skip and --only both name 03_stage1")
    _, err = _fail(capsys, root, "--skip", "03_stage1", "-p", "03_stage1:seeds=2")
    H.one_line_error_text(err, "-p sets parameters of 03_stage1, which --skip leaves out")
    assert fakes.executed == [] and sorted(p.name for p in (root / "book").iterdir()) == ["intro.md"]


def test_build_suggests_skip_for_a_failed_or_missing_page_and_builds_without_it(tmp_path, capsys, monkeypatch):
    fakes = Fakes(monkeypatch)
    root = _book_root(tmp_path)
    fakes.fail = {"06_calibration"}
    _fail(capsys, root)
    _, err = _fail(capsys, root, command="build")
    H.one_line_error_text(err, "06_calibration.ipynb is missing", "its last run failed",
                          "06_calibration.failed.ipynb", "hazardval build --skip 06_calibration")
    with pytest.raises(SystemExit) as done:
        main(["build", "--root", str(root), "--skip", "06_calibration"])
    assert done.value.code == 0 and len(fakes.builds) == 1
    assert "06_calibration" not in _chapters(fakes.sources[0][0])
    assert "This build leaves out 06_calibration" in fakes.sources[0][1]
    # A page that is a failed run (plain papermill) says so too.
    page = root / "book" / "07_explorer.ipynb"
    notebook = nbformat.read(str(page), as_version=4)
    notebook.metadata["papermill"]["exception"] = True
    nbformat.write(notebook, str(page))
    _, err = _fail(capsys, root, "--skip", "06_calibration", command="build")
    H.one_line_error_text(err, "07_explorer.ipynb is a failed run", "hazardval build --skip 07_explorer")
    assert sorted(p.name for p in root.iterdir()) == ["_config.yml", "book", "notebooks"]


def test_no_pdf_keeps_the_pdf_of_the_last_build_and_its_link(tmp_path, capsys, monkeypatch):
    from hazardval.book.build import RECORD, build_record

    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    pdf = root / "book" / "_build" / "html" / "hazardval-supplement.pdf"
    _reproduce(capsys, root)
    pdf.write_bytes(b"%PDF-1.7 the typeset supplement\x00\xff")
    typeset_for = build_record(root / "book" / "_build")["pdf"]
    for command in (["build", "--force", "--no-pdf"], ["reproduce", "--no-progress", "--no-pdf"]):
        (root / "book" / "intro.md").write_text(f"# intro, changed for {command[0]}\n")
        builds = len(fakes.builds)
        with pytest.raises(SystemExit) as done:
            main([*command, "--root", str(root)])
        out = capsys.readouterr().out
        assert done.value.code == 0 and len(fakes.builds) == builds + 1 and len(fakes.pdfs) == 1
        assert pdf.read_bytes() == b"%PDF-1.7 the typeset supplement\x00\xff", command
        assert "kept the PDF supplement of the last build" in out
        record = json.loads((root / "book" / "_build" / RECORD).read_text())
        assert record["pdf"] == typeset_for != record["html"]  # the PDF's own key: stale now
    # The next run that may typeset sees it stale and typesets it, without rebuilding the HTML.
    _reproduce(capsys, root)
    assert len(fakes.pdfs) == 2 and pdf.read_text() == "pdf 2" and len(fakes.builds) == 3
    # No PDF before: none after.
    pdf.unlink()
    (root / "book" / "intro.md").write_text("# intro, once more\n")
    _reproduce(capsys, root, "--no-pdf")
    assert not pdf.exists() and build_record(root / "book" / "_build")["pdf"] is None


def test_an_edit_of_the_objective_file_reruns_its_page_under_the_same_path(tmp_path, capsys, monkeypatch):
    from hazardval.model import objective_files

    fakes = Fakes(monkeypatch)
    root = _root(tmp_path)
    mine = tmp_path / "mine.py"
    source = ("import hazardval\nfrom hazardval.model.objectives import nonnegative\n\n"
              "@hazardval.register('mine_penalty', information='shannon', parameters={'eta': nonnegative})\n"
              "def mine_penalty(information, failure_risk, params):\n"
              "    return information - params[0] * failure_risk POWER\n")
    mine.write_text(source.replace(" POWER", ""))
    chosen = ["-p", f"08_your_objective:objective_file={mine}", "-p", '08_your_objective:objectives=["mine_penalty(eta=3)"]']
    with objective_files.registry_kept():
        _reproduce(capsys, root)
        fakes.executed.clear()
        _reproduce(capsys, root, *chosen)
        assert fakes.executed == ["08_your_objective"]
        _reproduce(capsys, root, *chosen)
        assert fakes.executed == ["08_your_objective"]  # the same file, unchanged: up to date
        mine.write_text(source.replace(" POWER", " ** 3"))  # a new score under the same path
        _reproduce(capsys, root, *chosen)
        assert fakes.executed == ["08_your_objective"] * 2
