"""Valuation layer: the objectives that rank paths, in one small registry.

An objective is one ``@register``-ed function ``score(information, failure_risk,
params) -> J``, compiled with the fixed signature :data:`SCORE_SIGNATURE` so that one
compiled planner serves every objective (it calls the score through a function
pointer). The planner and simulator never look inside it. Every objective must have
the form ``J = information - penalty(failure_risk)`` with ``penalty >= 0`` and
non-decreasing in the risk (``+inf`` refuses a path): the planner prunes with the
bounds that form gives.

Adding an objective is one registered function::

    @register("my_objective", information="shannon", parameters={"eta": nonnegative})
    def my_objective(information, failure_risk, params):
        return information - params[0] * failure_risk ** 2
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
from numba import njit, types
from numba.core.errors import NumbaError

from ..errors import InputError, shown
from .kernels import prelec
from .validation import check_probability_array, check_real, parse_number


def positive(name, value):
    return check_real(name, value, low=0.0, low_open=True)


def nonnegative(name, value):
    return check_real(name, value, low=0.0)


def probability(name, value):
    return check_real(name, value, low=0.0, high=1.0)


@dataclass(frozen=True, eq=False)
class ObjectiveFamily:
    """A registered objective family: its score kernel and how its parameters are checked.

    Compared by identity: a replaced objective is a new record, so caches keyed by it
    (the planner's penalty tables) never serve the one it replaced.
    """

    name: str
    score: object  # numba dispatcher (information, failure_risk, params) -> float
    information: str  # 'shannon' or 'behavioral' (the per-cell gain the score receives)
    parameters: dict  # name -> check(name, value) -> float, in kernel order
    defaults: dict  # name -> default (parameters without a default are required)
    bind: object = None  # (values tuple, scenario or None) -> kernel params; None: the values


#: The registered objective families, by name (the head of an objective label).
OBJECTIVES: dict[str, ObjectiveFamily] = {}

SCORE_SIGNATURE = types.float64(types.float64, types.float64, types.float64[::1])
SCORE_TYPE = types.FunctionType(SCORE_SIGNATURE)


def register(name, *, information, parameters=None, defaults=None, bind=None, replace=False):
    """Register ``score`` as the objective ``name`` (decorator; compiles ``score``).

    Parameters
    ----------
    name : str
        The objective's name, the head of its objective labels.
    information : {'shannon', 'behavioral'}
        Which per-cell information gain the score receives.
    parameters : dict, optional
        ``{name: check}`` in the order the score reads ``params``; ``check(name, value)``
        returns the float or raises ``ValueError``.
    defaults : dict, optional
        Default values of optional parameters (omitted from labels when at the default).
    bind : callable, optional
        ``bind(values, scenario)`` returns the parameter array the score receives, for an
        objective that reads one of the scenario's readings (``scenario`` is None for the
        SPEC's); by default the values themselves.
    replace : bool, default False
        Allow replacing an objective of the same name (refused otherwise).
    """
    if information not in ("shannon", "behavioral"):
        raise InputError(f"information must be 'shannon' or 'behavioral'; got {shown(information)}")
    if name in OBJECTIVES and not replace:
        raise InputError(f"name must not be a registered objective ({shown(name)} is; pass replace=True to replace it)")

    def decorator(score):
        try:
            try:
                compiled = njit(SCORE_SIGNATURE, cache=True)(score)
            except RuntimeError:  # no file to cache next to (e.g. code given to python -c)
                compiled = njit(SCORE_SIGNATURE)(score)
        except NumbaError as error:  # compiled here, with the fixed signature: refused before any sweep
            raise InputError(f"objective {name}: its score does not compile under numba ({_numba_reason(error)})") \
                from None
        OBJECTIVES[name] = ObjectiveFamily(
            name=name,
            score=compiled,
            information=information,
            parameters=dict(parameters or {}),
            defaults=dict(defaults or {}),
            bind=bind,
        )
        return compiled

    return decorator


def _numba_reason(error) -> str:
    """The line of a numba error that says what went wrong (its first lines name the compiler's step)."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    telling = [line for line in lines if not line.startswith(("Failed in", "During:", "File ", "^", "-", ">"))
               and "<source" not in line]
    return re.sub(r"\x1b\[[0-9;]*m", "", (telling or lines or [type(error).__name__])[0])


@register("shannon", information="shannon")
def shannon(information, failure_risk, params):
    """Shannon information gain I_S (eq. shannon_baseline)."""
    return information


@register(
    "behavioral",
    information="behavioral",
    parameters={"alpha": positive, "eta": nonnegative, "beta": positive},
    defaults={"beta": 1.0},
)
def behavioral(information, failure_risk, params):
    """Risk-augmented Behavioral information I_B - eta w_alpha(R_fail) (eq. risk_aug_behavioral)."""
    return information - params[1] * prelec(failure_risk, params[0], params[2])


@register("risk_penalized", information="shannon", parameters={"eta": nonnegative})
def risk_penalized(information, failure_risk, params):
    """Risk-penalized Shannon I_S - eta R_fail (eq. risk_penalized_shannon)."""
    return information - params[0] * failure_risk


def _bind_chance(values, scenario):
    """Kernel parameters ``(bound on R_fail, strict)`` under the scenario's chance readings.

    On the total risk, ``1 - (1 - R)(1 - m)^H <= delta`` is ``R <= 1 - (1 - delta) / (1 - m)^H``.
    """
    (delta,) = values
    if scenario is None:
        return np.array([delta, 0.0])
    bound = delta
    if scenario.chance_risk == "total":
        survive = (1.0 - scenario.malfunction) ** scenario.horizon
        bound = 1.0 - (1.0 - delta) / survive if survive > 0.0 else -1.0
    return np.array([bound, 1.0 if scenario.chance_comparison == "<" else 0.0])


@register("chance_constrained", information="shannon", parameters={"delta": probability}, bind=_bind_chance)
def chance_constrained(information, failure_risk, params):
    """Chance-constrained Shannon: I_S subject to R_fail <= delta (eq. chance_shannon).

    ``params`` is ``(bound, strict)``: the bound on R_fail, and 1 for ``<`` instead of ``<=``.
    """
    if failure_risk < params[0] or (params[1] == 0.0 and failure_risk == params[0]):
        return information
    return -math.inf


def _format_number(value: float) -> str:
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


@dataclass(frozen=True)
class Objective:
    """An objective family with its parameter values: one column of an experiment.

    Build it with :func:`make_objective` or :func:`parse_objective`; ``label`` is canonical and
    parses back to an equal ``Objective``.
    """

    family: str
    params: tuple  # ((name, value), ...) in the objective's declared order

    @property
    def definition(self) -> ObjectiveFamily:
        """The registered :class:`ObjectiveFamily` of :attr:`family` (its score, parameters and defaults)."""
        return OBJECTIVES[self.family]

    @property
    def label(self) -> str:
        shown = [(k, v) for k, v in self.params if not (k in self.definition.defaults and v == self.definition.defaults[k])]
        if not shown:
            return self.family
        return f"{self.family}(" + ",".join(f"{k}={_format_number(v)}" for k, v in shown) + ")"

    def __str__(self) -> str:
        return self.label

    def get(self, name, default=math.nan) -> float:
        return dict(self.params).get(name, default)

    @property
    def gain_kind(self) -> tuple:
        """``(behavioral, alpha, beta)``: which per-cell gain the score receives."""
        if self.definition.information == "behavioral":
            return True, self.get("alpha"), self.get("beta", 1.0)
        return False, 1.0, 1.0


def make_objective(family, **params) -> Objective:
    """Name an objective family with its parameters, e.g. ``make_objective("behavioral", alpha=0.8, eta=2)``.

    Raises
    ------
    InputError
        Unknown objective, unknown or missing parameter, or a value out of range.
    """
    if isinstance(family, Objective):
        return family
    if family not in OBJECTIVES:
        raise InputError(f"objective must be one of {', '.join(map(repr, OBJECTIVES))}; got {shown(family)}")
    definition = OBJECTIVES[family]
    unknown = set(params) - set(definition.parameters)
    if unknown:
        allowed = ", ".join(definition.parameters) or "none"
        raise InputError(f"{family} parameters must be among ({allowed}); got {', '.join(sorted(unknown))}")
    values = []
    for name, check in definition.parameters.items():
        if name in params:
            values.append((name, check(name, params[name])))
        elif name in definition.defaults:
            values.append((name, float(definition.defaults[name])))
        else:
            raise InputError(f"{family} requires parameter {name}")
    return Objective(family, tuple(values))


_LABEL = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\((.*)\))?\s*$")


def parse_objective(label) -> Objective:
    """Parse a canonical objective label such as ``behavioral(alpha=0.8,eta=2)``."""
    if isinstance(label, Objective):
        return label
    if not isinstance(label, str):
        raise InputError(f"objective must be an objective label or a hazardval.Objective; got {shown(label)}")
    match = _LABEL.match(label)
    if not match:
        raise InputError(f"objective label must look like 'name' or 'name(key=value,...)'; got {shown(label)}")
    name, body = match.groups()
    params = {}
    if body is not None and body.strip():
        for part in body.split(","):
            key, sep, value = part.partition("=")
            if key.strip() in params:
                raise InputError(f"objective label must name each parameter once; got {shown(label)}")
            try:
                if not sep:
                    raise ValueError
                params[key.strip()] = parse_number(key.strip(), value)
            except ValueError:
                raise InputError(f"objective label must look like 'name(key=value,...)' with numeric values; got {shown(label)}") from None
    return make_objective(name, **params)


def bind_parameters(chosen: Objective, scenario=None) -> np.ndarray:
    """The parameter array the objective's score receives under a scenario's readings."""
    values = tuple(v for _, v in chosen.params)
    if chosen.definition.bind is None:
        return np.array(values, dtype=np.float64)
    return np.ascontiguousarray(chosen.definition.bind(values, scenario), dtype=np.float64)


def evaluate(objective, information, failure_risk):
    """Objective values ``J`` of paths given their information and failure risk (arrays).

    ``information`` must be the information the objective uses (Behavioral for
    ``behavioral``, Shannon otherwise).
    """
    chosen = parse_objective(objective)
    information, failure_risk = np.broadcast_arrays(np.asarray(information, dtype=np.float64),
                                                    check_probability_array("failure_risk", failure_risk))
    params = bind_parameters(chosen)
    out = np.empty(information.shape)
    for index in np.ndindex(information.shape):
        out[index] = chosen.definition.score(float(information[index]), float(failure_risk[index]), params)
    return out
