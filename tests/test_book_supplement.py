"""The PDF supplement's pieces and the book's computed text, without building the book (everyday tier).

LaTeX to Typst math (Eqs. (8) and (14) with their subscript under arg max), Markdown to
Typst, tables that fit the page at >= 8 pt, interaction words left out of the PDF, a real
Typst compile of a small generated document read back with pypdf, the one-line summary of
a parameters cell, and the sentences computed from their tables.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

from hazardval.book import pdf, sentences, typst_markup
from hazardval.book.sphinx_ext import settings_summary

EQ8 = r"\zeta^* \in \operatorname*{arg\,max}_{\zeta \in \Omega_H(x_t)} J(\zeta; b_t). \tag{8}"
EQ14 = (r"\zeta^* \in \operatorname*{arg\,max}_{\zeta \in \Omega_H(x_t)} I_{\mathrm{S}}(\zeta; b_t) \quad \text{s.t.} "
        r"\quad R(\zeta; b_t) \le \delta. \tag{14}")


def test_arg_max_takes_its_subscript_below_and_no_stray_star():
    for latex in (EQ8, EQ14):
        block = typst_markup.display_equation(latex)
        math = re.search(r"\$ (.*) \$", block).group(1)
        assert math.startswith('zeta^(*) in op("arg max", limits: #true)_(zeta in Omega_(H) ( x_(t) ))')
        assert "* op" not in math and "*op" not in math
    assert typst_markup.display_equation(EQ8).endswith("[(8)])\n")  # the paper's number


@pytest.mark.parametrize("latex, typst", [
    (r"\frac{a}{b}", "frac(a, b)"),
    (r"H_{\mathrm{S}}(q)", "H_(upright(S)) ( q )"),
    (r"p_{\mathrm{TP}}", 'p_(upright("TP"))'),
    (r"\mathbb{E}_{Y \sim p}", "bb(E)_(Y tilde.op p)"),
    (r"\tilde q_\alpha", "tilde(q)_(alpha)"),
    (r"10^{-12}", "10^(- 12)"),
    (r"\sum_{c \in \mathcal{V}(\zeta)} b_t(c)", "sum_(c in cal(V) ( zeta )) b_(t) ( c )"),
])
def test_latex_math_to_typst(latex, typst):
    assert typst_markup.latex_math(latex) == typst


def test_unknown_latex_is_refused_not_dropped():
    with pytest.raises(typst_markup.UnsupportedMath, match="frobnicate"):
        typst_markup.latex_math(r"\frobnicate{x}")
    assert typst_markup.inline(r"$\frobnicate x$") == "\\\\frobnicate x"  # shown as text instead


def test_markdown_blocks_leave_out_code_directives_and_labels():
    text = "(label)=\n# Title\n\nSome *text* with `code`.\n\n```python\nimport x\n```\n\n:::{note}\nhidden\n:::\n\n- a\n- b\n"
    out = typst_markup.blocks(text)
    assert out[0] == "= Title\n" and "#emph[text]" in out[1] and '#raw("code")' in out[1]
    assert not any("import" in b or "hidden" in b for b in out)
    assert out[-1] == "- a\n- b\n"


def test_markdown_blocks_follow_commonmark_lists_and_fences():
    # A lazy continuation line stays in its item, a numbered list is numbered, and a directive whose
    # fence holds no newline (a lead paragraph) is left out: as the HTML page shows them.
    text = "- a\nruns on\n- b\n\n1. x\n2. y\n\n```{hazardval-headline}\n```\n\n> quoted *q*\n"
    assert typst_markup.blocks(text) == ["- a runs on\n- b\n", "+ x\n+ y\n", "quoted #emph[q]\n"]


def test_interaction_sentences_are_left_out_of_the_pdf():
    text = "Means over all runs. Hover for the numbers, click a legend entry. The frontier is dashed."
    assert pdf.without_interaction(text) == "Means over all runs. The frontier is dashed."
    assert pdf.without_interaction("No controls here.") == "No controls here."


def test_wide_tables_get_a_landscape_page_and_keep_8_pt():
    narrow = {"header": [["a", "b"]], "body": [["1", "2"]]}
    source, landscape = pdf.table_source(narrow)
    assert not landscape and "size: 9pt" in source
    wide = {"header": [["m"] + [f"metric {k}" for k in range(6)]],
            "body": [["BR α=0.8, η=2"] + ["12.34 [11.91, 12.80]\npaper 10.00 · +23%"] * 6] * 4}
    source, landscape = pdf.table_source(wide)
    # 8 pt on a portrait page (a landscape page of one table would stand nearly empty), the columns
    # sharing the text width in proportion to their text, so that the cells wrap.
    assert "size: 8pt" in source and not landscape and "13fr, 20fr" in source
    grid = {"header": [["claim"] + [f"reading_{k}=value" for k in range(12)]], "body": [["a_claim"] + ["✓"] * 12] * 3}
    source, landscape = pdf.table_source(grid)
    assert not landscape and "rotate(-90deg" in source and 'fill: rgb("#e5f5e0")' in source  # upright headers
    too_wide = {"header": [[f"c{k}" for k in range(9)]], "body": [["a long cell with many words in it"] * 9]}
    source, landscape = pdf.table_source(too_wide)
    assert landscape and "fr" in source  # a landscape page, columns that wrap


def test_a_narrow_column_keeps_its_longest_word_whole(tmp_path):
    # A claims table: long criteria and a short verdict column. Shared in proportion to the longest lines
    # alone, the verdict column was narrower than "undecidable", which Typst then hyphenated.
    typst = pytest.importorskip("typst")
    from pypdf import PdfReader

    long = "the Behavioral family reduces hazard risk by at least 10% against Shannon in most scenarios"
    table = {"header": [["claim", "criterion", "evidence", "verdict"]],
             "body": [["claim 1", long, long + " (bootstrap interval, permutation p-value)", "undecidable"],
                      ["claim 2", long, long, "holds"]]}
    source, landscape = pdf.table_source(table)
    assert not landscape and "auto" not in source  # the text does not fit: the columns share the width
    document = tmp_path / "table.typ"
    document.write_text('#set page(paper: "a4", margin: 2cm)\n#set text(lang: "en")\n#set par(justify: true)\n'
                        + source, encoding="utf-8")
    typst.compile(str(document), output=str(tmp_path / "table.pdf"))
    text = PdfReader(tmp_path / "table.pdf").pages[0].extract_text()
    assert "undecidable" in text and "holds" in text


def test_cells_keep_their_colour_and_lines():
    cell = pdf._typst_cell({"text": "1.0 [0.9, 1.1]\npaper 1.2 · −17%", "class": "compare err-mid"})
    assert cell.startswith('table.cell(fill: rgb("#fff7bc"))[') and " \\ " in cell


def test_a_generated_document_typesets_with_its_equations(tmp_path):
    typst = pytest.importorskip("typst")
    from pypdf import PdfReader

    body = "".join(typst_markup.blocks("# The model\n\n$$\n" + EQ8 + "\n$$\n\nand\n\n$$\n" + EQ14 + "\n$$\n"))
    source = tmp_path / "doc.typ"
    source.write_text('#set page(paper: "a4")\n' + body, encoding="utf-8")
    typst.compile(str(source), output=str(tmp_path / "doc.pdf"))
    text = " ".join(PdfReader(tmp_path / "doc.pdf").pages[0].extract_text().split())
    assert text.count("arg max") == 2 and "(8)" in text and "(14)" in text
    assert not re.search(r"[*∗]\s*arg", text)


def test_settings_summary_names_the_values_in_one_line():
    source = 'seeds: int = 6  # per structure\nprofile: Optional[str] = None\nmethods = ["a", "b"]\nx: int\n'
    assert settings_summary(source) == 'seeds = 6, profile = None, methods = ["a", "b"]'
    many = "\n".join(f"p{k} = {k}" for k in range(11))
    assert settings_summary(many).endswith("p7 = 7 and 3 more")


def _top(rows):
    return pd.DataFrame(rows, columns=["objective", "rank", "path", "information", "shannon_information",
                                       "failure_risk"])


def test_the_decision_sentence_follows_its_table():
    top = _top([("shannon", 1, 400, 2.15, 2.15, 0.884), ("shannon", 2, 421, 1.9, 1.9, 0.83),
                ("risk_penalized(eta=2)", 1, 400, 2.15, 2.15, 0.884),
                ("behavioral(alpha=0.8,eta=2)", 1, 526, 1.07, 1.14, 0.507),
                ("chance_constrained(delta=0.35)", 1, 2, 0.43, 0.43, 0.35)])
    text = sentences.decision_sentence(top)
    assert text.startswith("Shannon picks path 400 (")
    assert "Risk-pen. Shannon (η=2) picks the same path." in text
    assert "Beh. risk (α=0.8, η=2) picks path 526 (" in text
    assert text.endswith("At this decision 2 of the 3 other objectives pick a path of lower risk than Shannon's.")
    # Change the table and the sentence changes with it: nobody safer than Shannon.
    top.loc[top["objective"] != "shannon", ["path", "failure_risk"]] = [400, 0.884]
    assert "0 of the 3 other objectives" in sentences.decision_sentence(top)


def test_the_case_study_sentence_reads_its_dataset():
    import xarray as xr

    labels = ["shannon", "behavioral(alpha=0.8,eta=2)"]
    data = xr.Dataset({"observed": ("objective", [2, 8]), "planned_observations": ("objective", [8, 8]),
                       "failure_cause": ("objective", ["hazard", "none"]),
                       "planned_risk": ("objective", [0.9, 0.4])}, coords={"objective": labels})
    assert sentences.case_study_sentence(data) == (
        "In this build Shannon observed 2/8 planned cells (lost: hazard); "
        "Beh. risk (α=0.8, η=2) observed 8/8 planned cells.")


def test_figure_width_in_the_pdf_follows_the_export():
    # One scale for every figure (the text width over the full export width), capped by the text
    # width and by the tallest figure the page takes: 12 px text prints at 7.6 pt.
    full = pdf.TEXT_WIDTH_PT
    assert pdf.figure_size(None) == full and pdf.figure_size(1200) == full
    assert pdf.figure_size(380) == pytest.approx(full / 2, abs=0.2)
    assert pdf.figure_size(760, 760) == pytest.approx(full, abs=0.2)
    tall = pdf.figure_size(760, 2000)  # too tall at text width: narrower, so that it fits the page
    assert tall * 2000 / 760 == pytest.approx(pdf.FIGURE_MAX_HEIGHT_PT, abs=1)
    assert 12 * pdf.figure_size(760, 760) / 760 > pdf.MIN_FIGURE_TEXT_PT


def test_relative_errors_are_coloured_by_size():
    from hazardval.book.paper_tables import error_class, relative_error, rounded

    assert relative_error(11, 10) == pytest.approx(0.1) and error_class(0.1) == "err-small"
    assert error_class(-0.2) == "err-mid" and error_class(0.5) == "err-large" and error_class(1.28) == "err-huge"
    assert np.isnan(relative_error(1, 0)) and error_class(float("nan")) == ""
    assert rounded(0.9583333333333334) == "0.96" and rounded(41.73) == "41.7" and rounded(13600.2) == "13600"


def test_the_pdf_follows_the_table_of_contents_sections_included(tmp_path):
    (tmp_path / "_toc.yml").write_text("format: jb-book\nroot: intro.md\nparts:\n  - caption: A\n    chapters:\n"
                                       "      - file: model.ipynb\n        sections:\n          - file: sub/x\n"
                                       "  - caption: B\n    chapters:\n      - file: cite\n")
    assert pdf._toc_files(tmp_path) == ["intro", "model", "sub/x", "cite"]
