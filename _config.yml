# Jupyter Book 1 configuration for the hazardval companion book.
#
# Content lives in book/ (book/_toc.yml). Build from the repo root with
#   hazardval build
# (book/_build/html from the executed notebooks in book/, warnings are errors, built in
# a staging folder and swapped in on success; missing or stale pages are refused).
# The executed notebooks in book/ are made by `hazardval reproduce` (papermill, then
# this build) or by plain papermill runs from book/; the build never runs them.
# A plain `jupyter-book build book` checks none of this and writes ./_build (ignored).
# `hazardval reproduce` also typesets a concise PDF supplement with Typst from the
# executed pages (hazardval.book.pdf), linked from the intro page.
# Every code cell's source is folded in the HTML (hazardval.book.sphinx_ext).
# The HTML is fully offline: MathJax is served from _static/mathjax
# (files of the sphinx-mathjax-offline package) and the Vega/Vega-Lite/
# vega-embed bundle from _static/hazardval/ (hazardval.book.sphinx_ext).

title: hazardval
author: the hazardval authors  # as CITATION.cff's authors (a test checks they agree)
copyright: "2025"
logo: ""
only_build_toc_files: true
exclude_patterns:
  - _build
  - "**/_build"
  - Thumbs.db
  - .DS_Store
  - "**.ipynb_checkpoints"
  - notebooks
  - tests
  - .ci
  - .git
  - .github
  - "*.egg-info"
  - README.md

execute:
  execute_notebooks: "off"

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - dollarmath
    - linkify
    - substitution
  myst_dmath_double_inline: true

html:
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  home_page_in_navbar: true
  baseurl: ""
  analytics:
    plausible_analytics_domain: ""
    google_analytics_id: ""
  comments:
    hypothesis: false
    utterances: false

launch_buttons:
  thebe: false
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  deepnote_url: ""

repository:
  url: ""  # CITATION.cff's repository-code, once the maintainer fills it in (a test checks they agree)
  path_to_book: book
  branch: main


sphinx:
  # Paths in local_extensions are relative to this file: "." puts the repo
  # root on sys.path so `hazardval.book.sphinx_ext` is importable without installation.
  local_extensions:
    hazardval.book.sphinx_ext: .
  config:
    # Full extension list = Jupyter Book's defaults minus sphinx_thebe (it
    # puts an unpkg.com URL into every page) plus hazardval.book (serves
    # MathJax and the Vega bundle from _static).
    extensions:
      - sphinx_togglebutton
      - sphinx_copybutton
      - myst_nb
      - jupyter_book
      - sphinx_comments
      - sphinx_external_toc
      - sphinx.ext.intersphinx
      - sphinx_design
      - sphinx_book_theme
      - hazardval.book.sphinx_ext
    html_show_copyright: false
    # No general index page (the book defines no index entries; it would be empty).
    html_use_index: false
    html_domain_indices: false
    # pydata-sphinx-theme logs a console error ("Got invalid theme mode")
    # when default_mode is empty.
    html_context:
      default_mode: light
    # MathJax 3 from _static/mathjax (copied by hazardval.book from the
    # sphinx-mathjax-offline package); no CDN.
    mathjax_path: mathjax/tex-chtml.js
    # Figures and tables are notebook outputs in MyST Markdown (hazardval.book.figures).
    nb_render_markdown_format: myst
