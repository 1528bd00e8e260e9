"""The PDF supplement: the whole book as one PDF, typeset by rinohtype (pure Python).

:func:`build_pdf` runs the book's Sphinx build with rinohtype's ``rinoh`` builder over the
same pages and executed notebooks as the HTML: figures come from their static PNG
export (:mod:`hazardval.book.figures`), tables are the same docutils tables, equations
are typeset by rinohtype (ziamath, with cairosvg for the glyphs) under the paper's
numbers, and the claims and settings are the report's Markdown. Nothing is fetched.

Why rinohtype: it is installed by ``pip install -e ".[book]"`` like the rest of the
book, so every machine that builds the HTML also builds the PDF; LaTeX (texlive, about
a gigabyte of Debian packages) or Chromium's print-to-PDF would need system packages.

As a Sphinx extension (``_config.yml``) this module adapts the doctree for the PDF only:
code cells show their outputs, not their source (except the parameters cells), cells
tagged ``pdf-hide`` (dataset previews) are left out, and ``\\tag{N}`` in a display
equation becomes the equation's printed number.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

from docutils import nodes
from sphinx.transforms.post_transforms import SphinxPostTransform

from ..errors import BuildError

#: File name (without suffix) of the PDF.
PDF_NAME = "hazardval-supplement"
#: The template (and, beside it, the stylesheet) of the PDF.
TEMPLATE = Path(__file__).with_name("resources") / "supplement.rtt"
#: Code cells whose source the PDF keeps: the settings of each notebook.
KEPT_INPUTS = ("tag_parameters", "tag_injected-parameters")

_TAG = re.compile(r"\\tag\{([^}]*)\}")


class PdfBuildError(BuildError, RuntimeError):
    """The PDF build failed; the message holds the tail of its log."""


class paper_equation(nodes.General, nodes.Element):
    """A display equation printed with the paper's number (or none), for rinohtype."""


def math_support() -> str | None:
    """Why rinohtype cannot typeset equations here, or None when it can.

    rinohtype renders math with ziamath and converts it with cairosvg, which needs the
    cairo library (Debian: ``libcairo2``).
    """
    try:
        import cairosvg  # noqa: F401
        import ziamath  # noqa: F401
    except (ImportError, OSError) as error:
        return f"{error}"
    return None


class PdfDoctree(SphinxPostTransform):
    """Adapt the doctree for the PDF (rinoh builder only)."""

    default_priority = 5  # before the builder-independent post-transforms
    builders = ("rinoh",)

    def run(self, **kwargs):
        for cell in list(self.document.findall(nodes.container)):
            classes = set(cell.get("classes", []))
            if "cell" in classes and "tag_pdf-hide" in classes:
                cell.parent.remove(cell)
        for source in list(self.document.findall(nodes.container)):
            if "cell_input" in source.get("classes", []):
                cell = source.parent
                if not set(cell.get("classes", [])) & set(KEPT_INPUTS):
                    cell.remove(source)
        for block in list(self.document.findall(nodes.math_block)):
            latex = block.astext()
            tag = _TAG.search(latex)
            equation = paper_equation(latex=_TAG.sub("", latex).strip(), number=tag.group(1) if tag else None)
            equation["ids"] = block.get("ids", [])
            block.replace_self(equation)


def _rinoh_documents(app):
    """The PDF's title page and template (set once the builder knows the book's root page)."""
    from .. import __version__

    app.config.rinoh_documents = [{
        "doc": app.config.root_doc,
        "target": PDF_NAME,
        "title": "When Information is Worth the Risk: supplementary material",
        "subtitle": f"The hazardval companion book, version {__version__}",
        "author": "hazardval developers, for the paper by A. K. Srivastava, A. Suresh, C. Nieto-Granda and P. Dames",
        "template": str(TEMPLATE),
    }]


def _prepare_rinoh(app):
    if app.builder.name == "rinoh":
        from . import _rinoh_nodes  # noqa: F401  (defines the rinohtype mapping of paper_equation)

        _rinoh_documents(app)


def setup(app):
    """Sphinx entry point: the PDF-only doctree changes and the PDF's template."""
    app.add_node(paper_equation)
    app.add_post_transform(PdfDoctree)
    app.connect("builder-inited", _prepare_rinoh)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}


def build_pdf(repo_root=".", *, book_dir="book", config="_config.yml", output_dir=None, timeout=1800) -> Path:
    """Typeset the book as one PDF with rinohtype.

    Runs ``jupyter-book build <book_dir> --builder custom --custom-builder rinoh`` in a
    subprocess (the repository root on ``PYTHONPATH``); the notebooks are not executed.

    Parameters
    ----------
    repo_root : path-like, default "."
    book_dir, config : path-like
        Relative to ``repo_root``.
    output_dir : path-like, optional
        Where ``_build/`` goes (default: ``book_dir``, so ``book/_build/rinoh``).
    timeout : float, default 1800
        Seconds before the build is stopped.

    Returns
    -------
    pathlib.Path
        The PDF (``<output_dir>/_build/rinoh/hazardval-supplement.pdf``).

    Raises
    ------
    PdfBuildError
        If rinohtype cannot typeset math here, the build fails or writes no PDF.
    """
    missing = math_support()
    if missing:
        raise PdfBuildError(f"rinohtype cannot typeset equations ({missing}); install the cairo library "
                            "(Debian: apt-get install libcairo2) and pip install 'hazardval[book]'")
    root = Path(repo_root).resolve()
    book = (root / book_dir).resolve()
    out_base = Path(output_dir).resolve() if output_dir is not None else book
    command = [sys.executable, "-c", "import sys; from jupyter_book.cli.main import main; sys.exit(main())",
               "build", str(book), "--config", str((root / config).resolve()), "--toc", str(book / "_toc.yml"),
               "--path-output", str(out_base), "--builder", "custom", "--custom-builder", "rinoh", "--all", "-q"]
    env = dict(os.environ)
    paths = [str(root), str(Path(__file__).resolve().parents[2])] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH")
                                                                     else [])
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    start = time.perf_counter()
    try:
        done = subprocess.run(command, cwd=root, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as error:
        raise PdfBuildError(f"the PDF build timed out after {timeout} s") from error
    pdf = out_base / "_build" / "rinoh" / f"{PDF_NAME}.pdf"
    if done.returncode != 0 or not pdf.is_file():
        log = ((done.stdout or "") + (done.stderr or "")).splitlines()
        causes = [line.strip() for line in log if re.match(r"\s*\w*(Error|Exception)\b.*:", line)][:1]
        raise PdfBuildError(f"the PDF build failed (exit {done.returncode}, {time.perf_counter() - start:.0f} s)"
                            f"{': ' + causes[0] if causes else ''}\n" + "\n".join(log[-30:]))
    return pdf


def publish_pdf(repo_root=".", html_dir=None, *, book_dir="book", output_dir=None, echo=print):
    """Build the PDF and copy it beside the HTML book's pages (the intro page links it).

    The HTML book stays complete when the PDF cannot be made: the failure is reported in
    one line saying how to get the PDF, and None is returned.

    Parameters
    ----------
    repo_root : path-like
    html_dir : path-like, optional
        The built HTML (default ``book/_build/html``).
    book_dir, output_dir : path-like
        As in :func:`build_pdf` (``hazardval reproduce`` typesets its staging copy).
    echo : callable
        Where the one-line report goes.

    Returns
    -------
    dict or None
        ``{"pdf": Path, "seconds": float, "pages": int}``, or None.
    """
    import shutil

    from pypdf import PdfReader

    from ..experiments.files import atomic_write

    root = Path(repo_root).resolve()
    html_dir = Path(html_dir) if html_dir is not None else root / "book" / "_build" / "html"
    start = time.perf_counter()
    try:
        pdf = build_pdf(root, book_dir=book_dir, output_dir=output_dir)
    except PdfBuildError as error:
        echo(f"PDF supplement not written: {str(error).splitlines()[0]}")
        return None
    target = html_dir / pdf.name
    atomic_write(target, lambda name: shutil.copyfile(pdf, name))
    return {"pdf": target, "seconds": time.perf_counter() - start, "pages": len(PdfReader(target).pages)}
