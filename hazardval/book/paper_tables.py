"""The paper's Tables 1-3 in the paper's layout, made from the datasets.

* :func:`stages_table` -- Table 1 (the two stages, with the runs and the planner
  evaluations), the paper's column beside this build's for each stage;
* :func:`comparison_table` -- Tables 2 and 3 in the paper's wide layout: one row per
  method, per metric the paper's number, ours with its confidence interval and a flag
  where the paper's number lies outside our interval.

The numbers come from :mod:`hazardval.analysis` (through its flat API); only the layout
lives here.
"""

from __future__ import annotations

import json

from .figures import table

#: The paper's Table 1 as printed (rows in its order).
PAPER_TABLE1 = {
    "stage1": {"Purpose": "Core frontier analysis", "Grid size": "15×15", "Hazard structures": "2",
               "Densities": "0.10", "Lethality": "0.70", "Sensor p_TP": "0.90", "Sensor p_FP": "0.05",
               "Malfunction rate": "0.05", "Seeds": "100", "Deployments": "40",
               "Scenario–method–seed runs": "13,600", "Planner evaluations": "544,000"},
    "stage2": {"Purpose": "Robustness", "Grid size": "15×15", "Hazard structures": "4",
               "Densities": "0.05, 0.10, 0.20", "Lethality": "0.5, 0.7, 0.9", "Sensor p_TP": "0.90",
               "Sensor p_FP": "0.05", "Malfunction rate": "0.05", "Seeds": "50", "Deployments": "40",
               "Scenario–method–seed runs": "36,000", "Planner evaluations": "1,440,000"},
}

#: Where a row of Table 1 is not a plain count, its symbol in the book's text.
_ROW_TITLES = {"Sensor p_TP": "Sensor $p_{\\mathrm{TP}}$", "Sensor p_FP": "Sensor $p_{\\mathrm{FP}}$"}


def _values(values, digits):
    return ", ".join(f"{float(v):.{digits}f}" for v in values)


def stage_design(dataset) -> dict:
    """This build's column of Table 1 for one sweep dataset.

    Parameters
    ----------
    dataset : xarray.Dataset
        A Stage 1 or Stage 2 sweep (:func:`hazardval.experiments.run_stage`).

    Returns
    -------
    dict
        Row title -> text, in the rows of :data:`PAPER_TABLE1`. Runs are scenarios ×
        methods × seeds; the planner is evaluated once per deployment of every run.
    """
    from ..analysis import dataset_summary

    params = json.loads(dataset.attrs["scenario_parameters"])
    size = dataset_summary({"d": dataset})["d"]
    runs, deployments = int(size["runs"]), int(size["deployments per run"])
    purpose = PAPER_TABLE1.get(dataset.attrs.get("stage"), {}).get("Purpose", "")
    n = int(params["grid_size"])
    return {
        "Purpose": purpose,
        "Grid size": f"{n}×{n}",
        "Hazard structures": str(dataset.sizes["structure"]),
        "Densities": _values(dataset["density"].values, 2),
        "Lethality": _values(dataset["lethality"].values, 2 if dataset.sizes["lethality"] == 1 else 1),
        "Sensor p_TP": f"{float(params['p_tp']):.2f}",
        "Sensor p_FP": f"{float(params['p_fp']):.2f}",
        "Malfunction rate": f"{float(params['malfunction']):.2f}",
        "Seeds": str(dataset.sizes["seed"]),
        "Deployments": str(deployments),
        "Scenario–method–seed runs": f"{runs:,}",
        "Planner evaluations": f"{runs * deployments:,}",
    }


def stages_table(stage1, stage2):
    """Table 1: the paper's stages beside this build's (a :func:`hazardval.book.figures.table`).

    Parameters
    ----------
    stage1, stage2 : xarray.Dataset
        The two sweep datasets.

    Returns
    -------
    hazardval.book.figures.BookOutput
    """
    ours = {"stage1": stage_design(stage1), "stage2": stage_design(stage2)}
    body = []
    for row in PAPER_TABLE1["stage1"]:
        cells = [_ROW_TITLES.get(row, row)]
        for stage in ("stage1", "stage2"):
            paper, mine = PAPER_TABLE1[stage][row], ours[stage][row]
            cells += [paper, mine if mine != paper else "same"]
        body.append(cells)
    header = [[["", 1, 2], ["Stage 1", 2, 1], ["Stage 2", 2, 1]], ["paper", "this build", "paper", "this build"]]
    differs = ("the columns *this build* are read from the datasets this book was built from (\"same\": equal to "
               "the paper's entry); a `hazardval reproduce --quick` build runs fewer seeds, hence fewer runs and "
               "planner evaluations (one per deployment of every run).")
    return table(body, number=1, header=header, align=["left"] + ["right"] * 4, differs=differs)


def _flag(paper, low, high):
    return "" if low <= paper <= high else "**no**"


def comparison_table(comparison, *, number, confidence=0.95, digits=2):
    """Table 2 or 3 in the paper's wide layout, from :func:`hazardval.analysis.compare_with_paper`.

    Parameters
    ----------
    comparison : pandas.DataFrame
        ``compare_with_paper(dataset, ...)``: columns ``(metric, paper|ours|low|high|delta)``.
    number : {2, 3}
        The paper's table.
    confidence : float
        Level of the intervals (for the header).
    digits : int
        Decimals shown.

    Returns
    -------
    hazardval.book.figures.BookOutput
        One row per method; per metric three columns: the paper's number, ours with its
        interval, and *in CI* ("no" where the paper's number lies outside our interval).
    """
    from ..analysis import COLUMN_TITLES, PAPER_COLUMNS, display_name

    header = [[["Method", 1, 2]] + [[COLUMN_TITLES[m], 3, 1] for m in PAPER_COLUMNS],
              [cell for _ in PAPER_COLUMNS for cell in ("paper", f"ours [{confidence:.0%} CI]", "in CI")]]
    body, outside, total = [], 0, 0
    for label in comparison.index:
        cells = [display_name(label)]
        for metric in PAPER_COLUMNS:
            part = comparison.loc[label, metric]
            flag = _flag(part["paper"], part["low"], part["high"])
            outside += bool(flag)
            total += 1
            cells += [f"{part['paper']:.{digits}f}",
                      f"{part['ours']:.{digits}f} [{part['low']:.{digits}f}, {part['high']:.{digits}f}]", flag]
        body.append(cells)
    align = ["left"] + ["right", "right", "center"] * len(PAPER_COLUMNS)
    notes = (f"*in CI*: **no** where the paper's number lies outside our {confidence:.0%} interval "
             f"({outside} of {total} cells).")
    return table(body, number=number, header=header, align=align, notes=notes,
                 differs="our means over all runs with stratified percentile-bootstrap intervals beside the paper's "
                         "numbers (the paper reports means only).")
