# Run every test with .ci/run (both tiers, then the pure-Python rerun under coverage), then
# build the companion book with `hazardval reproduce` (the paper's full sweeps, then the
# book with warnings as errors) and publish it on GitHub Pages. Nothing is built or
# published unless the tests pass.
name: book

on:
  push:
    branches: [main]
  workflow_dispatch:

permissions:
  contents: read
  pages: write
  id-token: write

concurrency:
  group: pages
  cancel-in-progress: false

jobs:
  test:
    runs-on: ubuntu-latest
    # Debian, as root: .ci/run installs Debian's chromium and chromium-driver with apt-get
    # for the browser tests, and a virtual environment from this repository's files.
    container: python:3.11-bookworm
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4
      - name: Every test (.ci/run)
        run: bash .ci/run
        env:
          CI: "true"

  build:
    needs: test
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Install (the locked versions)
        run: pip install -r requirements.lock && pip install --no-deps -e . && pip check
      - name: Run the notebooks at the paper's sizes and build the book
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
