"""Notebook parameters: typed by :mod:`hazardval.book.pipeline`, parsed without guessing, checked once.

Each notebook's parameters are one frozen dataclass of :mod:`hazardval.book.pipeline`, a :class:`Page`:
making one checks every value (its type, its range, and what the notebook builds from them: a stage,
a scenario, their cost), so a value is checked where it enters and then travels as the object:

* ``hazardval reproduce -p NOTEBOOK:KEY=VALUE`` parses ``VALUE`` by the declared type
  (:func:`parse_text`), in the parent process, before any kernel starts: ``010`` is
  refused for an int and stays the string ``"010"`` for a str, ``no`` is not False,
  ``1e3`` is not an int; nothing is YAML (:meth:`Page.from_text`).
* In the kernel, the cell after papermill's parameters makes the page's object from the names
  papermill injected (:meth:`Page.from_names`): a misspelt or ill-typed parameter given to plain
  ``papermill`` stops the notebook there, before any work. A stage notebook's object holds its
  sweep, checked (:attr:`Page.sweep`), which the notebook runs without checking it again.

Types understood: ``int``, ``float``, ``bool``, ``str``, ``dict``, ``list[T]`` for those
scalars, and ``Optional[T]``.
"""

from __future__ import annotations

import ast
import dataclasses
import json
import math
import re
import typing
from dataclasses import dataclass
from pathlib import Path

from ..errors import HazardvalError, InputError, shown
from ..experiments import cost
from ..experiments.profiles import PROFILES, book_profile
from ..experiments.stages import STAGES
from ..experiments.stages import stage as stage_of
from ..experiments.sweep import check_sweep
from ..model.validation import parse_number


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


def kind_of(annotation) -> Kind:
    """The :class:`Kind` of a declared type (``int``, ``list[float]``, ``Optional[dict]``...)."""
    args = [arg for arg in typing.get_args(annotation) if arg is not type(None)]
    optional = typing.get_origin(annotation) is typing.Union
    inner = args[0] if optional else annotation
    if typing.get_origin(inner) is list:
        return Kind("list", typing.get_args(inner)[0].__name__, optional)
    return Kind(inner.__name__, None, optional)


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
                     "robustness_settings", "relabelings"),
                    _at_least(1)),
    # the robustness sweeps' claims resample seeds within a scenario (hazardval.study.robustness.design_verdicts)
    **dict.fromkeys(("robustness_seeds_stage1", "robustness_seeds_stage2"), _at_least(2)),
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
#: File parameters: a relative path given to ``hazardval reproduce`` is relative to where it runs (the notebook
#: runs in a copy of ``book/``, so the command passes it on absolute).
FILE_PARAMETERS = ("objective_file",)


def absolute_file(name, value):
    """``value`` of parameter ``name``, absolute when ``name`` is one of :data:`FILE_PARAMETERS`."""
    if name in FILE_PARAMETERS and isinstance(value, str) and value:
        return str(Path(value).expanduser().absolute())
    return value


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
def stage_arguments(page) -> dict:
    """The keywords of :func:`hazardval.experiments.stages.stage` that a stage notebook's parameters give.

    ``None`` keeps the stage's own facet; ``extra_objectives`` are added to the stage's
    objectives (or to the ``objectives`` given); ``deployments`` goes into the scenario.

    Raises
    ------
    HazardvalError
        ``scenario`` sets a facet (the message names the parameter to use instead), or
        ``deployments`` twice.
    """
    scenario = dict(page.scenario)
    for key, facet in (("structure", "structures"), ("density", "densities"), ("lethality", "lethalities")):
        if key in scenario:
            raise InputError(f"parameter scenario must not set {key!r}; use the parameter {facet}, e.g. "
                             f"-p {page.notebook}:{facet}=[{scenario[key]!r}]".replace("'", '"'))
    if page.deployments is not None:
        if "deployments" in scenario:
            raise InputError("set deployments once: the parameter deployments or scenario's, not both")
        scenario["deployments"] = page.deployments
    out = {key: getattr(page, key) for key in ("seeds", "structures", "densities", "lethalities")
           if getattr(page, key) is not None}
    objectives = page.objectives
    if page.extra_objectives:
        objectives = [*(objectives if objectives is not None else STAGES[page.stage].objectives),
                      *page.extra_objectives]
    if objectives is not None:
        out["objectives"] = list(objectives)
    if scenario:
        out["scenario"] = scenario
    return out


# --------------------------------------------------------------------------- the parameter objects
class Text(str):
    """A parameter value as typed on the command line (parsed by the declared type)."""


#: What papermill injects: JSON values (how :meth:`Page.from_names` tells an injected name from the kernel's own).
_INJECTED = (bool, int, float, str, list, dict, type(None))


@dataclass(frozen=True)
class Page:
    """A notebook's parameters, checked when made (the base of the classes of :mod:`hazardval.book.pipeline`).

    Class keywords: ``notebook`` (its name); for a sweep notebook, ``stage`` (the stage it runs, whose sweep is
    made and checked); ``builds``, a function of the page that checks what the notebook builds from its values
    by the rules of the functions it calls (:mod:`hazardval.book.page_checks`), inherited by subclasses.

    Attributes
    ----------
    sweep : hazardval.experiments.sweep.CheckedSweep
        A sweep notebook's stage with these parameters, checked (its cost and facets): the notebook
        runs it with :func:`hazardval.experiments.run_stage`, which does not check it again.

    Raises
    ------
    HazardvalError
        One line naming the notebook and the parameter: a value of the wrong type, out of range,
        or a stage or scenario that would fail or cost too much.
    """

    notebook: typing.ClassVar[str] = ""
    stage: typing.ClassVar[str | None] = None
    builds: typing.ClassVar = None

    def __init_subclass__(cls, notebook="", stage=None, builds=None, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.notebook, cls.stage = notebook, stage
        if builds is not None:
            cls.builds = staticmethod(builds)

    @classmethod
    def kinds(cls) -> dict:
        """``{name: Kind}`` of the declared parameters, in order."""
        hints = typing.get_type_hints(cls)
        return {f.name: kind_of(hints[f.name]) for f in dataclasses.fields(cls)}

    def __post_init__(self):
        try:
            for name, kind in self.kinds().items():
                check_type(name, getattr(self, name), kind)
                _check_ranges(name, getattr(self, name))
                if name in PATH_PARAMETERS:
                    check_book_folder(name, getattr(self, name))
            if self.stage:
                sweep = stage_of(self.stage, profile=self.profile or book_profile(), **stage_arguments(self))
                # the sweep, checked once: the notebook runs it (hazardval.experiments.run_stage) as it is
                object.__setattr__(self, "sweep", check_sweep(sweep, workers=self.workers, scheduler=self.scheduler,
                                                              limits=self.limits or None))
            if self.builds is not None:
                self.builds(self)
        except cost.LimitError as error:  # the remedy is data: said here in the caller's form
            fix = "" if not hasattr(self, "limits") else (
                f"; or raise the limit with -p {self.notebook}:limits={{\"{error.limit}\": \"{error.needed}\"}}")
            raise InputError(f"notebook {self.notebook}: {str(error).splitlines()[0]}{fix}") from None
        except HazardvalError as error:
            raise InputError(f"notebook {self.notebook}: {str(error).splitlines()[0]}") from None

    @classmethod
    def from_text(cls, given: dict, book_dir=None):
        """The page made of ``{name: value}`` where a value may be text of ``-p`` (parsed by the declared type);
        its path parameters must resolve inside ``book_dir`` (see :func:`check_book_folder`)."""
        kinds = cls.kinds()
        unknown = [name for name in given if name not in kinds]
        if unknown:
            raise InputError(f"notebook {cls.notebook} has no parameter {unknown[0]!r}; allowed: {', '.join(kinds)}")
        page = cls(**{name: absolute_file(name, parse_text(name, value, kinds[name], notebook=cls.notebook)
                                          if isinstance(value, Text) or (isinstance(value, str) and
                                                                         kinds[name].base != "str") else value)
                      for name, value in given.items()})
        for name in PATH_PARAMETERS:
            if name in kinds and book_dir is not None:
                try:
                    check_book_folder(name, getattr(page, name), book_dir)
                except InputError as error:
                    raise InputError(f"notebook {cls.notebook}: {error}") from None
        return page

    @classmethod
    def from_names(cls, namespace):
        """The page made of a running notebook's names (its ``globals()``): the defaults of its parameters
        cell with what papermill injected. A JSON value not declared (a misspelt name) is refused."""
        hidden = getattr(namespace.get("get_ipython", lambda: None)(), "user_ns_hidden", {})
        kinds = cls.kinds()
        unknown = [name for name, value in namespace.items() if name not in kinds and not name.startswith("_")
                   and name not in hidden and isinstance(value, _INJECTED)]
        if unknown:
            raise InputError(f"notebook {cls.notebook} has no parameter {unknown[0]!r}; allowed: {', '.join(kinds)}")
        missing = [name for name in kinds if name not in namespace]
        if missing:
            raise InputError(f"notebook {cls.notebook}: parameter {missing[0]} is not defined; run the parameters cell")
        return cls(**{name: namespace[name] for name in kinds})

    def values(self) -> dict:
        """``{name: value}`` of every parameter."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def non_default(self) -> dict:
        """The parameters whose value differs from the notebook's default."""
        defaults = {f.name: f.default if f.default_factory is dataclasses.MISSING else f.default_factory()
                    for f in dataclasses.fields(self)}
        return {k: v for k, v in self.values().items() if v != defaults[k]}
