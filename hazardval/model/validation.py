"""Input checks shared by every public entry point.

Each check raises a one-line :class:`hazardval.InputError` (a ValueError) that names the parameter and what is
allowed, so bad input fails before any numba kernel runs.
"""

from __future__ import annotations

import math
import re
import numbers

import numpy as np
from ..errors import InputError, shown


def _fail(name: str, allowed: str, value) -> None:
    raise InputError(f"{name} must be {allowed}; got {shown(value)}")


def check_real(name: str, value, *, low=None, high=None, low_open=False, high_open=False) -> float:
    """Return ``value`` as a float after checking it lies in the stated interval."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
        _fail(name, "a finite real number", value)
    value = float(value)
    left = "(" if low_open or low is None else "["
    right = ")" if high_open or high is None else "]"
    interval = f"in {left}{'-inf' if low is None else low}, {'inf' if high is None else high}{right}"
    if low is not None and (value < low or (low_open and value == low)):
        _fail(name, interval, value)
    if high is not None and (value > high or (high_open and value == high)):
        _fail(name, interval, value)
    return value


#: A number written plainly: digits, an optional point and exponent (not ``1_0``, ``0x10``, ``inf`` or ``nan``,
#: which Python's ``float`` and ``int`` would also read).
_PLAIN_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def parse_number(name: str, text, *, integer: bool = False):
    """The number ``text`` is (a float, or with ``integer`` an int), read strictly.

    A real number is returned as it is; a string must be written plainly (see
    ``_PLAIN_NUMBER``): ``"1_0"`` is refused rather than read as 10. With ``integer`` the
    value must be whole (``"0.5"`` is refused, never truncated).
    """
    if isinstance(text, numbers.Real) and not isinstance(text, bool):
        value = text
    else:
        shown = str(text).strip()
        if not _PLAIN_NUMBER.fullmatch(shown):
            _fail(name, "a number written plainly, such as 2, 0.5 or 1e6", text)
        value = int(shown) if integer and shown.lstrip("+-").isdigit() else float(shown)
    if integer:
        if not math.isfinite(value) or not float(value).is_integer():
            _fail(name, "a whole number", text)
        return int(value)
    return float(value)


def check_probability(name: str, value) -> float:
    return check_real(name, value, low=0.0, high=1.0)


def check_int(name: str, value, *, low=None, high=None) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        _fail(name, "an integer", value)
    value = int(value)
    if low is not None and value < low:
        _fail(name, f"an integer >= {low}", value)
    if high is not None and value > high:
        _fail(name, f"an integer <= {high}", value)
    return value


def check_choice(name: str, value, choices) -> str:
    if value not in choices:
        _fail(name, "one of " + ", ".join(repr(c) for c in choices), value)
    return value


def check_probability_array(name: str, values) -> np.ndarray:
    """Return a float64 array after checking every entry is a probability."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        _fail(name, "an array of probabilities in [0, 1]", values)
    if array.size and (not np.all(np.isfinite(array)) or array.min() < 0.0 or array.max() > 1.0):
        bad = array[~((array >= 0.0) & (array <= 1.0))]
        _fail(name, "probabilities in [0, 1]", float(bad.flat[0]) if bad.size else values)
    return array


def check_map(name: str, value, grid_size: int) -> np.ndarray:
    """A per-cell probability map: a scalar (broadcast) or an (n, n) array."""
    if np.ndim(value) == 0:
        return np.full((grid_size, grid_size), check_probability(name, value))
    array = check_probability_array(name, value)
    if array.shape != (grid_size, grid_size):
        _fail(name, f"a scalar or an array of shape ({grid_size}, {grid_size})", f"shape {array.shape}")
    return array


def check_sensor(p_tp, p_fp) -> tuple:
    """The sensor rates as floats: probabilities with ``p_fp < p_tp`` (an informative sensor)."""
    p_tp = check_probability("p_tp", p_tp)
    p_fp = check_probability("p_fp", p_fp)
    if not p_fp < p_tp:
        raise InputError(f"p_fp must be smaller than p_tp (an informative sensor); got p_fp={p_fp!r}, p_tp={p_tp!r}")
    return p_tp, p_fp


def check_connectivity(connectivity) -> int:
    if connectivity not in (4, 8) or isinstance(connectivity, bool):
        _fail("connectivity", "4 or 8", connectivity)
    return int(connectivity)


def check_belief_grid(belief) -> np.ndarray:
    """A square (n, n) belief of probabilities with n >= 3."""
    belief = check_probability_array("belief", belief)
    if belief.ndim != 2 or belief.shape[0] != belief.shape[1] or belief.shape[0] < 3:
        raise InputError(f"belief must be a square (n, n) array with n >= 3; got shape {belief.shape}")
    return belief


def check_cell(name: str, cell, grid_size: int) -> int:
    """A flat cell index, given flat or as a (row, col) pair, on the grid."""
    if isinstance(cell, (tuple, list, np.ndarray)):
        if len(cell) != 2:
            _fail(name, "a flat cell index or a (row, col) pair", cell)
        row = check_int(f"{name} row", cell[0], low=0, high=grid_size - 1)
        col = check_int(f"{name} col", cell[1], low=0, high=grid_size - 1)
        return row * grid_size + col
    return check_int(name, cell, low=0, high=grid_size * grid_size - 1)


def check_sequence(name, values, check, *, kind, scalar=False, **bounds) -> list:
    """A non-empty list of scalars, entry ``i`` checked by ``check(f"{name}[{i}]", v, **bounds)``.

    ``check`` is :func:`check_int` or :func:`check_real` and ``kind``
    names what it accepts (``"integers"``). A string, a non-sequence or a nested sequence
    fails as a whole; with ``scalar`` one number stands for a one-entry list.
    """
    given = values
    if scalar and not isinstance(values, (str, bytes)) and np.ndim(values) == 0:
        values = [values]
    try:
        values = None if isinstance(values, (str, bytes)) else list(values)
    except TypeError:
        values = None
    if values is None or any(isinstance(v, (str, bytes)) or np.ndim(v) != 0 for v in values):
        raise InputError(f"{name} must be a sequence of {kind}; got {shown(given)}")
    if not values:
        raise InputError(f"{name} must not be empty")
    return [check(f"{name}[{i}]", v, **bounds) for i, v in enumerate(values)]
