"""The book: charts, offline assets, the Sphinx extension, the build and ``reproduce``.

- :mod:`~hazardval.book.charts`: the altair charts of the notebooks;
- :mod:`~hazardval.book.assets`: the offline vega bundle, MathJax and the altair renderer;
- :mod:`~hazardval.book.sphinx_ext`: the Sphinx extension that ships those assets;
- :mod:`~hazardval.book.build`: ``jupyter-book build`` as a function;
- :mod:`~hazardval.book.reproduce`: what the ``hazardval reproduce`` and ``hazardval build`` commands do
  (papermill in a staging copy of ``book/``, then the build);
- :mod:`~hazardval.book.pipeline`: every notebook, its parameters, the datasets it reads and writes;
- :mod:`~hazardval.book.parameters`: how those parameters are parsed and checked;
- :mod:`~hazardval.book.provenance`: what each page used, and which pages are stale.

Importing this package stays cheap (it is loaded by Sphinx): altair, vl-convert and papermill
are imported lazily.
"""

from .assets import (
    CHART_CLASS,
    MATHJAX_PATH,
    RENDERER_NAME,
    VEGA_BUNDLE_PATH,
    enable_offline_altair,
    mathjax_source_dir,
    offline_chart_html,
    vega_bundle,
    write_static_assets,
)
from .build import BookBuildError

__all__ = [
    "BookBuildError", "CHART_CLASS", "MATHJAX_PATH", "RENDERER_NAME", "VEGA_BUNDLE_PATH",
    "enable_offline_altair", "mathjax_source_dir", "offline_chart_html", "vega_bundle", "write_static_assets",
]
