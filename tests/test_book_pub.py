"""The book as publication material: the paper's numbering, static figures, wide tables, citation.

The paper's numbers and captions are checked against the manuscript itself
(``shared/paper/paper.tex`` beside the repository, skipped where it is absent), the
BibTeX against ``CITATION.cff`` read independently and against the manuscript's title and
authors, the Table 2/3 flags against a direct restatement of "outside the interval".
"""

from __future__ import annotations

import json

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from hazardval.errors import HazardvalError
from hazardval.book import figures, paper_numbering as paper
from hazardval.book.citation import bibtex_entries, load_citation

REPO = Path(__file__).resolve().parents[1]
PAPER_CANDIDATES = (REPO.parent / "shared" / "paper" / "paper.tex", Path("/work/shared/paper/paper.tex"))


@pytest.fixture(scope="module")
def manuscript():
    for path in PAPER_CANDIDATES:
        if path.is_file():
            return path.read_text(encoding="utf-8")
    pytest.skip("the manuscript (shared/paper/paper.tex) is not beside the repository")


def _latex_text(latex):
    """The manuscript's caption as the book writes it: inline math as $...$, plain spaces."""
    text = re.sub(r"\\\((.*?)\\\)", r"$\1$", latex)
    text = text.replace("~", " ").replace("{", "").replace("}", "")
    return re.sub(r"\s+", " ", text).strip()


def _book_text(text):
    return re.sub(r"\s+", " ", text.replace("{", "").replace("}", "")).strip()


def _float_captions(tex, environment):
    """``{label: caption}`` of every ``figure``/``table`` environment, in document order."""
    found = {}
    for body in re.findall(rf"\\begin{{{environment}}}(.*?)\\end{{{environment}}}", tex, flags=re.S):
        # The float's own caption is the last one (sub-figures come first).
        captions = re.findall(r"\\caption\{((?:[^{}]|\{(?:[^{}]|\{[^{}]*\})*\})*)\}", body)
        labels = re.findall(r"\\label\{([^}]*)\}", body)
        found[labels[-1]] = captions[-1]
    return found


def test_figure_numbers_and_captions_are_the_papers(manuscript):
    captions = _float_captions(manuscript, "figure")
    assert list(captions) == [paper.FIGURES[n].label for n in sorted(paper.FIGURES)]
    for number, item in paper.FIGURES.items():
        assert _book_text(item.full_caption()) == _latex_text(captions[item.label]), number


def test_table_numbers_and_captions_are_the_papers(manuscript):
    captions = _float_captions(manuscript, "table")
    assert list(captions) == [paper.TABLES[n].label for n in sorted(paper.TABLES)]
    for number, item in paper.TABLES.items():
        assert _book_text(item.caption) == _latex_text(captions[item.label]), number


def test_equation_numbers_are_the_papers(manuscript):
    # Numbered displays in order: equation (not equation*) and each line of an align.
    body = manuscript[manuscript.index("\\begin{document}"):]
    numbered = []
    for env, content in re.findall(r"\\begin\{(equation|align)\}(.*?)\\end\{\1\}", body, flags=re.S):
        lines = content.split("\\\\") if env == "align" else [content]
        for line in lines:
            label = re.search(r"\\label\{eq:([^}]*)\}", line)
            numbered.append(label.group(1) if label else None)
    assert len(numbered) == max(paper.EQUATIONS.values()) == 20
    for label, number in paper.EQUATIONS.items():
        if numbered[number - 1] is not None:
            assert numbered[number - 1] == label, (label, number)
        else:  # the paper's two unlabelled equations: the path set and the scalarised objective
            assert label in ("path_set", "scalarised_objective")


def test_panel_labels_are_in_the_paper(manuscript):
    for item in paper.FIGURES.values():
        for label in item.panel_labels.values():
            assert f"\\label{{{label}}}" in manuscript


def test_cite_replaces_latex_labels_by_numbers():
    assert paper.cite("sec. 7.1, fig. stage1_pareto") == "sec. 7.1, Fig. 5(a)"
    assert paper.cite("regimes shown in fig. alpha_eta_efficiency") == "regimes shown in Fig. 5(b)"
    assert paper.cite("Regimes (fig. alpha_eta_efficiency)") == "Regimes (Fig. 5(b))"
    assert paper.cite("fig. theory_geometry (b)") == "Fig. 3(b)"
    assert paper.cite("(eq. eta_star)") == "(Eq. (17))"
    assert paper.cite("sec. 7.2, fig. stage2_nondominated") == "sec. 7.2, Fig. 6"
    assert paper.cite("fig. no_such_label") == "fig. no_such_label"


def test_item_names_and_bad_numbers():
    assert paper.figure_item(1).name("a, c") == "Fig. 1(a, c)"
    assert paper.table_item(2).name() == "Table 2"
    with pytest.raises(HazardvalError, match="figure number must be one of 1, 2, 3, 4, 5, 6; got 7"):
        paper.figure_item(7)
    with pytest.raises(HazardvalError, match="panel must be one of a, b for Fig. 5; got 'c'"):
        paper.figure_item(5).name("c")


# --- citation ----------------------------------------------------------------------------


def test_citation_file_has_version_date_and_the_paper_as_preferred_citation():
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    pyproject = (REPO / "pyproject.toml").read_text()
    assert f'version = "{cff["version"]}"' in pyproject
    assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", str(cff["date-released"]))
    assert cff["preferred-citation"]["title"].startswith("When Information is Worth the Risk")


def test_bibtex_entries_follow_the_citation_file(manuscript):
    from pybtex.database import parse_string

    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    entries = bibtex_entries(load_citation(REPO / "CITATION.cff"))
    paper_entry = next(iter(parse_string(entries["paper"], "bibtex").entries.values()))
    software = next(iter(parse_string(entries["software"], "bibtex").entries.values()))
    # The paper: the manuscript's own title and authors, in its order.
    title = re.search(r"\\title\{(.*?)\}", manuscript, flags=re.S).group(1).replace("\\\\", " ")
    assert paper_entry.type == "unpublished"
    assert paper_entry.fields["title"].strip("{}") == re.sub(r"\s+", " ", title).strip()
    authors = re.search(r"\\author\{(.*?)\}\s*\\authorrunning", manuscript, flags=re.S).group(1)
    names = [re.sub(r"\\inst\{[^}]*\}|\\and", "", a).strip() for a in authors.split("\\and")]
    assert [str(p) for p in paper_entry.persons["author"]] == [
        f"{n.split()[-1]}, {' '.join(n.split()[:-1])}" for n in names]
    assert paper_entry.fields["note"]
    # The software: version and release date of the file.
    assert software.type == "software"
    assert software.fields["version"] == cff["version"]
    assert software.fields["date"] == str(cff["date-released"])
    assert software.fields["year"] == str(cff["date-released"])[:4]
    assert [str(p) for p in software.persons["author"]] == [
        f"{{{a['name']}}}" if "name" in a else f"{a['family-names']}, {a['given-names']}" for a in cff["authors"]]


def test_cite_page_takes_its_bibtex_from_the_citation_file():
    page = (REPO / "book" / "cite.md").read_text()
    assert "```{hazardval-bibtex} paper" in page and "```{hazardval-bibtex} software" in page
    assert "@unpublished" not in page and "@software" not in page  # generated, never typed in


def test_citation_errors_are_one_line(tmp_path):
    with pytest.raises(HazardvalError, match="citation file must exist"):
        load_citation(tmp_path / "missing.cff")
    (tmp_path / "CITATION.cff").write_text("title: x\n")
    with pytest.raises(HazardvalError, match="must have a preferred-citation"):
        bibtex_entries(load_citation(tmp_path / "CITATION.cff"))


# --- figures and tables ------------------------------------------------------------------


def _chart():
    import altair as alt

    frame = pd.DataFrame({"x": [0.0, 1.0, 2.0], "y": [1.0, 0.0, 2.0]})
    return alt.Chart(frame).mark_point().encode(x="x:Q", y="y:Q").properties(width=300, height=200)


def test_figure_exports_svg_and_png_beside_the_dataset(tmp_path):
    out = figures.figure(_chart(), "fig2", number=2, differs="a test.", dataset="data/theory.nc",
                         notebook="01_theory", data_dir=tmp_path / "data")
    svg, png = tmp_path / "data" / "fig2.svg", tmp_path / "data" / "fig2.png"
    assert svg.read_text().lstrip().startswith("<svg") and png.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    assert sorted(p.name for p in (tmp_path / "data").iterdir()) == ["fig2.png", "fig2.svg"]  # no temporary files
    text = out._repr_mimebundle_()["text/markdown"]
    assert "**Fig. 2.** " + paper.FIGURES[2].caption in text
    assert "*Here:* a test." in text
    for link in ("fig2.svg>`", "fig2.png>`", "<data/theory.nc>`", "<01_theory.ipynb>`"):
        assert link in text
    assert "fig2.*\n" in text and ":class: hazardval-static" in text  # the static fallback
    assert "hazardval-chart-fig2" in text  # the live chart


def test_figure_without_number_needs_a_caption(tmp_path):
    with pytest.raises(HazardvalError, match="caption must be given"):
        figures.figure(_chart(), "x", data_dir=tmp_path)


def _comparison(paper_values, means, half):
    from hazardval.paper import PAPER_COLUMNS

    rows = {}
    for label, p, m in zip(("shannon", "risk_penalized(eta=2)"), paper_values, means):
        row = {}
        for metric in PAPER_COLUMNS:
            row[(metric, "ours")], row[(metric, "paper")] = m, p
            row[(metric, "low")], row[(metric, "high")] = m - half, m + half
            row[(metric, "delta")] = m - p
        rows[label] = row
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.columns = pd.MultiIndex.from_tuples(table.columns)
    return table


def test_tables_two_and_three_show_ours_the_paper_and_the_relative_error():
    import json

    from hazardval.book.paper_tables import comparison_table

    # Shannon: ours 10.5 against the paper's 10: +5%; risk-penalized: 13 against 10: +30%.
    out = comparison_table(_comparison((10.0, 10.0), (10.5, 13.0), 1.0), number=2)
    text = out._repr_mimebundle_()["text/markdown"]
    spec = json.loads(re.search(r"\{\"header\".*\}", text).group(0))
    assert spec["header"] == [["Method", "Entropy", "Hazard risk", "Total risk", "Losses", "Hazard loss",
                               "Malf. loss"]]
    assert [row[0] for row in spec["body"]] == ["Shannon", "RP η=2"]  # short names, legend below
    shannon, penalized = spec["body"][0][1], spec["body"][1][1]
    assert shannon["text"] == "10.5 [9.5, 11.5]\npaper 10.0 · +5%" and "err-small" in shannon["class"]
    assert penalized["text"] == "13.0 [12.0, 14.0]\npaper 10.0 · +30%" and "err-large" in penalized["class"]
    assert "RP: risk-penalized Shannon" in text and text.startswith("**Table 2.** Stage 1 aggregate results.")
    assert out.item["kind"] == "table" and out.item["body"] == spec["body"]  # the PDF's copy


def test_table_one_counts_planner_evaluations_per_deployment():
    from hazardval.book.paper_tables import PAPER_TABLE1

    for stage, (runs, evaluations) in {"stage1": (13_600, 544_000), "stage2": (36_000, 1_440_000)}.items():
        row = PAPER_TABLE1[stage]
        assert int(row["Scenario–method–seed runs"].replace(",", "")) == runs
        assert int(row["Planner evaluations"].replace(",", "")) == evaluations == runs * int(row["Deployments"])


def test_stage_design_is_read_from_the_dataset(tmp_path):
    from hazardval.book.paper_tables import stage_design
    from hazardval.experiments import run_stage

    data = run_stage("stage1", data_dir=tmp_path, seeds=2, structures=["clustered"], objectives=["shannon"],
                     workers=1)
    design = stage_design(data)
    # 1 structure x 1 density x 1 lethality x 1 method x 2 seeds, 40 deployments each.
    assert design["Scenario–method–seed runs"] == "2" and design["Planner evaluations"] == "80"
    assert design["Seeds"] == "2" and design["Hazard structures"] == "1" and design["Grid size"] == "15×15"


def test_charts_declare_how_they_fit():
    from hazardval.book import charts

    chart = charts.valuation_layers_chart()
    fit = chart.to_dict()["usermeta"]["hazardval_fit"]
    assert fit["mode"] == "single" and fit["width"] == 520
    grid = charts.fit_grid([_chart(), _chart(), _chart()], panel=250, height=200, columns=(3, 2, 1), overhead=50)
    spec = grid.to_dict()
    # Laid out for the desktop width: 3 x (250 + 50) + 2 x 20 = 940 > 800, so two columns.
    assert spec["columns"] == 2 and spec["usermeta"]["hazardval_fit"]["columns"] == [3, 2, 1]
    assert all(p["width"] == 250 for p in spec["concat"])
    assert np.isclose(charts._columns_that_fit((3, 2, 1), 250, 50, 20, 940), 3)


def test_table_1_says_same_for_structures_only_where_the_paper_names_them():
    import json as _json

    from hazardval.book.paper_tables import stages_table
    from test_analysis import make

    stage1 = make({"shannon": {}}, structures=("clustered", "frontier"), seeds=2)
    stage2 = make({"shannon": {}}, structures=("clustered", "frontier", "uniform", "gradient"), seeds=2,
                  stage="stage2")
    markdown = stages_table(stage1, stage2).markdown
    body = _json.loads(next(line for line in markdown.splitlines() if line.startswith('{"header"')))["body"]
    row = next(r for r in body if r[0] == "Hazard structures")
    # Sec. 6.2 names Stage 1's two (clustered, frontier); the paper names none of Stage 2's four.
    assert row == ["Hazard structures", "2", "same", "4",
                   "4 (clustered, frontier, uniform, gradient; the paper names none)"]


def test_a_table_with_a_two_level_index_shows_its_rows_as_read_not_as_tuples():
    frame = pd.DataFrame({"within": ["4 of 6", "1 of 6"]}, index=pd.MultiIndex.from_tuples(
        [("Table 2", "Shannon"), ("Table 3", "Risk-pen. Shannon (η=2)")], names=["table", "row"]))
    item = figures.table(frame, caption="A test table.").item
    # what the HTML table and the PDF both draw from
    assert [row[0] for row in item["body"]] == ["Table 2 · Shannon", "Table 3 · Risk-pen. Shannon (η=2)"]
    assert item["header"][0][0] == "table · row"
    shown = figures.table(frame, caption="A test table.")
    assert "('" not in json.dumps(item, ensure_ascii=False) and "('" not in shown.markdown + shown.text
