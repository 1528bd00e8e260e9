# Table of contents (Jupyter Book 1, sphinx-external-toc format).
format: jb-book
root: intro
chapters:
  - file: demo_offline
