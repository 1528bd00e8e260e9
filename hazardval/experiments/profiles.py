"""Named profiles: one reading of every setting the paper leaves unstated.

- ``defaults``: our defaults (every :class:`hazardval.Scenario` default), tuned on one
  Stage 1 row.
- ``calibrated``: the setting :func:`hazardval.study.calibration.calibrate` found to
  reproduce the paper's Table 2 best (Table 3 held out). It is stored with the command,
  the calibration's fingerprint and its errors in ``profiles/calibrated.json``.

A profile is a dict of :class:`hazardval.Scenario` keywords; a stage started from it
(``stage("stage1", profile="calibrated")``) records its name in the dataset.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

from ..errors import InputError

PROFILES = ("defaults", "calibrated")
#: How the book's prose names each profile.
PROFILE_WORDS = {"defaults": "our defaults", "calibrated": "the calibrated settings"}


@functools.lru_cache(maxsize=8)
def _record(name: str) -> dict:
    if name not in PROFILES:
        raise InputError(f"profile must be one of {', '.join(map(repr, PROFILES))}; got {name!r}")
    if name == "defaults":
        return {"setting": {}, "provenance": {"source": "our defaults"}}
    return json.loads((Path(__file__).resolve().parent / "profiles" / f"{name}.json").read_text())


def profile_setting(name: str) -> dict:
    """The Scenario keywords of profile ``name`` (``{}`` for ``defaults``)."""
    return dict(_record(name)["setting"])


def profile_provenance(name: str) -> dict:
    """How profile ``name`` was made (command, calibration fingerprint, errors)."""
    return dict(_record(name)["provenance"])


def held_out_errors() -> dict:
    """Table 3 (never searched) mean |relative error| of each profile, as the calibration recorded it."""
    held_out = _record("calibrated")["provenance"]["table3_mean_relative_error"]
    return {name: float(held_out[name]) for name in PROFILES}


def book_profile() -> str:
    """The profile the book's Stage 1 and Stage 2 pages use: the one that fits the held-out Table 3 best."""
    return min(PROFILES, key=held_out_errors().get)  # the first of equals


def profile_statement(profile=None, *, chosen=None) -> str:
    """One paragraph for a page: which reading of the unstated settings it uses, why, and how to
    switch, the profiles named in the book's words (:data:`PROFILE_WORDS`).

    Parameters
    ----------
    profile : str, optional
        The profile a parameter chose (None: the book's, :func:`book_profile`).
    chosen : str, optional
        The profile the page's dataset records, when it is known (it wins over ``profile``).
    """
    used = chosen or profile or book_profile()
    if used not in PROFILES:
        raise InputError(f"profile must be one of {', '.join(map(repr, PROFILES))}; got {used!r}")
    errors = held_out_errors()
    other = next(name for name in PROFILES if name != used)
    why = (f"the book's choice: they fit the held-out Table 3 best, mean relative error {errors[used]:.1%} "
           f"against {errors[other]:.1%} for {PROFILE_WORDS[other]}; see the calibration chapter"
           ) if profile is None and used == book_profile() else "set by the page's parameter"
    return (f"The settings the paper leaves unstated are {PROFILE_WORDS[used]} ({why}). "
            f"To use {PROFILE_WORDS[other]} instead: `hazardval reproduce --profile {other}`.")
