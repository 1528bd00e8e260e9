"""Notebook parameters: declared with types, parsed without guessing, checked twice.

Each notebook's ``parameters`` cell starts with :data:`MARKER` and declares every
parameter with a type annotation and a default, e.g. ``seeds: Optional[int] = None``.

* ``hazardval reproduce -p NOTEBOOK:KEY=VALUE`` parses ``VALUE`` by the declared type
  (:func:`parse_text`), in the parent process, before any kernel starts: ``010`` is
  refused for an int and stays the string ``"010"`` for a str, ``no`` is not False,
  ``1e3`` is not an int; nothing is YAML. :func:`check_notebook_values` then checks the values
  (ranges, and what each notebook builds from them: a stage, a scenario, their cost).
* The cell after the parameters cell calls :func:`check_notebook`, so the same checks
  run in the kernel whatever started it: a misspelt or ill-typed parameter given to plain
  ``papermill`` stops the notebook there, before any work.

Annotations understood: ``int``, ``float``, ``bool``, ``str``, ``dict``, ``list[T]``
for those scalars, and ``Optional[T]`` (or ``T | None``). The notebooks write
``Optional[T]``: papermill's own parameter reader does not understand ``|``.
"""

from __future__ import annotations

import ast
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import HazardvalError, InputError, shown
from ..experiments import cost
from ..experiments.profiles import PROFILES, book_profile
from ..experiments.stages import STAGES, stage
from ..experiments.sweep import estimate_cost, validate_stage
from ..model.objectives import parse_objective
from ..model.scenario import Scenario
from ..model.validation import parse_number

#: First line of every notebook's parameters cell (how the kernel-side check finds it).
MARKER = "# Page parameters"
#: First line of the cell papermill injects after the parameters cell.
INJECTED_MARKER = "# Parameters"


# --------------------------------------------------------------------------- types
@dataclass(frozen=True)
class Kind:
    """A declared parameter type: ``base`` in int/float/bool/str/dict/list, ``item`` for lists."""

    base: str
    item: str | None = None
    optional: bool = False

    def allowed(self) -> str:
        words = {"int": "an integer", "float": "a number", "bool": "true or false", "str": "a string",
                 "dict": 'a JSON object such as {"grid_size": 21}'}
        text = words.get(self.base) or f"a list of {words[self.item].split(' ', 1)[1]}s"
        return text + (" or null" if self.optional else "")


_SCALARS = ("int", "float", "bool", "str")


def parse_annotation(node) -> Kind:
    """The :class:`Kind` of an annotation's AST (raises ValueError for anything else)."""
    text = ast.unparse(node)
    optional = re.fullmatch(r"Optional\[(.+)\]|(.+) \| None|None \| (.+)", text)
    inner = next(group for group in optional.groups() if group) if optional else text
    plain = re.fullmatch(r"(int|float|bool|str|dict)|list\[(int|float|bool|str)\]", inner)
    if plain is None:
        raise ValueError(f"unsupported parameter annotation {text!r}")
    return Kind(plain[1] or "list", plain[2], optional=optional is not None)


@dataclass(frozen=True)
class Parameter:
    """One declared parameter: its name, :class:`Kind` and default as written in the cell."""

    name: str
    kind: Kind
    default_source: str

    @property
    def default(self):
        """The default's value (a literal, or ``list(range(N))``)."""
        try:
            return ast.literal_eval(self.default_source)
        except ValueError:
            # our own cell (a default such as range(5)), evaluated without builtins
            return eval(self.default_source, {"__builtins__": {}, "list": list, "range": range})  # noqa: S307


def declared(source: str) -> dict:
    """``{name: Parameter}`` of a parameters cell's source, in order.

    Raises
    ------
    ValueError
        A parameter without a supported type annotation (a bug of the notebook).
    """
    out = {}
    for node in ast.parse(source).body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.value is not None:
            out[node.target.id] = Parameter(node.target.id, parse_annotation(node.annotation),
                                            ast.get_source_segment(source, node.value))
        elif isinstance(node, (ast.Assign, ast.AugAssign, ast.AnnAssign)):
            raise ValueError(f"parameter {ast.unparse(node).split('=')[0].strip()} needs a type annotation "
                             "(name: type = default)")
    return out


def notebook_cell(path) -> str:
    """The source of the ``parameters``-tagged cell of a notebook file."""
    import nbformat

    return next((cell.source for cell in nbformat.read(str(path), as_version=4).cells
                 if cell.cell_type == "code" and "parameters" in cell.get("metadata", {}).get("tags", [])), "")


# --------------------------------------------------------------------------- text -> value
_INT = re.compile(r"[+-]?(0|[1-9][0-9]*)")


def _fail(notebook, name, kind, value):
    where = f"notebook {notebook}: " if notebook else ""
    raise InputError(f"{where}parameter {name} must be {kind.allowed()}; got {shown(value)}") from None


def _scalar_text(text: str, base: str):
    """A scalar from its text, or raise ValueError."""
    stripped = text.strip()
    if base == "int" and _INT.fullmatch(stripped):
        return int(text)
    if base == "float" and math.isfinite(value := parse_number("value", stripped)):  # "1_0" is no number
        return float(value)
    if base == "bool" and stripped.lower() in ("true", "false"):
        return stripped.lower() == "true"
    if base == "str":
        quoted = len(stripped) >= 2 and stripped[0] == stripped[-1] and stripped[0] in "\"'"
        return ast.literal_eval(stripped) if quoted else text
    raise ValueError


def _split_top_level(text: str) -> list:
    """Split at commas outside brackets: ``behavioral(alpha=0.8,eta=2),shannon`` is two items."""
    items, depth, start = [], 0, 0
    for at, char in enumerate(text):
        depth += (char in "([{") - (char in ")]}")
        if char == "," and depth == 0:
            items.append(text[start:at])
            start = at + 1
    items.append(text[start:])
    return [item.strip() for item in items if item.strip()]


def _finite(value) -> bool:
    try:
        return math.isfinite(value)
    except OverflowError:  # an int too large for any float
        return False


def _convert_item(value, base):
    """``value`` if it is a ``base`` scalar (an int passes for a float, a bool for nothing else), else ValueError."""
    if (not isinstance(value, {"int": int, "float": (int, float), "bool": bool, "str": str}[base])
            or (isinstance(value, bool) and base != "bool") or (base == "float" and not _finite(value))):
        raise ValueError
    return float(value) if isinstance(value, float) else value


def _convert(value, kind: Kind):
    """``value`` (a Python object) as of type ``kind``, or raise ValueError."""
    if value is None and kind.optional:
        return None
    if kind.base in _SCALARS:
        return _convert_item(value, kind.base)
    if kind.base == "dict" and isinstance(value, dict) and all(isinstance(k, str) for k in value):
        return value
    if kind.base == "list" and isinstance(value, (list, tuple)):
        return [_convert_item(v, kind.item) for v in value]
    raise ValueError


def parse_text(name, text: str, kind: Kind, notebook=None):
    """The value of ``-p NOTEBOOK:NAME=TEXT`` for a parameter of type ``kind``.

    Raises
    ------
    HazardvalError
        One line naming the notebook and the parameter and saying what is allowed.
    """
    stripped = text.strip()
    if kind.optional and stripped.lower() in ("null", "none"):
        return None
    try:
        if kind.base in _SCALARS:
            return _scalar_text(text, kind.base)
        if kind.base == "dict" or stripped.startswith("["):  # JSON, or a Python literal
            try:
                return _convert(json.loads(stripped, object_pairs_hook=_unique_keys), kind)
            except json.JSONDecodeError:
                _no_repeated_literal_keys(stripped)
                return _convert(ast.literal_eval(stripped), kind)
        return [_scalar_text(item, kind.item) for item in _split_top_level(stripped)]
    except RepeatedKeyError as error:
        where = f"notebook {notebook}: " if notebook else ""
        raise InputError(f"{where}parameter {name} must not repeat a key; {error}") from None
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        _fail(notebook, name, kind, text)


class RepeatedKeyError(InputError):
    """A JSON object or dict literal that gives one key twice (``json`` and Python keep the last silently)."""


def _unique_keys(pairs) -> dict:
    """``object_pairs_hook`` of :func:`json.loads`: the object as a dict, a repeated key refused."""
    out = {}
    for key, value in pairs:
        if key in out:
            raise RepeatedKeyError(f"{shown(key)} is given twice")
        out[key] = value
    return out


def strict_json(text):
    """``json.loads(text)``, a repeated key of any object refused (:class:`RepeatedKeyError`)."""
    return json.loads(text, object_pairs_hook=_unique_keys)


def _no_repeated_literal_keys(text) -> None:
    """Refuse a Python dict literal that repeats a constant key (``ast.literal_eval`` keeps the last)."""
    for node in ast.walk(ast.parse(text, mode="eval")):
        if isinstance(node, ast.Dict):
            keys = [k.value for k in node.keys if isinstance(k, ast.Constant)]
            repeated = next((k for i, k in enumerate(keys) if k in keys[:i]), None)
            if repeated is not None:
                raise RepeatedKeyError(f"{shown(repeated)} is given twice")


def check_type(name, value, kind: Kind, notebook=None):
    """``value`` (a Python object, e.g. injected by papermill) must be of type ``kind``."""
    try:
        return _convert(value, kind)
    except ValueError:
        _fail(notebook, name, kind, value)


# --------------------------------------------------------------------------- value checks
def _at_least(low):
    return f"at least {low}", lambda value: value >= low


#: Range checks by parameter name, ``(what is allowed, test)``, applied to scalars and to every item of a list.
RANGE_CHECKS = {
    **dict.fromkeys(("seeds", "workers", "n_boot", "top_k", "concept_deployments", "deployments", "budget", "batch",
                     "validate", "stage1_seeds", "stage2_seeds", "case_seeds", "effects_seeds", "delta_seeds",
                     "robustness_settings", "robustness_seeds_stage1", "robustness_seeds_stage2", "relabelings"),
                    _at_least(1)),
    **dict.fromkeys(("show_candidates", "concept_seeds", "min_shannon_observations", "sampler_seed",
                     "min_behavioral_observations"), _at_least(0)),
    "prelec_points": _at_least(2),
    **dict.fromkeys(("alphas", "alpha_step", "eta_step", "aggressive_risk_fraction", "conservative_risk_fraction"),
                    ("in (0, inf]", lambda value: value > 0)),
    "etas": ("in [0, inf]", lambda value: value >= 0),
    **dict.fromkeys(("max_noop_fraction", "max_information_loss", "repeated_frequency", "nearby_fraction",
                     "lower_risk_fraction", "max_shannon_fraction", "ordering_fraction"),
                    ("in [0, 1]", lambda value: 0 <= value <= 1)),
    "confidence": ("in (0, 1)", lambda value: 0 < value < 1),
    "scheduler": ("an address like tcp://host:port", lambda value: "://" in value),
    "profile": (f"one of {', '.join(map(repr, PROFILES))} or null", lambda value: value in PROFILES),
}
#: Parameters that must not be empty (strings and lists).
NONEMPTY = ("data_dir", "objectives", "structures", "densities", "lethalities", "prelec_alphas", "frontier_alphas",
            "frontier_etas", "sources", "shannon_causes", "concept_seeds")
_LIST_ITEM_CHECKS = {"seeds": _at_least(0)}  # a list of seeds holds seeds (>= 0), a count is >= 1


#: Path parameters: each names a folder inside ``book/`` (relative to it, where the notebooks run).
PATH_PARAMETERS = ("data_dir",)
#: Folders of ``book/`` that no parameter may name: the built book (rebuilt, never an input).
RESERVED_FOLDERS = ("_build",)


def check_book_folder(name, value, book_dir=None) -> str:
    """``value`` of the path parameter ``name``: a folder strictly inside ``book/``.

    Refused: an absolute path, one starting with ``~`` (which readers would expand to a home
    folder), ``.`` or any path that is ``book/`` itself, ``..``, the built book ``_build`` and
    what lies in it, and, with ``book_dir``, a path that resolves (through links) outside.

    Raises
    ------
    InputError
        One line naming the parameter.
    """
    path = Path(value)
    parts = path.parts
    problem = ("is absolute" if path.is_absolute() else "starts with ~ (a home folder)" if value.startswith("~")
               else "goes up with .." if ".." in parts else "is book/ itself" if not parts
               else f"is in {parts[0]}/ (the built book)" if parts[0] in RESERVED_FOLDERS
               else "holds a control character" if any(ord(c) < 32 for c in value) else None)
    if problem is None and book_dir is not None:
        root = Path(book_dir).resolve()
        if not (root / path).resolve().is_relative_to(root) or (root / path).resolve() == root:
            problem = "resolves outside book/"
    if problem:
        raise InputError(f"parameter {name} must be a folder inside book/ (relative, not ., .., ~ or _build); it "
                         f"{problem}; got {shown(value)}")
    return value


def _check_ranges(name, value):
    if name in NONEMPTY and isinstance(value, (str, list)) and not value:
        raise InputError(f"parameter {name} must not be empty")
    rule = (isinstance(value, list) and _LIST_ITEM_CHECKS.get(name)) or RANGE_CHECKS.get(name)
    if rule is None or value is None:
        return
    allowed, test = rule
    for item in value if isinstance(value, list) else [value]:
        if not test(item):
            raise InputError(f"parameter {name} must be {allowed}; got {shown(item)}")


# --------------------------------------------------------------------------- what each notebook builds
#: The stage each sweep notebook runs.
STAGE_NOTEBOOKS = {"03_stage1": "stage1", "04_stage2": "stage2"}


def stage_arguments(notebook, values) -> dict:
    """The keywords of :func:`hazardval.experiments.run_stage` (and of
    :func:`hazardval.experiments.stages.stage`) that a stage notebook's parameters give.

    ``None`` keeps the stage's own facet; ``extra_objectives`` are added to the stage's
    objectives (or to the ``objectives`` given); ``deployments`` goes into the scenario.

    Raises
    ------
    HazardvalError
        ``scenario`` sets a facet (the message names the parameter to use instead), or
        ``deployments`` twice.
    """
    scenario = dict(values.get("scenario") or {})
    for key, facet in (("structure", "structures"), ("density", "densities"), ("lethality", "lethalities")):
        if key in scenario:
            raise InputError(f"parameter scenario must not set {key!r}; use the parameter {facet}, e.g. "
                             f"-p {notebook}:{facet}=[{scenario[key]!r}]".replace("'", '"'))
    if values.get("deployments") is not None:
        if "deployments" in scenario:
            raise InputError("set deployments once: the parameter deployments or scenario's, not both")
        scenario["deployments"] = values["deployments"]
    out = {key: values[key] for key in ("seeds", "structures", "densities", "lethalities")
           if values.get(key) is not None}
    objectives = values.get("objectives")
    if values.get("extra_objectives"):
        base = objectives if objectives is not None else STAGES[STAGE_NOTEBOOKS[notebook]].objectives
        objectives = [*base, *values["extra_objectives"]]
    if objectives is not None:
        out["objectives"] = list(objectives)
    if scenario:
        out["scenario"] = scenario
    out["profile"] = values.get("profile") or book_profile()
    return out


def _check_builds(notebook, values):
    """The checks of the CLI on what ``notebook`` builds: its stage or its scenario, then their cost."""
    if notebook in STAGE_NOTEBOOKS:
        sweep = stage(STAGE_NOTEBOOKS[notebook], **stage_arguments(notebook, values))
        estimate_cost(sweep, workers=values.get("workers"), scheduler=values.get("scheduler"),
                      limits=values.get("limits") or None)
        validate_stage(sweep, values.get("limits") or None)
    elif notebook in ("01_theory", "02_case_study"):
        settings = dict(grid_size=values["grid_size"], structure=values["structure"], density=values["density"],
                        lethality=values["lethality"], horizon=values["horizon"], deployments=values["deployments"],
                        **values.get("scenario_options", {}))
        cost.check_grid(settings["grid_size"], 1, None)  # before the scenario allocates its maps
        scenario = Scenario(**settings)
        cost.check_world_weights(scenario)
        n_seeds = len(values.get("seeds") or values.get("concept_seeds") or [0])
        labels = [m for key in ("objectives", "shannon_objective", "behavioral_objective", "source_objective")
                  if key in values for m in (values[key] if isinstance(values[key], list) else [values[key]])]
        for label in labels:
            parse_objective(label)
        cost.check(cost.estimate([scenario], max(len(labels), 1), n_seeds), None)


def check_notebook_values(notebook, parameters: dict, values: dict, *, limit_hint=None, book_dir=None) -> dict:
    """Check a notebook's complete parameter values (defaults merged with the given ones).

    Parameters
    ----------
    notebook : str
        The notebook's name (for the messages and its own checks).
    parameters : dict
        ``{name: Parameter}`` (see :func:`declared`).
    values : dict
        ``{name: value}`` for every declared parameter.
    limit_hint : str, optional
        How a cost message tells the caller to raise a limit.
    book_dir : path, optional
        The book folder the path parameters must resolve inside (see :func:`check_book_folder`).

    Raises
    ------
    HazardvalError
        One line naming the notebook and the parameter.
    """
    checked = {}
    try:
        for name, parameter in parameters.items():
            checked[name] = check_type(name, values[name], parameter.kind)
            _check_ranges(name, checked[name])
            if name in PATH_PARAMETERS and isinstance(checked[name], str):
                check_book_folder(name, checked[name], book_dir)
        _check_builds(notebook, checked)
    except cost.LimitError as error:  # the remedy is data: said here in the caller's form
        fix = "" if "limits" not in parameters else "; or raise the limit with " + (
            limit_hint or "limits={{'{name}': '{value}'}}").format(name=error.limit, value=error.needed)
        raise InputError(f"notebook {notebook}: {str(error).splitlines()[0]}{fix}") from None
    except HazardvalError as error:
        raise InputError(f"notebook {notebook}: {str(error).splitlines()[0]}") from None
    return checked


# --------------------------------------------------------------------------- in the kernel
@dataclass(frozen=True)
class PageParameters:
    """A notebook's parameter values as checked in its kernel."""

    notebook: str
    values: dict
    defaults: dict

    def non_default(self) -> dict:
        """The parameters whose value differs from the notebook's default."""
        return {k: v for k, v in self.values.items() if v != self.defaults.get(k)}

    def stage_arguments(self) -> dict:
        """The stage notebook's facets for :func:`hazardval.experiments.run_stage` (see :func:`stage_arguments`)."""
        return stage_arguments(self.notebook, self.values)


def _declared_and_injected(namespace, notebook):
    """The parameters cell's and papermill's injected cell's sources, from IPython's input
    history (the cells this kernel ran), else from the repository's notebook file."""
    history = namespace.get("In")
    if isinstance(history, list):
        injected = ""
        for source in reversed(history[:-1]):  # the last entry is the calling cell
            if source.startswith(INJECTED_MARKER + "\n") and not injected:
                injected = source
            elif source.startswith(MARKER):
                return source, injected
    path = Path(__file__).resolve().parents[2] / "notebooks" / f"{notebook}.ipynb"
    return (notebook_cell(path) if path.is_file() else ""), ""


def check_notebook(namespace, notebook) -> PageParameters:
    """Check a running notebook's parameters (the call of the cell after the parameters cell).

    Parameters
    ----------
    namespace : dict
        The notebook's ``globals()``.
    notebook : str
        The notebook's name.

    Returns
    -------
    PageParameters

    Raises
    ------
    HazardvalError
        An unknown parameter (e.g. misspelt on papermill's command line), a value of the
        wrong type, out of range, or a stage or scenario that would fail or cost too much.
    """
    source, injected = _declared_and_injected(namespace, notebook)
    parameters = declared(source)
    unknown = [target.id for node in ast.parse(injected).body if isinstance(node, ast.Assign)
               for target in node.targets if isinstance(target, ast.Name) and target.id not in parameters]
    if unknown:
        raise InputError(f"notebook {notebook} has no parameter {unknown[0]!r}; allowed: {', '.join(parameters)}")
    missing = [name for name in parameters if name not in namespace]
    if missing:
        raise InputError(f"notebook {notebook}: parameter {missing[0]} is not defined; run the parameters cell")
    checked = check_notebook_values(notebook, parameters, {name: namespace[name] for name in parameters})
    return PageParameters(notebook, checked, {name: p.default for name, p in parameters.items()})
