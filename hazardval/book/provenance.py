"""Provenance across the book's pages: which datasets a page used, and is it still true?

Every notebook ends with :func:`page_provenance`: a table of the page's non-default
parameters and of the datasets it read or wrote (file, fingerprint, the sweep settings
that differ from the stage's, the analysis parameters recorded with it). The same facts
go into the output's metadata (key :data:`METADATA_KEY`; the book does not render
metadata), which :func:`stale_pages` reads back from the executed notebooks: a page is
stale when a dataset it used has been rewritten since (e.g. Stage 2 rerun with other
seeds while the report still shows the old verdicts). ``hazardval reproduce`` reruns the
pages that depend on a rerun one, and ``hazardval build`` refuses stale pages.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..experiments.schema import (ANALYSIS_ATTR, OBJECTIVE_DIM, VOLATILE_ATTRS, content_checksum, load_dataset,
                                  scenario_parameters)
from ..experiments.files import sha256_of
from ..experiments.stages import STAGES
from ..model.scenario import Scenario

#: Key of the machine-readable provenance in the metadata of a notebook's output.
METADATA_KEY = "hazardval_provenance"


def _load(dataset):
    if isinstance(dataset, (str, Path)):
        return load_dataset(dataset)
    return dataset


def dataset_identity(dataset) -> str:
    """What identifies a dataset's numbers: its sweep fingerprint (if any) and its content
    checksum (:func:`~hazardval.experiments.schema.content_checksum`: every value and attribute,
    the analysis parameters a stage notebook recorded included) without the attributes that
    differ between two runs of the same sweep (time, command line, machine).

    Parameters
    ----------
    dataset : xarray.Dataset or path-like
        A path is read with :func:`~hazardval.experiments.schema.load_dataset`, which refuses a
        dataset without its checksum or that does not match it.
    """
    dataset = _load(dataset)
    content = content_checksum(dataset, ignore=VOLATILE_ATTRS).partition(":")[2]
    fingerprint = dataset.attrs.get("fingerprint")
    return f"{str(fingerprint)[:12]}-{content[:16]}" if fingerprint else f"content-{content}"


def sweep_settings(dataset) -> dict:
    """The settings of a sweep dataset that differ from its stage's definition."""
    dataset = _load(dataset)
    stage = STAGES.get(dataset.attrs.get("stage"))
    if stage is None:
        return {}
    out = {}
    seeds = [int(s) for s in dataset["seed"].values]
    if seeds != list(stage.seeds):
        out["seeds"] = len(seeds) if seeds == list(range(len(seeds))) else seeds
    for facet, coord in (("structures", "structure"), ("densities", "density"), ("lethalities", "lethality"),
                         ("objectives", OBJECTIVE_DIM)):
        values = [v.item() if hasattr(v, "item") else v for v in dataset[coord].values]
        if values != list(getattr(stage, facet)):
            out[facet] = values
    defaults = Scenario(**stage.scenario).parameters()
    for key, value in scenario_parameters(dataset).items():
        if defaults.get(key) != value:
            out[key] = value
    return out


def analysis_settings(dataset) -> dict:
    """The analysis parameters a stage notebook recorded with its dataset (or {})."""
    text = _load(dataset).attrs.get(ANALYSIS_ATTR)
    return json.loads(text) if text else {}


def _shown(value) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= 80 else text[:77] + "..."


class Provenance:
    """The provenance of one page; displays as a Markdown table (plus metadata for tools)."""

    def __init__(self, notebook, parameters, datasets):
        from ..experiments.environment import environment

        self.notebook, self.parameters, self.datasets = notebook, parameters, datasets
        self.environment = environment()

    def markdown(self) -> str:
        given = ", ".join(f"`{k} = {_shown(v)}`" for k, v in self.parameters.items()) or "none (all defaults)"
        lines = [f"**Page parameters that differ from the defaults:** {given}", "",
                 "| dataset | role | fingerprint | settings other than the stage's | analysis parameters |",
                 "| --- | --- | --- | --- | --- |"]
        for path, d in self.datasets.items():
            settings = ", ".join(f"{k} = {_shown(v)}" for k, v in d["settings"].items()) or "none"
            analysis = ", ".join(f"{k} = {_shown(v)}" for k, v in d["analysis"].items()) or "not recorded"
            lines.append(f"| `{path}` | {d['role']} | `{d['identity']}` | {settings} | {analysis} |")
        env = self.environment
        versions = ", ".join(f"{name} {env[name]}" for name in ("hazardval", "numba", "llvmlite", "scipy", "xarray"))
        lines += ["", f"**Executed with** Python {env['python']}, numpy {env['numpy']} (SIMD baseline "
                      f"{env['numpy_simd_baseline']}, found {env['numpy_simd_found']}), {versions}, on {env['cpu']} "
                      f"({env['machine']}, {env['system']})."]
        return "\n".join(lines)

    def _repr_mimebundle_(self, include=None, exclude=None):
        datasets = {path: {"role": d["role"], "identity": d["identity"]} for path, d in self.datasets.items()}
        return ({"text/markdown": self.markdown()},
                {METADATA_KEY: {"notebook": self.notebook, "parameters": self.parameters, "datasets": datasets,
                               "environment": self.environment}})


def page_provenance(page, *, read=None, written=None) -> Provenance:
    """The provenance of a page: call it in the notebook's last cell.

    Parameters
    ----------
    page : hazardval.book.parameters.Page
        The notebook's parameters (the object its first cell made).
    read, written : sequence of path-like, optional
        The dataset files the page read / wrote, relative to the working directory (the
        book folder); each is read back, so the page records what is on disk. Default:
        the netCDF datasets :mod:`hazardval.book.pipeline` declares for the notebook, in its ``data_dir``.
    """
    from .pipeline import PIPELINE

    declared = next((n for n in PIPELINE if n.name == page.notebook), None)
    if declared is not None:
        folder = Path(page.data_dir)
        read = [folder / f for f in declared.reads if f.endswith(".nc")] if read is None else read
        written = [folder / f for f in declared.writes if f.endswith(".nc")] if written is None else written
    datasets = {}
    for role, paths in (("read", read or ()), ("written", written or ())):
        for path in paths:
            dataset = _load(path)
            datasets[str(path)] = {"role": role, "identity": dataset_identity(dataset),
                                   "settings": sweep_settings(dataset), "analysis": analysis_settings(dataset)}
    return Provenance(page.notebook, page.non_default(), datasets)


def recorded(notebook_path) -> dict | None:
    """The provenance recorded in an executed notebook's outputs (None if there is none)."""
    import nbformat

    notebook = nbformat.read(str(notebook_path), as_version=4)
    for cell in reversed(notebook.cells):
        for output in cell.get("outputs", []) if cell.cell_type == "code" else []:
            value = output.get("metadata", {}).get(METADATA_KEY)
            if value is not None:
                return json.loads(value) if isinstance(value, str) else dict(value)
    return None


def stale_pages(book_dir, names) -> dict:
    """``{name: reasons}`` for the executed pages ``book_dir/<name>.ipynb`` that no longer match
    the datasets in ``book_dir``."""
    stale = {}
    for name in names:
        page, reasons = Path(book_dir) / f"{name}.ipynb", []
        for path, entry in ((page.is_file() and recorded(page)) or {}).get("datasets", {}).items():
            current = Path(book_dir) / path
            if not current.is_file():
                reasons.append(f"{path} is missing")
                continue
            try:
                now = dataset_identity(current)
            except (OSError, ValueError) as error:
                reasons.append(f"{path} cannot be read ({str(error).splitlines()[0]})")
                continue
            if now != entry["identity"]:
                verb = "read" if entry["role"] == "read" else "wrote"
                reasons.append(f"it {verb} {path} as {entry['identity']}, which is now {now}")
        if reasons:
            stale[name] = reasons
    return stale


# --------------------------------------------------------------------------- content keys

#: Key of the page's content key in an executed notebook's metadata.
PAGE_KEY = "hazardval"
#: Parameters that change how a notebook runs, not what it computes (results are
#: bit-identical whatever the workers), so they are not part of a page's key.
RUN_ONLY = ("workers", "scheduler", "progress", "fresh")


def _digest(value) -> str:
    return hashlib.blake2b(json.dumps(value, sort_keys=True, default=str).encode(), digest_size=16).hexdigest()


def _tree_digest(folder, skip) -> str:
    """A digest of the names and contents of the files in ``folder`` but those whose relative path ``skip`` accepts."""
    folder = Path(folder)
    digest = hashlib.blake2b(digest_size=16)
    for path in sorted(p for p in folder.rglob("*") if p.is_file() and not skip(p.relative_to(folder))):
        digest.update(str(path.relative_to(folder)).encode() + b"\0")
        digest.update(path.read_bytes())
    return digest.hexdigest()


#: The package's files that drive, build or typeset the book and never run in a page's kernel, so
#: they cannot change a page's outputs: not part of a page's key (they are part of the book's).
BUILD_ONLY = ("cli.py", "bench.py", "book/build.py", "book/bundle.py", "book/directives.py", "book/leave_out.py",
              "book/pdf.py", "book/reproduce.py", "book/sphinx_ext.py", "book/typst_markup.py",
              "book/resources/supplement.typ")


def code_digest(pages=False) -> str:
    """A digest of the installed ``hazardval`` package's files (code, profiles, templates); with
    ``pages``, only those a page's kernel runs (all but :data:`BUILD_ONLY`)."""
    def skip(path):
        return "__pycache__" in path.parts or (pages and path.as_posix() in BUILD_ONLY)

    return _tree_digest(Path(__file__).resolve().parents[1], skip)


def notebook_digest(path) -> str:
    """A digest of what a source notebook executes: its code cells and kernel (its prose, outputs
    and ids do not count: an edit of a markdown cell is refreshed without executing the page,
    :func:`refresh_prose`)."""
    import nbformat

    notebook = nbformat.read(str(path), as_version=4)
    return _digest({"kernel": notebook.metadata.get("kernelspec", {}).get("name"),
                    "code": [cell.source for cell in notebook.cells if cell.cell_type == "code"]})


def _source_cells(executed):
    """The cells of an executed notebook that come from its source (papermill's added cells left out)."""
    return [cell for cell in executed.cells
            if not any(tag in cell.get("metadata", {}).get("tags", []) for tag in _ADDED_TAGS)]


def refresh_prose(executed, source, output=None) -> bool:
    """Whether the markdown cells of the source notebook ``source`` differ from those of the
    executed page ``executed`` (their code cells are the same: same page key); with ``output``,
    the page with the new markdown is written there."""
    import nbformat

    page, new = nbformat.read(str(executed), as_version=4), nbformat.read(str(source), as_version=4)
    cells = _source_cells(page)
    if [c.cell_type for c in cells] != [c.cell_type for c in new.cells]:
        return False  # another layout of cells: not a prose edit (the key then differs anyway)
    changed = False
    for cell, fresh in zip(cells, new.cells):
        if cell.cell_type == "markdown" and cell.source != fresh.source:
            cell.source, changed = fresh.source, True
    if changed and output is not None:
        nbformat.write(page, str(output))
    return changed


def file_inputs(values) -> dict:
    """``{path: content digest}`` of the files the page's file parameters name (e.g. ``objective_file``).

    A page reads such a file as it reads a dataset: an edit of the file, under the same path, must
    make the page run again.
    """
    from .parameters import FILE_PARAMETERS

    named = [values.get(name) for name in FILE_PARAMETERS]
    return {str(path): "sha256:" + sha256_of(path)
            for path in named if isinstance(path, str) and path and Path(path).is_file()}


def page_key(source, values, inputs) -> str:
    """The content key of a page: what its notebook computes depends on nothing else.

    Parameters
    ----------
    source : path-like
        The source notebook.
    values : dict
        Every parameter's value (defaults merged); :data:`RUN_ONLY` ones do not count.
    inputs : dict
        ``{dataset path: identity}`` of the datasets the notebook reads
        (:func:`dataset_identity`).
    """
    return _digest({"notebook": notebook_digest(source), "code": code_digest(pages=True), "inputs": inputs,
                    "parameters": {k: v for k, v in values.items() if k not in RUN_ONLY}})


def _read_page(executed):
    import nbformat

    try:
        return nbformat.read(str(executed), as_version=4)
    except (OSError, ValueError) as error:  # a damaged page is not a page
        return str(error).splitlines()[0]


def recorded_key(executed) -> str | None:
    """The content key recorded in an executed page (None: none recorded, or unreadable)."""
    notebook = _read_page(executed)
    return None if isinstance(notebook, str) else notebook.metadata.get(PAGE_KEY, {}).get("key")


def record_key(executed, key) -> None:
    """Record ``key`` in the metadata of the executed page ``executed`` (rewritten in place)."""
    import nbformat

    notebook = nbformat.read(str(executed), as_version=4)
    notebook.metadata[PAGE_KEY] = {"key": key}
    nbformat.write(notebook, str(executed))


#: Cells papermill adds to an executed notebook (not in the source notebook).
_ADDED_TAGS = ("injected-parameters", "papermill-error-cell-tag")


def failed_cell(executed) -> tuple:
    """``(index in the source notebook, first source line, error)`` of the cell of an executed
    notebook (an ``nbformat`` node) that raised, or ``(None, "", "")``."""
    for index, cell in enumerate(_source_cells(executed)):
        for output in cell.get("outputs", []):
            if output.get("output_type") == "error":
                first = (str(output.get("evalue", "")).strip().splitlines() or [""])[0]
                return index, (cell.source.strip().splitlines() or [""])[0], f"{output.get('ename')}: {first}"
    return None, "", ""


def page_failure(executed) -> str | None:
    """Why an executed page is a failed run (papermill's record, a cell's error, or a file that
    is no notebook), or None."""
    notebook = _read_page(executed)
    if isinstance(notebook, str):
        return f"it cannot be read as a notebook: {notebook}"
    cell, line, error = failed_cell(notebook)
    if cell is not None:
        return f"cell {cell} ({line!r}) raised {error}"
    if notebook.metadata.get("papermill", {}).get("exception"):
        return "papermill recorded an exception"
    return None


def book_digest(book_dir, config) -> str:
    """A digest of everything the HTML book and its PDF are built from.

    The pages and other files of ``book_dir`` (not ``_build``, hidden files, failed runs or
    checkpoints), the configuration file and the package's code.
    """
    def skip(path):
        return path.name.endswith(".failed.ipynb") or any(part.startswith((".", "_build")) or part.endswith(".partial")
                                                          for part in path.parts)

    return _digest({"book": _tree_digest(book_dir, skip), "config": Path(config).read_text(), "code": code_digest()})
