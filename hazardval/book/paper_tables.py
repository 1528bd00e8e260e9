"""The paper's Tables 1-3 in the paper's layout, made from the datasets.

* :func:`stages_table` -- Table 1 (the two stages, with the runs and the planner
  evaluations), the paper's column beside this build's for each stage;
* :func:`comparison_table` -- Tables 2 and 3: one row per method (short names, a legend
  below), per metric ours with its confidence interval, the paper's number and the
  relative error in %, the cell coloured by the size of that error.

The numbers come from :mod:`hazardval.analysis` (through its flat API); only the layout
lives here.
"""

from __future__ import annotations

import json
import re

import numpy as np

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


def _structures_named(dataset, stage) -> bool:
    """Whether the paper names the structures of ``stage`` and they are the dataset's (Stage 1: sec. 6.2)."""
    from ..paper import PAPER_SETTINGS

    names = PAPER_SETTINGS[stage]["structure_names"]
    return names is not None and sorted(names) == sorted(map(str, dataset["structure"].values))


def _structures_cell(dataset, stage) -> str:
    """This build's structures, named, and whether the paper names them."""
    from ..paper import PAPER_SETTINGS

    ours = ", ".join(map(str, dataset["structure"].values))
    named = PAPER_SETTINGS[stage]["structure_names"]
    note = "the paper names none" if named is None else f"the paper's: {', '.join(named)}"
    return f"{dataset.sizes['structure']} ({ours}; {note})"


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
    datasets = {"stage1": stage1, "stage2": stage2}
    body = []
    for row in PAPER_TABLE1["stage1"]:
        cells = [_ROW_TITLES.get(row, row)]
        for stage in ("stage1", "stage2"):
            paper, mine = PAPER_TABLE1[stage][row], ours[stage][row]
            same = mine == paper and (row != "Hazard structures" or _structures_named(datasets[stage], stage))
            cells += [paper, "same" if same else _structures_cell(datasets[stage], stage) if row == "Hazard structures"
                      else mine]
        body.append(cells)
    header = [[["", 1, 2], ["Stage 1", 2, 1], ["Stage 2", 2, 1]], ["paper", "this build", "paper", "this build"]]
    differs = ("the columns *this build* are read from the datasets this book was built from (\"same\": equal to "
               "the paper's entry); a `hazardval reproduce --quick` build runs fewer seeds, hence fewer runs and "
               "planner evaluations (one per deployment of every run).")
    return table(body, number=1, header=header, align=["left"] + ["right"] * 4, differs=differs, name="table1")


#: Short method names of Tables 2 and 3 (prefix of the display name -> abbreviation), and their legend.
SHORT_NAMES = (("Beh. risk (", "BR "), ("Beh. IG (", "BIG "), ("Risk-pen. Shannon (", "RP "),
               ("Chance Shannon (", "CC "))
SHORT_LEGEND = ("BR: Behavioral risk $J_{\\alpha,\\eta} = B_\\alpha - \\eta\\, w_\\alpha(R)$ (Eq. (11)); "
                "BIG: Behavioral information $B_\\alpha$ alone ($\\eta = 0$); "
                "RP: risk-penalized Shannon $I_{\\mathrm{S}} - \\eta R$ (Eq. (13)); "
                "CC: chance-constrained Shannon, $R \\le \\delta$ (Eq. (14)).")
#: Upper bounds of |relative error| for the cell colours (the last class is everything above).
ERROR_CLASSES = ((0.10, "err-small"), (0.25, "err-mid"), (0.50, "err-large"))


def short_name(label) -> str:
    """A method's short name in Tables 2 and 3, e.g. ``BR α=0.8, η=2`` (legend: :data:`SHORT_LEGEND`)."""
    from ..paper import display_name

    name = display_name(label)
    for prefix, short in SHORT_NAMES:
        if name.startswith(prefix) and name.endswith(")"):
            return short + name[len(prefix):-1]
    return name


def rounded(value, like=None) -> str:
    """A number rounded for people: three significant digits (of ``like``, default ``value``), at most two decimals."""
    value = float(value)
    if not np.isfinite(value):
        return "—"
    size = abs(float(value if like is None else like))
    digits = 0 if size >= 100 else 1 if size >= 10 else 2
    return f"{value:.{digits}f}"


def relative_error(ours, paper) -> float:
    """``(ours − paper) / |paper|`` (NaN when the paper's number is 0)."""
    return (float(ours) - float(paper)) / abs(float(paper)) if float(paper) != 0 else float("nan")


def error_class(error) -> str:
    """The colour class of a cell with this relative error (:data:`ERROR_CLASSES`)."""
    if not np.isfinite(error):
        return ""
    for bound, name in ERROR_CLASSES:
        if abs(error) <= bound:
            return name
    return "err-huge"


def comparison_cells(comparison):
    """Tables 2 and 3 as cells: ``{short name: {metric: (ours [CI], paper, relative error)}}``.

    Parameters
    ----------
    comparison : pandas.DataFrame
        :func:`hazardval.analysis.compare_with_paper` output.

    Returns
    -------
    dict
        Per method (short name, in the table's order) and metric: the text ``ours [low, high]``,
        the paper's number as text and the relative error (a float).
    """
    from ..paper import PAPER_COLUMNS

    cells = {}
    for label in comparison.index:
        row = {}
        for metric in PAPER_COLUMNS:
            part = comparison.loc[label, metric]
            ours = part["ours"]
            row[metric] = (f"{rounded(ours)} [{rounded(part['low'], ours)}, {rounded(part['high'], ours)}]",
                           rounded(part["paper"]), relative_error(part["ours"], part["paper"]))
        cells[short_name(label)] = row
    return cells


def departures_note(departures) -> str:
    """The note beside Table 2 or 3 when this build's settings are not the paper's, e.g. "the
    paper's numbers are for density 0.10; this build ran 0.20" (empty when they match)."""
    if not departures:
        return ""
    paper = " and ".join(f"{d['setting']} {d['paper']}" for d in departures)
    if len(departures) == 1:
        ours = departures[0]["ours"]
    else:
        ours = " and ".join(f"{d['setting']} {d['ours']}" for d in departures)
    return (f"the paper's numbers are for {paper}; this build ran {ours}, so the relative errors are not shown "
            "(they compare like with like only at the paper's settings)")


def comparison_table(comparison, *, number, confidence=0.95, dataset=None, n_boot=None):
    """Table 2 or 3, compact, from :func:`hazardval.analysis.compare_with_paper`.

    Parameters
    ----------
    comparison : pandas.DataFrame
        ``compare_with_paper(dataset, ...)``: columns ``(metric, paper|ours|low|high|delta)``.
    number : {2, 3}
        The paper's table.
    confidence : float
        Level of the intervals (for the caption).
    dataset : xarray.Dataset, optional
        The sweep the comparison comes from: when it departs from the settings the paper states
        (:func:`hazardval.analysis.departures_from_paper`), a note beside the table says so and the
        relative errors are left out.
    n_boot : int, optional
        Resamples of the intervals (stated beside the table).

    Returns
    -------
    hazardval.book.figures.BookOutput
        One row per method (short names, legend below); per metric one cell: ours with its
        interval on one line, the paper's number and the relative error in % below, the
        cell coloured by the size of that error.
    """
    from ..analysis import departures_from_paper
    from ..paper import COLUMN_TITLES, PAPER_COLUMNS

    departures = departures_from_paper(dataset) if dataset is not None else []
    header = [["Method"] + [COLUMN_TITLES[m] for m in PAPER_COLUMNS]]
    body, errors = [], []
    for name, row in comparison_cells(comparison).items():
        cells = [name]
        for metric in PAPER_COLUMNS:
            ours, paper, error = row[metric]
            if departures:
                cells.append({"text": f"{ours}\npaper {paper}", "class": "compare"})
                continue
            errors.append(error)
            shown = f"{error:+.0%}" if np.isfinite(error) else "—"
            cells.append({"text": f"{ours}\npaper {paper} · {shown}", "class": f"compare {error_class(error)}"})
        body.append(cells)
    within = "structure" if number == 2 else "scenario"
    intervals = (f"{confidence:.0%} percentile-bootstrap intervals ({int(n_boot):,} resamples, each resampling the "
                 f"seeds within every {within})" if n_boot else "stratified percentile-bootstrap intervals")
    if departures:
        notes = (f"Each cell: ours [{confidence:.0%} CI] over the paper's number. {SHORT_LEGEND}")
        differs = f"**{departures_note(departures)}.** Our means over all runs with {intervals}."
    else:
        finite = np.abs(np.array([e for e in errors if np.isfinite(e)]))
        bands = ", ".join(f"≤ {bound:.0%}" for bound, _ in ERROR_CLASSES)
        notes = (f"Each cell: ours [{confidence:.0%} CI] over *paper · relative error* (ours − paper) / |paper|; "
                 f"colour by |relative error| ({bands}, more). Median |relative error| "
                 f"{np.median(finite):.0%} over {finite.size} cells; {int((finite <= 0.10).sum())} within 10%.\n\n"
                 f"{SHORT_LEGEND}")
        differs = (f"our means over all runs with {intervals} beside the paper's numbers (the paper reports means "
                   "only).")
    return table(body, number=number, header=header, align=["left"] + ["right"] * len(PAPER_COLUMNS), notes=notes,
                 differs=differs, name=f"table{number}", classes="compare-table")


#: The paper's formulas as Table C1 quotes them in plain text, and as math (MyST ``$...$``).
_FORMULAS = (
    ("ζ = (x_t, x_{t+1}, …, x_{t+H}) ∈ Ω_H(x_t)", r"$\zeta = (x_t, x_{t+1}, \ldots, x_{t+H}) \in \Omega_H(x_t)$"),
    ("V(ζ) ⊆ C", r"$V(\zeta) \subseteq \mathcal{C}$"),
    ("ζ* ∈ argmax_{ζ ∈ Ω_H(x_t)} I_S(ζ; b_t) s.t. R(ζ; b_t) ≤ δ",
     r"$\zeta^* \in \operatorname*{arg\,max}_{\zeta \in \Omega_H(x_t)} I_{\mathrm{S}}(\zeta; b_t)$ s.t. "
     r"$R(\zeta; b_t) \le \delta$"),
    ("b_t(c) = Pr(Z_c = 1 | h_t)", r"$b_t(c) = \Pr(Z_c = 1 \mid h_t)$"),
    ("round(density · n²)", r"$\mathrm{round}(\text{density} \cdot n^2)$"),
    ("R_fail", r"$R_{\mathrm{fail}}$"),
    ("b₀·l", r"$b_0 \cdot l$"),
    ("b·l", r"$b \cdot l$"),
)
_SUBSCRIPT = re.compile(r"(?<![\w$\\])([A-Za-zζΩ])_([A-Za-z0-9])(?![\w])")


def formulas_as_math(text: str) -> str:
    """Plain-text formulas of the readings (``Ω_H(x_t)``, ``R_fail``, ``x_t``) as MyST math."""
    for plain, math in _FORMULAS:
        text = text.replace(plain, math)
    # A single symbol with a one-letter subscript outside the math already set (x_t, h_t).
    parts = re.split(r"(\$[^$]*\$)", text)
    return "".join(p if p.startswith("$") else _SUBSCRIPT.sub(lambda m: f"${m.group(1)}_{m.group(2)}$", p)
                   for p in parts)


def readings_cells(readings):
    """Table C1 in two columns: the setting (its name, values, whether the search varies it, its
    value under each profile) and the words (the paper's, quoted, and what they leave open).

    Parameters
    ----------
    readings : pandas.DataFrame
        :func:`hazardval.study.readings.readings_table` (indexed by setting).

    Returns
    -------
    tuple
        ``(header, body)`` for :func:`hazardval.book.figures.table`; formulas are math.
    """
    fixed = ("the paper's words", "left open (our words)", "values", "searched")
    profiles = [c for c in readings.columns if c not in fixed]
    body = []
    for name, row in readings.iterrows():
        setting = [f"**{name}**", f"values: {row['values']}", f"searched: {row['searched']}"]
        setting += [f"{profile}: {row[profile]}" for profile in profiles]
        words = [f"*The paper:* {formulas_as_math(str(row['the paper' + chr(39) + 's words']))}",
                 f"*Left open:* {formulas_as_math(str(row['left open (our words)']))}"]
        body.append(["\n".join(setting), "\n".join(words)])
    return [["setting", "the paper's words, and what they leave open"]], body
