"""Sentences of the book that state a result, computed from the table they describe.

A page that says which path an objective picks, or how many planned cells a robot
observed, takes the sentence from here, so that a rerun on other settings cannot leave
text that contradicts its own figure or table. Each function returns MyST Markdown (a
:class:`hazardval.book.figures.BookOutput` via :func:`statement`).
"""

from __future__ import annotations

#: CSS class of a computed sentence in the HTML (the browser tests compare it with its table).
SENTENCE_CLASS = "hazardval-computed"


def statement(markdown: str):
    """A computed sentence as a notebook output (a paragraph marked :data:`SENTENCE_CLASS` in HTML)."""
    from .figures import BookOutput

    return BookOutput(f":::{{container}} {SENTENCE_CLASS}\n{markdown}\n:::\n", markdown)


def _name(label):
    from ..analysis import display_name

    return display_name(label)


def decision_sentence(top) -> str:
    """Which path each objective picks at one decision, against Shannon's.

    Parameters
    ----------
    top : pandas.DataFrame
        :func:`hazardval.analysis.theory.top_paths` (columns ``objective``, ``rank``, ``path``,
        ``information``, ``shannon_information``, ``failure_risk``); its rank-1 rows are the choices.

    Returns
    -------
    str
        E.g. "Shannon picks path 400 (Iₛ = 2.15 nats, R = 0.88). Risk-pen. Shannon (η=2) picks the same
        path. ... 1 of the 3 other objectives picks a path of lower risk R than Shannon's."
    """
    chosen = top[top["rank"] == 1].drop_duplicates("objective")
    rows = list(chosen.itertuples(index=False))
    if not rows:
        return ""
    reference = next((r for r in rows if str(r.objective).startswith("shannon")), rows[0])
    parts = [f"{_name(reference.objective)} picks path {reference.path} ($I_{{\\mathrm{{S}}}}$ = "
             f"{reference.shannon_information:.2f} nats, $R$ = {reference.failure_risk:.2f})."]
    safer = 0
    others = [r for r in rows if r is not reference]
    for r in others:
        if r.path == reference.path:
            parts.append(f"{_name(r.objective)} picks the same path.")
            continue
        lower = r.failure_risk < reference.failure_risk
        safer += lower
        parts.append(f"{_name(r.objective)} picks path {r.path} ($I_{{\\mathrm{{S}}}}$ = "
                     f"{r.shannon_information:.2f}, $R$ = {r.failure_risk:.2f}).")
    noun = "objective picks" if safer == 1 else "objectives pick"
    parts.append(f"At this decision {safer} of the {len(others)} other {noun} a path of lower risk than "
                 f"{_name(reference.objective)}'s.")
    return " ".join(parts)


def case_study_sentence(dataset) -> str:
    """What happened to each plan of the case study, from its dataset (k/n observations and the outcome).

    Parameters
    ----------
    dataset : xarray.Dataset
        :meth:`hazardval.analysis.casestudy.CaseStudy.to_dataset`.

    Returns
    -------
    str
        E.g. "Shannon observed 1/8 planned cells (lost to a hazard); Beh. risk (α=0.8, η=2) observed 8/8."
    """
    dim = "objective" if "objective" in dataset.dims else dataset["planned_risk"].dims[0]
    parts = []
    for label in dataset[dim].values:
        d = dataset.sel({dim: label})
        cause = str(d["failure_cause"].values)
        outcome = "" if cause == "none" else f" (lost: {cause})"
        parts.append(f"{_name(str(label))} observed {int(d['observed'])}/{int(d['planned_observations'])} "
                     f"planned cells{outcome}")
    return "In this build " + "; ".join(parts) + "."
