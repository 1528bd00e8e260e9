# Table of contents (Jupyter Book 1, sphinx-external-toc format).
# The notebooks are the executed copies that `hazardval reproduce` writes into book/
# from notebooks/ (stored there without outputs).
format: jb-book
root: intro
parts:
  - caption: Model
    chapters:
      - file: model
  - caption: Results
    chapters:
      - file: 01_theory
      - file: 02_case_study
      - file: 03_stage1
      - file: 04_stage2
      - file: 05_reproduction_report
      - file: 06_calibration
      - file: 07_explorer
      - file: 08_your_objective
  - caption: Using the companion
    chapters:
      - file: rerun
      - file: cite
