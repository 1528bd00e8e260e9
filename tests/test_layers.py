"""The layers run one way (issue 23): each part of the package imports only the layers below it.

From the bottom: ``errors``, ``model``, ``paper`` (the paper's numbers, as data), ``experiments``
(stages and sweeps as datasets), ``analysis`` (reads datasets), ``study`` (runs sweeps and analyses
them: calibration, fit, robustness), ``book`` (the pages, the pipeline, the PDF), ``cli``. The
package's ``__init__`` and the benchmark sit where they are drawn below. Every import counts, also one
inside a function (a lazy import is still a dependency). The README's "How the code is laid out"
section states the same order.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "hazardval"

#: Layer of each top-level part of the package (a module's first dotted name below ``hazardval``).
LAYERS = {"errors": 0, "model": 1, "paper": 2, "reference": 2, "__init__": 2, "experiments": 3,
          "analysis": 4, "study": 5, "bench": 5, "book": 6, "cli": 7,
          "examples": 3}  # objective files a user copies: they import hazardval and register (loaded, never imported)


def part_of(module: str) -> str:
    """``hazardval.model.planner`` -> ``model``; ``hazardval`` -> ``__init__``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def module_name(path: Path) -> str:
    relative = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(relative.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(source: str, module: str, is_package: bool) -> set:
    """Every ``hazardval`` module that ``source`` (the module ``module``) imports, anywhere in it."""
    found = set()
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name.split(".")[0] == "hazardval"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] == "hazardval":
                # ``from . import x`` names submodules: count them, not the package they sit in
                found |= {f"{target}.{alias.name}" for alias in node.names} if not node.module else {target}
    return found


def upward_imports(sources: dict) -> list:
    """``(importer, imported)`` pairs where a part imports a part of a higher layer."""
    wrong = []
    for (module, is_package), source in sources.items():
        mine = LAYERS[part_of(module)]
        for target in sorted(imported_modules(source, module, is_package)):
            theirs = LAYERS.get(part_of(target))
            if theirs is not None and theirs > mine:
                wrong.append((module, target))
    return wrong


def package_sources() -> dict:
    return {(module_name(p), p.name == "__init__.py"): p.read_text(encoding="utf-8")
            for p in sorted(PACKAGE.rglob("*.py"))}


def test_every_part_of_the_package_has_a_layer():
    parts = {part_of(module) for module, _ in package_sources()}
    assert parts == set(LAYERS), parts ^ set(LAYERS)


def test_no_part_imports_a_layer_above_it():
    assert upward_imports(package_sources()) == []


@pytest.mark.parametrize("importer, source, upward", [
    # the arrow up this test replaced: the calibration (then in experiments) imported the analysis
    ("hazardval.experiments.calibration", "from ..analysis.fit import fit_summary\n", True),
    ("hazardval.model.scenario", "def f():\n    from hazardval.experiments import cost\n", True),  # lazy
    ("hazardval.model", "from .. import book\n", True),  # relative import from a package's __init__
    ("hazardval.study.fit", "from ..analysis.frontier import pareto_points\nfrom ..paper import PAPER_TABLES\n",
     False),
])
def test_the_check_finds_an_arrow_up_where_there_is_one(importer, source, upward):
    is_package = importer == "hazardval.model"
    assert bool(upward_imports({(importer, is_package): source})) is upward
