"""Reruns never leave stale or broken pages (issue 8 items 8 and 10).

* ``reproduce`` works in a staging copy: a failing notebook leaves ``book/`` as it was,
  keeps its executed copy as ``book/NN.failed.ipynb`` and names the cell;
* a run that would leave the book incomplete or stale is refused before any work;
* the notebooks that read a rerun one's dataset are rerun too, and every page records the
  fingerprints of the datasets it used; ``hazardval build`` refuses stale pages;
* the HTML is built in a staging folder and swapped in only on success.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import nbformat
import pytest

from hazardval.book import provenance
from hazardval.book import reproduce as rp
from hazardval.book.build import BookBuildError
from hazardval.cli import main
from hazardval.experiments import run_sweep
from hazardval.experiments.stages import stage

import sweep_helpers as H

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"


def _mini_root(tmp_path, *, sources=False):
    root = tmp_path / "repo"
    shutil.copytree(NOTEBOOKS, root / "notebooks")
    if sources:  # the book's own pages too (for a real build)
        shutil.copytree(REPO / "book", root / "book", ignore=shutil.ignore_patterns("_build", "data", "[0-9][0-9]_*"))
    else:
        (root / "book").mkdir()
    shutil.copy2(REPO / "_config.yml", root / "_config.yml")
    return root


def _tiny_data(book):
    """Small stage datasets in ``book/data`` (as the stage notebooks would write them)."""
    data = book / "data"
    data.mkdir(parents=True, exist_ok=True)
    for name in ("stage1", "stage2"):
        run_sweep(stage(name, seeds=1, structures=["uniform"], densities=[0.1], lethalities=[0.7],
                        scenario=H.TINY), out=data / f"{name}.nc", workers=1, progress=False)


def _no_kernel(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a notebook started")

    monkeypatch.setattr(rp, "run_notebook", refuse)


def _invoke(capsys, *args):
    with pytest.raises(SystemExit) as done:
        main(list(args))
    captured = capsys.readouterr()
    return done.value.code, captured.out, captured.err


# --------------------------------------------------------------------------- before any work
def test_a_rerun_notebook_brings_its_readers_along():
    plan = rp.make_plan(NOTEBOOKS, only=["04_stage2"])
    assert [name for name, _ in plan.runs] == ["04_stage2", "05_reproduction_report", "07_explorer", "08_your_objective"]
    assert plan.added == {"05_reproduction_report": ["data/stage2.nc"], "07_explorer": ["data/stage2.nc"],
                          "08_your_objective": ["data/stage2.nc"]}
    # ... unless the reader lacks another input: then it is named, not run.
    plan = rp.make_plan(NOTEBOOKS, only=["04_stage2"], book_dir=REPO / "no-such-book")
    assert [name for name, _ in plan.runs] == ["04_stage2"]
    assert plan.skipped == {"05_reproduction_report": ["data/stage1.nc"], "07_explorer": ["data/stage1.nc"],
                            "08_your_objective": ["data/stage1.nc"]}


def test_a_missing_page_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    _no_kernel(monkeypatch)
    root = _mini_root(tmp_path)
    book = root / "book"
    _tiny_data(book)
    for name in ("01_theory", "02_case_study", "03_stage1"):  # 04_stage2 is missing
        shutil.copy2(NOTEBOOKS / f"{name}.ipynb", book / f"{name}.ipynb")
    before = sorted(p.name for p in book.rglob("*"))
    status, _, err = _invoke(capsys, "reproduce", "--root", str(root), "--only", "05_reproduction_report",
                             "--no-progress")
    assert status == 2
    H.one_line_error_text(err, "the book needs", "04_stage2.ipynb, which is missing", "--only 04_stage2")
    assert sorted(p.name for p in book.rglob("*")) == before
    assert not (root / rp.STAGING).exists()


def test_a_missing_input_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    _no_kernel(monkeypatch)
    root = _mini_root(tmp_path)
    status, _, err = _invoke(capsys, "reproduce", "--root", str(root), "--only", "05_reproduction_report",
                             "--no-build", "--no-progress")
    assert status == 2
    H.one_line_error_text(err, "05_reproduction_report reads data/stage1.nc", "add --only 03_stage1")


def _page_with_provenance(book, name, read):
    """An executed page whose last output records the datasets it read (as page_provenance does)."""
    notebook = nbformat.read(str(NOTEBOOKS / f"{name}.ipynb"), as_version=4)
    record = {"notebook": name, "parameters": {},
              "datasets": {path: {"role": "read", "identity": provenance.dataset_identity(book / path)}
                           for path in read}}
    notebook.cells[-1].outputs = [nbformat.v4.new_output("display_data", data={"text/markdown": "provenance"},
                                                         metadata={provenance.METADATA_KEY: record})]
    nbformat.write(notebook, str(book / f"{name}.ipynb"))


def test_build_refuses_a_stale_page_and_says_which(tmp_path, capsys, monkeypatch):
    root = _mini_root(tmp_path)
    book = root / "book"
    _tiny_data(book)
    for name in rp.NOTEBOOKS:
        if name != "05_reproduction_report":
            shutil.copy2(NOTEBOOKS / f"{name}.ipynb", book / f"{name}.ipynb")
    _page_with_provenance(book, "05_reproduction_report", ["data/stage1.nc", "data/stage2.nc"])
    assert provenance.stale_pages(book, rp.NOTEBOOKS) == {}
    # Stage 2 rerun with other seeds (e.g. by plain papermill): the report is now stale.
    run_sweep(stage("stage2", seeds=2, structures=["uniform"], densities=[0.1], lethalities=[0.7], scenario=H.TINY),
              out=book / "data" / "stage2.nc", workers=1, progress=False)
    stale = provenance.stale_pages(book, rp.NOTEBOOKS)
    assert list(stale) == ["05_reproduction_report"] and "data/stage2.nc" in stale["05_reproduction_report"][0]

    built = []

    def fake_build(root, *, source_dir, config, output_base, **options):
        built.append(Path(root))
        (Path(output_base) / "_build" / "html").mkdir(parents=True)
        (Path(output_base) / "_build" / "html" / "index.html").write_text("built")

    monkeypatch.setattr("hazardval.book.build.run_build", fake_build)
    status, out, err = _invoke(capsys, "build", "--root", str(root))
    assert status == 2 and built == []
    H.one_line_error_text(err, "05_reproduction_report.ipynb is stale", "data/stage2.nc",
                          "hazardval reproduce --only 05_reproduction_report", "--allow-stale")
    # ... and reproduce refuses to leave it stale: rerunning Stage 2 alone brings the report along.
    assert "05_reproduction_report" in dict(rp.make_plan(NOTEBOOKS, only=["04_stage2"]).runs)
    status, out, err = _invoke(capsys, "build", "--root", str(root), "--allow-stale", "--no-pdf")
    assert status == 0 and built == [root.resolve()]
    assert "warning: 05_reproduction_report is stale" in out


def test_build_names_a_missing_page(tmp_path, capsys):
    root = _mini_root(tmp_path)
    status, _, err = _invoke(capsys, "build", "--root", str(root))
    assert status == 2
    H.one_line_error_text(err, "01_theory.ipynb is missing", "hazardval reproduce --only 01_theory", "papermill")


def test_a_killed_run_leaves_book_alone_and_its_checkpoints_are_recovered(tmp_path):
    root = _mini_root(tmp_path)
    book = root / "book"
    (book / "data" / "stage1.nc.partial").mkdir(parents=True)
    (book / "data" / "stage1.nc.partial" / "manifest.json").write_text("old")
    (book / "03_stage1.ipynb").write_text("the last good page")
    staging = rp.Staging(root)
    staging.prepare()
    # What a run killed mid-sweep leaves: its copy, with a newer checkpoint.
    copy = staging.copy / "data" / "stage1.nc.partial"
    (copy / "manifest.json").write_text("newer")
    (copy / "s000.npy").write_text("chunk")
    (staging.copy / "03_stage1.ipynb").write_text("half-run page")
    assert (book / "03_stage1.ipynb").read_text() == "the last good page"
    rp.Staging(root).prepare()  # the next run
    assert (book / "data" / "stage1.nc.partial" / "manifest.json").read_text() == "newer"
    assert (book / "data" / "stage1.nc.partial" / "s000.npy").read_text() == "chunk"
    assert (book / "03_stage1.ipynb").read_text() == "the last good page"
    assert sorted(p.name for p in (root / rp.STAGING / "book").iterdir()) == ["03_stage1.ipynb", "data"]


# --------------------------------------------------------------------------- staged HTML
@pytest.mark.slow
def test_a_failed_build_leaves_the_previous_html(tmp_path):
    root = _mini_root(tmp_path, sources=True)
    old = root / "book" / "_build" / "html"
    old.mkdir(parents=True)
    (old / "index.html").write_text("the last good book")
    (root / "book" / "_toc.yml").write_text("format: jb-book\nroot: intro\nchapters:\n  - file: no_such_page\n")
    with pytest.raises(BookBuildError):
        rp.build_existing(root, skip=rp.NOTEBOOKS, echo=lambda line: None)
    assert (old / "index.html").read_text() == "the last good book"
    assert sorted(p.name for p in root.iterdir()) == ["_config.yml", "book", "notebooks"]  # no staging left
    assert sorted(p.name for p in (root / "book" / "_build").iterdir()) == ["html"]


# --------------------------------------------------------------------------- real notebooks
TINY = ["-p", "03_stage1:seeds=1", "-p", "03_stage1:workers=1", "-p", "03_stage1:n_boot=50",
        "-p", "04_stage2:seeds=1", "-p", "04_stage2:workers=1", "-p", "04_stage2:n_boot=60"]
#: The report at its smallest (its control sweeps and null model), then the pages these tests do not read
#: (the explorer and the own-objective chapter, readers of the stages) left out: they would only add minutes.
SMALL_REPORT = ["-p", "05_reproduction_report:stage1_seeds=2", "-p", "05_reproduction_report:stage2_seeds=2",
                "-p", "05_reproduction_report:relabelings=19", "--skip", "07_explorer", "--skip", "08_your_objective"]


def _text(notebook_path):
    notebook = nbformat.read(str(notebook_path), as_version=4)
    return "".join(str(o.get("data", {}).get("text/markdown", "")) + str(o.get("text", ""))
                   for c in notebook.cells if c.cell_type == "code" for o in c.outputs)


@pytest.mark.slow
def test_rerunning_stage2_reruns_the_report_and_every_page_states_its_data(tmp_path, capsys):
    root = _mini_root(tmp_path)
    book = root / "book"
    status, _, err = _invoke(capsys, "reproduce", "--root", str(root), "--no-build", "--no-progress",
                             "--only", "03_stage1", "--only", "04_stage2", "--only", "05_reproduction_report", *TINY,
                             *SMALL_REPORT)
    assert status == 0, err
    report = _text(book / "05_reproduction_report.ipynb")
    # The report reads what each stage recorded: the bootstrap of each (50 and 60 resamples).
    assert "Stage 1: means over all runs" in report and "(50 resamples;" in report and "(60 resamples;" in report
    assert "H = 5 actions" in report

    # Stage 2 alone, with another horizon: the report is rerun with it and says so per stage.
    status, out, err = _invoke(capsys, "reproduce", "--root", str(root), "--no-build", "--no-progress",
                               "--only", "04_stage2", "-p", "04_stage2:seeds=1", "-p", "04_stage2:workers=1",
                               "-p", '04_stage2:scenario={"horizon": 3}', *SMALL_REPORT[-4:])
    assert status == 0, err
    assert "also running 05_reproduction_report: it reads data/stage2.nc" in out
    report = _text(book / "05_reproduction_report.ipynb")
    assert "Stage 1: H = 5 actions" in report and "Stage 2: H = 3 actions" in report
    assert provenance.stale_pages(book, rp.NOTEBOOKS) == {}
    record = provenance.recorded(book / "05_reproduction_report.ipynb")
    assert record["datasets"]["data/stage2.nc"]["identity"] == provenance.dataset_identity(book / "data/stage2.nc")
    stage2_page = _text(book / "04_stage2.ipynb")
    assert "`data/stage2.nc` | written |" in stage2_page and "horizon = 3" in stage2_page
    assert "Page parameters that differ from the defaults:** `seeds = 1`" in stage2_page


@pytest.mark.slow
def test_a_failing_notebook_leaves_book_unchanged_and_names_the_cell(tmp_path, capsys):
    root = _mini_root(tmp_path)
    book = root / "book"
    status, _, err = _invoke(capsys, "reproduce", "--root", str(root), "--no-build", "--no-progress",
                             "--only", "03_stage1", *TINY[:6])
    assert status == 0, err
    good_page = (book / "03_stage1.ipynb").read_bytes()
    good_data = (book / "data" / "stage1.nc").read_bytes()
    # A cell after the sweep raises (every bad parameter value is refused before any kernel, so the
    # notebook itself is made to fail): the sweep runs, a later cell fails.
    source_notebook = root / "notebooks" / "03_stage1.ipynb"
    original = source_notebook.read_bytes()
    broken = nbformat.read(str(source_notebook), as_version=4)
    late = next(c for c in broken.cells if c.cell_type == "code" and "behavioral_regimes(" in c.source)
    late.source = "raise RuntimeError('a later cell fails')\n" + late.source
    nbformat.write(broken, str(source_notebook))
    status, _, err = _invoke(capsys, "reproduce", "--root", str(root), "--no-build", "--no-progress",
                             "--only", "03_stage1", *TINY[:6])
    assert status == 2
    line = H.one_line_error_text(err, "notebook 03_stage1 failed in cell", "03_stage1.failed.ipynb",
                                 "03_stage1.ipynb is unchanged")
    assert (book / "03_stage1.ipynb").read_bytes() == good_page
    assert (book / "data" / "stage1.nc").read_bytes() == good_data
    assert not (root / rp.STAGING).exists()
    # The named cell is the one that raised, found here by its source.
    failed = nbformat.read(str(book / "03_stage1.failed.ipynb"), as_version=4)
    raised = next(c for c in failed.cells if any(o.get("output_type") == "error" for o in c.get("outputs", [])))
    source = [c.source for c in nbformat.read(str(source_notebook), as_version=4).cells]
    index = source.index(raised.source)
    assert f"failed in cell {index} ({raised.source.splitlines()[0]!r})" in line and "a later cell fails" in line
    # After the fix, a good run replaces the page and removes the failed copy.
    source_notebook.write_bytes(original)
    status, _, err = _invoke(capsys, "reproduce", "--root", str(root), "--no-build", "--no-progress",
                             "--only", "03_stage1", *TINY[:6])
    assert status == 0, err
    assert not (book / "03_stage1.failed.ipynb").exists()


def _children(pid):
    found = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
        except OSError:
            continue
    return found


def test_the_kernel_connection_file_and_sockets_are_in_the_working_folder(tmp_path):
    manager = rp._kernel_manager_class(tmp_path)(kernel_name="python3")
    assert (manager.transport, manager.ip) == ("ipc", "kernel-ipc")  # sockets relative to the working folder
    assert Path(manager.connection_file).parent == tmp_path


@pytest.mark.slow
def test_a_killed_run_leaves_its_kernel_files_in_the_staging_folder_only(tmp_path):
    """The kernel's connection file and sockets live in ``.book-staging/`` (the next run removes it), not in /tmp."""
    root = _mini_root(tmp_path)
    notebook = nbformat.v4.new_notebook()
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    notebook.cells = [nbformat.v4.new_code_cell("# Page parameters\nwait: float = 600.0",
                                                metadata={"tags": ["parameters"]}),
                      nbformat.v4.new_code_cell('import pathlib, time\npathlib.Path("started").touch()\n'
                                                "time.sleep(wait)")]
    nbformat.write(notebook, str(root / "notebooks" / "06_calibration.ipynb"))
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    started = root / rp.STAGING / "book" / "started"
    run = subprocess.Popen([*H.HAZARDVAL, "reproduce", "--root", str(root), "--only", "06_calibration", "--no-build",
                            "--no-progress"], env=dict(H.env(), TMPDIR=str(tmp)), stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    kernels = []
    try:
        deadline = time.monotonic() + 300
        while not started.exists() and time.monotonic() < deadline and run.poll() is None:
            time.sleep(0.2)
        assert started.exists(), "the notebook never started"
        kernels = _children(run.pid)
        os.kill(run.pid, signal.SIGKILL)
        run.wait()
        deadline = time.monotonic() + 60  # the kernel notices that its parent died
        while any(Path(f"/proc/{pid}").exists() for pid in kernels) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert list(tmp.iterdir()) == []
        assert sorted(p.name for p in root.iterdir()) == [rp.STAGING, ".book.lock", "_config.yml", "book", "notebooks"]
        assert [p.name for p in (root / rp.STAGING / "book").glob("kernel-*.json")], "no connection file in staging"
    finally:  # leave nothing running, whatever failed
        if run.poll() is None:
            kernels += _children(run.pid)
            run.kill()
            run.wait()
        for pid in kernels:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass


# --------------------------------------------------------------------------- --skip (issue 20 item 3)
def test_skip_leaves_pages_out_of_the_plan_with_the_readers_that_lack_its_data(tmp_path):
    plan = rp.make_plan(NOTEBOOKS, skip=["06_calibration"], book_dir=tmp_path)
    assert [name for name, _ in plan.runs] == [n for n in rp.NOTEBOOKS if n != "06_calibration"]
    assert plan.left_out == {"06_calibration": "left out with --skip 06_calibration"}
    # Stage 2 left out and its data not in book/: its readers are left out too, and say why.
    plan = rp.make_plan(NOTEBOOKS, skip=["04_stage2"], book_dir=tmp_path)
    assert [name for name, _ in plan.runs] == ["01_theory", "02_case_study", "03_stage1", "06_calibration"]
    assert plan.left_out["07_explorer"] == "it reads data/stage2.nc, which 04_stage2 writes and which is not in book/"
    assert plan.left_out["08_your_objective"] == plan.left_out["07_explorer"]
    # ... with it there, they run.
    _tiny_data(tmp_path)
    plan = rp.make_plan(NOTEBOOKS, skip=["04_stage2"], book_dir=tmp_path)
    assert list(plan.left_out) == ["04_stage2"] and "07_explorer" in plan.values
    # A skipped reader is not brought along by a rerun writer.
    plan = rp.make_plan(NOTEBOOKS, only=["04_stage2"], skip=["05_reproduction_report"], book_dir=tmp_path)
    assert [name for name, _ in plan.runs] == ["04_stage2", "07_explorer", "08_your_objective"]


def test_a_book_without_some_pages_has_its_own_toc_links_and_note(tmp_path):
    from hazardval.book.leave_out import book_without, toc_without, unlinked

    toc = {"root": "intro", "parts": [{"caption": "A", "chapters": [{"file": "x", "sections": [{"file": "y"}]}]},
                                      {"caption": "B", "chapters": [{"file": "z.ipynb"}]}]}
    assert toc_without(toc, ["y", "z"]) == {"root": "intro", "parts": [{"caption": "A", "chapters": [{"file": "x"}]}]}
    assert unlinked("see [the report](05_report.ipynb#table-1) and [x](x.md)", ["05_report"]) == \
        "see the report (left out of this build) and [x](x.md)"
    source = tmp_path / "book"
    shutil.copytree(REPO / "book", source, ignore=shutil.ignore_patterns("_build", "data"))
    page = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# Calibration: the unstated settings")])
    nbformat.write(page, str(source / "06_calibration.ipynb"))
    before = {p.name: p.read_bytes() for p in source.iterdir() if p.is_file()}
    target = book_without(source, {"06_calibration": "left out with --skip 06_calibration"}, tmp_path / "source")
    assert not (target / "06_calibration.ipynb").exists() and (target / "model.md").is_file()
    assert "06_calibration" not in (target / "_toc.yml").read_text()
    intro = (target / "intro.md").read_text()
    assert intro.splitlines()[0] == (source / "intro.md").read_text().splitlines()[0]  # the note is under the title
    assert ("**This build leaves out 06_calibration (Calibration: the unstated settings): left out with --skip "
            "06_calibration.**") in intro
    assert "Calibration (left out of this build)" in intro and "(06_calibration.ipynb)" not in intro
    assert {p.name: p.read_bytes() for p in source.iterdir() if p.is_file()} == before  # book/ untouched


@pytest.mark.slow
def test_a_book_built_without_its_notebooks_names_them_and_builds_clean(tmp_path, capsys):
    """The real build (warnings are errors) of the book's own pages with every notebook left out."""
    root = _mini_root(tmp_path, sources=True)
    toc = (root / "book" / "_toc.yml").read_text()
    skips = [word for name in rp.NOTEBOOKS for word in ("--skip", name)]
    status, out, err = _invoke(capsys, "build", "--root", str(root), "--no-pdf", *skips)
    assert status == 0, err
    html = root / "book" / "_build" / "html"
    index = (html / "intro.html").read_text()
    assert "This build leaves out 06_calibration" in index and "This build leaves out 01_theory" in index
    assert not (html / "06_calibration.html").exists() and (html / "model.html").is_file()
    assert (root / "book" / "_toc.yml").read_text() == toc
    assert sorted(p.name for p in root.iterdir()) == ["_config.yml", "book", "notebooks"]
