"""Objectives registered from a Python file of the user's (the book's chapter "Bring your own objective").

:func:`load_objective_file` imports a ``.py`` file that calls :func:`hazardval.register`, once
per process, and records which families it registered. Local worker processes load the
same files before their first task (:func:`load_in_worker`, the pool's initializer in
:mod:`hazardval.experiments.backends`); :func:`file_families` tells a dask run which
objectives its workers would lack.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import sys
from pathlib import Path

from ..errors import HazardvalError, InputError, shown
from .objectives import OBJECTIVES

#: The files loaded in this process: resolved path -> the families the file registered.
LOADED: dict[str, tuple] = {}

#: Where the worked example lives (the chapter's default ``objective_file``).
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "quadratic_penalty.py"


def check_objective_file(value, name="objective_file") -> Path:
    """The resolved path of ``value``: an existing, readable ``.py`` file (a one-line InputError otherwise)."""
    if not isinstance(value, (str, Path)) or not str(value).strip():
        raise InputError(f"parameter {name} must be the path of a .py file; got {shown(value)}")
    path = Path(value).expanduser()
    problem = ("is not a .py file" if path.suffix != ".py" else "does not exist" if not path.exists()
               else "is not a regular file" if not path.is_file() else None)
    if problem is None:
        try:
            with path.open("rb") as handle:
                handle.read(1)
        except OSError as error:
            problem = f"cannot be read ({error.strerror or type(error).__name__})"
    if problem:
        raise InputError(f"parameter {name}: {shown(str(value))} {problem}")
    return path.resolve()


def load_objective_file(value, name="objective_file") -> tuple:
    """Import the file ``value`` (once per process) and return the objective families it registered.

    Parameters
    ----------
    value : str or pathlib.Path
        A ``.py`` file that registers objectives with :func:`hazardval.register`.
    name : str
        The parameter named in the messages.

    Returns
    -------
    tuple of str
        The families the file registered (or replaced).

    Raises
    ------
    InputError
        One line: the file is missing, unreadable or no ``.py`` file; importing it raised (the
        file and the exception named); a score that does not compile (named by
        :func:`hazardval.register`); or it registers nothing.
    """
    path = check_objective_file(value, name)
    key = str(path)
    if key in LOADED:
        return LOADED[key]
    name_in_sys = module_name(key)
    if name_in_sys not in sys.modules:  # a file of the package (the worked example) may be imported already
        try:
            if name_in_sys.startswith("hazardval."):
                importlib.import_module(name_in_sys)
            else:
                spec = importlib.util.spec_from_file_location(name_in_sys, path)
                module = importlib.util.module_from_spec(spec)
                sys.modules[name_in_sys] = module  # numba's cache and pickling find the score's module by name
                spec.loader.exec_module(module)
        except HazardvalError as error:  # hazardval's own one line (e.g. a score numba refused): the file in front
            sys.modules.pop(name_in_sys, None)
            raise InputError(f"{name} {path.name}: {str(error).splitlines()[0]}") from None
        except BaseException as error:  # noqa: BLE001 - whatever the user's code raises, said in one line
            sys.modules.pop(name_in_sys, None)
            first = (str(error).strip().splitlines() or [""])[0]
            raise InputError(f"{name} {path.name} raised on import: {type(error).__name__}: {first}") from None
    # The file's families: those whose score it defines (a numba dispatcher's py_func; the function itself
    # when the JIT is off).
    families = tuple(family for family, record in OBJECTIVES.items()
                     if getattr(getattr(record.score, "py_func", record.score), "__module__", None) == name_in_sys)
    if not families:
        raise InputError(f"{name} {path.name} registers no objective (call hazardval.register in it)")
    LOADED[key] = families
    return families


def module_name(path: str) -> str:
    """The name under which the file at the resolved ``path`` is imported (in ``sys.modules``): its module's for a
    file of the package, else one made from the path (the same in every process, as numba's cache needs)."""
    package = Path(__file__).resolve().parents[1]
    if Path(path).is_relative_to(package):
        return ".".join(Path(path).relative_to(package.parent).with_suffix("").parts)
    return "hazardval_objective_file_" + hashlib.blake2b(path.encode(), digest_size=6).hexdigest()


def loaded_files() -> tuple:
    """The files loaded in this process, in load order (what a worker process must load too)."""
    return tuple(LOADED)


def load_in_worker(paths) -> None:
    """Load ``paths`` in a worker process (a forked worker has them already: nothing is done twice)."""
    for path in paths:
        load_objective_file(path)


def file_families() -> dict:
    """``{family: file}``: the objective families registered from files in this process."""
    return {family: Path(path).name for path, families in LOADED.items() for family in families}


def refuse_on_dask(labels, scheduler) -> None:
    """Refuse, in one line, objectives registered from a file on a dask cluster (its workers never loaded it)."""
    from .objectives import parse_objective

    families = file_families()
    for label in labels:
        chosen = parse_objective(label)
        if chosen.family in families:
            raise InputError(f"objective {chosen.label} is registered from the file {families[chosen.family]}, "
                             f"which the dask workers of {scheduler} do not load; run it with local workers "
                             "(no scheduler)")


@contextlib.contextmanager
def registry_kept():
    """Undo, on leaving, what loading objective files registered: a check that leaves no trace in the process."""
    objectives, loaded, modules = dict(OBJECTIVES), dict(LOADED), set(sys.modules)
    try:
        yield
    finally:
        OBJECTIVES.clear()
        OBJECTIVES.update(objectives)
        LOADED.clear()
        LOADED.update(loaded)
        for name in set(sys.modules) - modules:
            if name.startswith(("hazardval_objective_file_", "hazardval.examples.")):
                del sys.modules[name]
