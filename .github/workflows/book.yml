# Build the companion book with `hazardval reproduce` and publish it on GitHub Pages.
# The push build uses --quick (few seeds; the same code paths as the full run);
# start the workflow by hand with "full" to rebuild at the paper's sizes.
name: book

on:
  push:
    branches: [main]
  workflow_dispatch:
    inputs:
      full:
        description: "Run the paper's full sweeps instead of --quick"
        type: boolean
        default: false

permissions:
  contents: read
  pages: write
  id-token: write

concurrency:
  group: pages
  cancel-in-progress: false

jobs:
  build:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Install
        run: pip install -e ".[book]"
      - name: Run the notebooks (quick) and build the book
        if: ${{ !inputs.full }}
        run: hazardval reproduce --quick --no-progress
      - name: Run the notebooks (full) and build the book
        if: ${{ inputs.full }}
        run: hazardval reproduce --no-progress
      - uses: actions/upload-pages-artifact@v3
        with:
          path: book/_build/html

  deploy:
    needs: build
    runs-on: ubuntu-latest
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - id: deployment
        uses: actions/deploy-pages@v4
