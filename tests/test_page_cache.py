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
        monkeypatch.setattr(rp, "run_notebook", self.run_notebook)
        monkeypatch.setattr("hazardval.book.build.run_build", self.run_build)
        monkeypatch.setattr("hazardval.book.pdf.publish_pdf", self.publish_pdf)

    def run_notebook(self, name, parameters, *, notebooks_dir, book_dir, output, progress=True):
        self.executed.append(name)
        notebook = nbformat.read(str(Path(notebooks_dir) / f"{name}.ipynb"), as_version=4)
        notebook.metadata["papermill"] = {"parameters": dict(parameters), "exception": None}
        nbformat.write(notebook, str(output))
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
    assert fakes.executed == ["04_stage2", "05_reproduction_report", "07_explorer"]  # the readers of stage2.nc
    assert len(fakes.builds) == 2 and len(fakes.pdfs) == 2  # a page the PDF holds changed
    # The workers are how a page runs, not what it shows: no rerun.
    fakes.executed.clear()
    _reproduce(capsys, root, "-p", "04_stage2:seeds=2", "-p", "04_stage2:workers=1")
    assert fakes.executed == []
    # Back to the default: Stage 2's key is its first one again, and it reruns with its reader.
    _reproduce(capsys, root)
    assert fakes.executed == ["04_stage2", "05_reproduction_report", "07_explorer"]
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
    monkeypatch.setattr(provenance, "code_digest", lambda: "other code")
    assert provenance.page_key(source, values, {}) != key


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
    # A page changed: HTML and PDF again, unless --no-pdf (then the old PDF is not kept with it).
    (root / "book" / "intro.md").write_text("# intro, changed\n")
    _reproduce(capsys, root, "--no-pdf")
    assert len(fakes.builds) == 2 and len(fakes.pdfs) == 2 and not pdf.exists()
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
    check = next(i for i, c in enumerate(notebook.cells) if "check_notebook" in c.source)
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
