"""Provenance across the book's pages: which datasets a page used, and is it still true?

Every notebook ends with :func:`page_provenance`: a table of the page's non-default
parameters and of the datasets it read or wrote (file, fingerprint, the sweep settings
that differ from the stage's, the analysis parameters recorded with it). The same facts
go into the output's metadata (key :data:`METADATA_KEY`; the book does not render
metadata), which :func:`stale_pages` reads back from the executed notebooks: a page is stale when a dataset it used has been
rewritten since (e.g. Stage 2 rerun with other seeds while the report still shows the
old verdicts). ``hazardval reproduce`` reruns the pages that depend on a rerun one, and
``hazardval build`` refuses stale pages.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

#: Key of the machine-readable provenance in the metadata of a notebook's output.
METADATA_KEY = "hazardval_provenance"


def _load(dataset):
    if isinstance(dataset, (str, Path)):
        from ..experiments.schema import load_dataset

        return load_dataset(dataset)
    return dataset


def dataset_identity(dataset) -> str:
    """What identifies a dataset's numbers: its sweep fingerprint (with the analysis
    parameters recorded by the stage notebook), or a digest of its contents.

    Parameters
    ----------
    dataset : xarray.Dataset or path-like
    """
    from ..experiments.schema import ANALYSIS_ATTR, VOLATILE_ATTRS

    dataset = _load(dataset)
    attrs = dataset.attrs
    digest = hashlib.blake2b(digest_size=8)
    if "fingerprint" in attrs:
        digest.update(str(attrs["fingerprint"]).encode())
        digest.update(str(attrs.get(ANALYSIS_ATTR, "")).encode())
        return f"{attrs['fingerprint'][:12]}-{digest.hexdigest()[:8]}"
    for name in sorted(dataset.variables):
        variable = dataset[name]
        digest.update(name.encode() + b"\0" + str(variable.dims).encode())
        digest.update(variable.values.tobytes() if variable.dtype.kind != "O" else repr(variable.values.tolist()).encode())
    stable = {k: str(v) for k, v in attrs.items() if k not in VOLATILE_ATTRS}
    digest.update(json.dumps(stable, sort_keys=True).encode())
    return f"content-{digest.hexdigest()}"


def sweep_settings(dataset) -> dict:
    """The settings of a sweep dataset that differ from its stage's definition."""
    from ..experiments.schema import OBJECTIVE_DIM, scenario_parameters
    from ..experiments.stages import STAGES
    from ..model.scenario import Scenario

    dataset = _load(dataset)
    stage = STAGES.get(dataset.attrs.get("stage"))
    if stage is None:
        return {}
    out = {}
    seeds = [int(s) for s in dataset["seed"].values]
    if seeds != list(stage.seeds):
        out["seeds"] = len(seeds) if seeds == list(range(len(seeds))) else seeds
    for facet, coord in (("structures", "structure"), ("densities", "density"), ("lethalities", "lethality")):
        values = [v.item() if hasattr(v, "item") else v for v in dataset[coord].values]
        if values != list(getattr(stage, facet)):
            out[facet] = values
    objectives = [str(m) for m in dataset[OBJECTIVE_DIM].values]
    if objectives != list(stage.objectives):
        out["objectives"] = objectives
    defaults = Scenario(**stage.scenario).parameters()
    for key, value in scenario_parameters(dataset).items():
        if defaults.get(key) != value:
            out[key] = value
    return out


def analysis_settings(dataset) -> dict:
    """The analysis parameters a stage notebook recorded with its dataset (or {})."""
    from ..experiments.schema import ANALYSIS_ATTR

    text = _load(dataset).attrs.get(ANALYSIS_ATTR)
    return json.loads(text) if text else {}


def _shown(value) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= 80 else text[:77] + "..."


class Provenance:
    """The provenance of one page; displays as a Markdown table (plus metadata for tools)."""

    def __init__(self, notebook, parameters, datasets):
        self.notebook, self.parameters, self.datasets = notebook, parameters, datasets

    def record(self) -> dict:
        return {"notebook": self.notebook, "parameters": self.parameters,
                "datasets": {path: {"role": d["role"], "identity": d["identity"]} for path, d in self.datasets.items()}}

    def markdown(self) -> str:
        given = ", ".join(f"`{k} = {_shown(v)}`" for k, v in self.parameters.items()) or "none (all defaults)"
        lines = [f"**Page parameters that differ from the defaults:** {given}", "",
                 "| dataset | role | fingerprint | settings other than the stage's | analysis parameters |",
                 "| --- | --- | --- | --- | --- |"]
        for path, d in self.datasets.items():
            settings = ", ".join(f"{k} = {_shown(v)}" for k, v in d["settings"].items()) or "none"
            analysis = ", ".join(f"{k} = {_shown(v)}" for k, v in d["analysis"].items()) or "not recorded"
            lines.append(f"| `{path}` | {d['role']} | `{d['identity']}` | {settings} | {analysis} |")
        return "\n".join(lines)

    def _repr_mimebundle_(self, include=None, exclude=None):
        return {"text/markdown": self.markdown()}, {METADATA_KEY: self.record()}


def page_provenance(page, *, read=(), written=()) -> Provenance:
    """The provenance of a page: call it in the notebook's last cell.

    Parameters
    ----------
    page : hazardval.book.parameters.PageParameters
        What the notebook's parameter check returned.
    read, written : sequence of path-like
        The dataset files the page read / wrote, relative to the working directory (the
        book folder); each is read back, so the page records what is on disk.
    """
    datasets = {}
    for role, paths in (("read", read), ("written", written)):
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


def stale_reasons(notebook_path, book_dir) -> list:
    """Why an executed page no longer matches the datasets in ``book_dir`` (empty: it does)."""
    record = recorded(notebook_path)
    if record is None:
        return []
    reasons = []
    for path, entry in record.get("datasets", {}).items():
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
    return reasons


def stale_pages(book_dir, names) -> dict:
    """``{name: reasons}`` for the executed pages ``book_dir/<name>.ipynb`` that are stale."""
    out = {}
    for name in names:
        path = Path(book_dir) / f"{name}.ipynb"
        if path.is_file():
            reasons = stale_reasons(path, book_dir)
            if reasons:
                out[name] = reasons
    return out
