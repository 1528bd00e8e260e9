"""Publishing survives a kill at any point (issue 13 defect 6).

A publish moves pages, datasets and the HTML into ``book/`` under a journal; a run
killed between any two steps leaves the journal, and the next run (``finish_publish``,
called first by ``reproduce`` and ``build``) ends in the state an uninterrupted
publish gives. The kill is simulated by making the k-th filesystem rename raise.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hazardval.book import build as B
from hazardval.errors import InputError


class Killed(BaseException):
    """Stands for SIGKILL: nothing after it runs (not even ``finally`` blocks that catch Exception)."""


def _tree(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_text() for p in sorted(folder.rglob("*")) if p.is_file()}


def _setup(root: Path):
    """A book with an old page, dataset and HTML, and a staged run replacing them."""
    book, staged = root / "book", root / ".book-staging"
    for folder, text in ((book, "old"), (staged / "book", "new")):
        (folder / "data").mkdir(parents=True)
        (folder / "03_stage1.ipynb").write_text(f"{text} page")
        (folder / "data" / "stage1.nc").write_text(f"{text} data")
    (book / "_build" / "html").mkdir(parents=True)
    (book / "_build" / "html" / "index.html").write_text("old html")
    (book / "data" / "stage1.nc.partial").mkdir()
    (book / "data" / "stage1.nc.partial" / "s000.npy").write_text("consumed checkpoint")
    (staged / "out" / "_build" / "html").mkdir(parents=True)
    (staged / "out" / "_build" / "html" / "index.html").write_text("new html")
    moves = [(staged / "book" / "03_stage1.ipynb", book / "03_stage1.ipynb"),
             (staged / "book" / "data" / "stage1.nc", book / "data" / "stage1.nc"),
             (staged / "out" / "_build", book / "_build")]
    return moves, [book / "data" / "stage1.nc.partial"]


EXPECTED = {"03_stage1.ipynb": "new page", "data/stage1.nc": "new data", "_build/html/index.html": "new html"}


def test_an_uninterrupted_publish(tmp_path):
    moves, removals = _setup(tmp_path)
    B.publish(tmp_path, moves, removals)
    assert _tree(tmp_path / "book") == EXPECTED
    assert not (tmp_path / B.JOURNAL).exists() and not (tmp_path / B.TRASH).exists()


@pytest.mark.parametrize("kill_at", range(4))  # 4 renames: page, dataset, old HTML aside, new HTML
def test_a_publish_killed_at_any_rename_is_finished_by_the_next_run(tmp_path, monkeypatch, kill_at):
    moves, removals = _setup(tmp_path)
    real, calls = os.replace, [0]

    def replace(source, target):
        if (tmp_path / B.JOURNAL).exists():  # the renames of the publish itself
            if calls[0] == kill_at:
                raise Killed
            calls[0] += 1
        real(source, target)

    monkeypatch.setattr(B.os, "replace", replace)
    with pytest.raises(Killed):
        B.publish(tmp_path, moves, removals)
    monkeypatch.setattr(B.os, "replace", real)
    # Torn: the journal says so (the next reproduce or build finishes it before anything else).
    assert (tmp_path / B.JOURNAL).is_file()
    assert B.finish_publish(tmp_path) is True
    assert _tree(tmp_path / "book") == EXPECTED
    assert B.finish_publish(tmp_path) is False  # nothing left to do


def test_a_kill_before_the_journal_is_written_leaves_the_book_as_it_was(tmp_path, monkeypatch):
    moves, removals = _setup(tmp_path)
    before = _tree(tmp_path / "book")
    monkeypatch.setattr(B.os, "replace", lambda s, t: (_ for _ in ()).throw(Killed))
    with pytest.raises(Killed):
        B.publish(tmp_path, moves, removals)
    assert _tree(tmp_path / "book") == before and B.finish_publish(tmp_path) is False


def test_a_kill_while_removing_what_was_replaced(tmp_path, monkeypatch):
    moves, removals = _setup(tmp_path)
    real = B.shutil.rmtree

    def rmtree(path, **options):
        if (tmp_path / B.JOURNAL).exists():
            raise Killed
        real(path, **options)

    monkeypatch.setattr(B.shutil, "rmtree", rmtree)
    with pytest.raises(Killed):
        B.publish(tmp_path, moves, removals)
    monkeypatch.undo()
    assert B.finish_publish(tmp_path) is True
    assert _tree(tmp_path / "book") == EXPECTED


def test_finishing_can_itself_be_killed_and_rerun(tmp_path, monkeypatch):
    moves, removals = _setup(tmp_path)
    real = os.replace
    monkeypatch.setattr(B.os, "replace",
                        lambda s, t: real(s, t) if not (tmp_path / B.JOURNAL).exists() else (_ for _ in ()).throw(Killed))
    with pytest.raises(Killed):
        B.publish(tmp_path, moves, removals)
    calls = [0]

    def once_then_kill(source, target):
        if calls[0] == 2:
            raise Killed
        calls[0] += 1
        real(source, target)

    monkeypatch.setattr(B.os, "replace", once_then_kill)
    with pytest.raises(Killed):
        B.finish_publish(tmp_path)
    monkeypatch.setattr(B.os, "replace", real)
    B.finish_publish(tmp_path)
    assert _tree(tmp_path / "book") == EXPECTED


def _children(pid):
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def _alive(pid):
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
def test_a_sigkill_during_the_html_build_leaves_no_orphan_build(tmp_path):
    """``run_build``'s ``jupyter-book build`` dies with the process that started it."""
    repo = Path(__file__).resolve().parents[1]
    slow = tmp_path / "slow-build"  # stands for a long jupyter-book build: the command run_build starts
    slow.write_text("#!/bin/sh\nexec sleep 600\n")
    slow.chmod(0o755)
    script = ("import sys; from hazardval.book.build import run_build; "
              f"sys.executable = {str(slow)!r}; "
              f"run_build({str(repo)!r}, source_dir={str(repo / 'book')!r}, config={str(repo / '_config.yml')!r}, "
              f"output_base={str(tmp_path)!r})")
    parent = subprocess.Popen([sys.executable, "-c", script], cwd=repo)
    children = []
    try:
        deadline = time.monotonic() + 120
        while not children and time.monotonic() < deadline and parent.poll() is None:
            time.sleep(0.2)
            children = _children(parent.pid)
        assert children, "the build never started"
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 120
        while any(_alive(child) for child in children) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not any(_alive(child) for child in children), "jupyter-book build outlived its caller"
    finally:  # leave nothing behind, whatever failed
        if parent.poll() is None:
            children = _children(parent.pid)
            parent.kill()
        for child in children:
            if _alive(child):
                os.kill(child, signal.SIGKILL)


def test_build_and_reproduce_finish_a_torn_publish_before_anything_else(tmp_path, monkeypatch):
    from hazardval.book import reproduce as rp

    root = tmp_path
    (root / "_config.yml").write_text("title: t\n")
    (root / "notebooks").mkdir()
    moves, removals = _setup(root)
    monkeypatch.setattr(B, "finish_publish", lambda root: (_ for _ in ()).throw(Killed))
    with pytest.raises(Killed):
        B.publish(root, moves, removals)
    monkeypatch.undo()
    for command in (rp.build_existing, rp.reproduce_book):
        torn = tmp_path / f"torn-{command.__name__}"
        shutil.copytree(root, torn, symlinks=True)
        # the journal names absolute paths: point it at the copy
        journal = torn / B.JOURNAL
        journal.write_text(journal.read_text().replace(str(root), str(torn)))
        with pytest.raises(InputError):  # this book has no pages: refused, after the repair
            command(torn, echo=lambda line: None)
        assert _tree(torn / "book") == EXPECTED and not journal.exists()
