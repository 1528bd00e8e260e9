"""The spellings of the previous release, kept one release with a DeprecationWarning.

One place for the three kinds of alias: a module attribute (:func:`module_getattr`), a
function's old name (:func:`renamed`) and a keyword's old name (:func:`renamed_keywords`).
"""

from __future__ import annotations

import functools
import warnings


def _warn(old, new, stacklevel=3):
    warnings.warn(f"{old} is deprecated; use {new}", DeprecationWarning, stacklevel=stacklevel)


def module_getattr(module_name, namespace, renames, *, stacklevel=3):
    """A module ``__getattr__`` that serves ``renames`` (old name -> new name) with a warning
    pointing at the caller (``stacklevel``: one more when another ``__getattr__`` calls this one)."""

    def __getattr__(name):
        if name in renames:
            _warn(f"hazardval.{name}", f"hazardval.{renames[name]}", stacklevel=stacklevel)
            return namespace[renames[name]]
        raise AttributeError(f"module {module_name!r} has no attribute {name!r}")

    return __getattr__


def renamed(function, old_name):
    """``function`` under its previous name ``old_name``, warning on each call."""

    @functools.wraps(function)
    def alias(*args, **kwargs):
        _warn(old_name, function.__name__)
        return function(*args, **kwargs)

    alias.__name__ = alias.__qualname__ = old_name
    return alias


def renamed_keywords(**renames):
    """Decorator: accept each old keyword (``old="new"``) as the new one, with a warning."""

    def decorate(function):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            for old, new in renames.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{function.__name__}() got both {old}= and its new name {new}=")
                    _warn(f"{function.__name__}({old}=...)", f"{new}=")
                    kwargs[new] = kwargs.pop(old)
            return function(*args, **kwargs)

        return wrapper

    return decorate
