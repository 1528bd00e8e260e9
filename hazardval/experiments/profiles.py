"""Named profiles: one reading of every setting the paper leaves unstated.

- ``spec``: the SPEC's defaults (every :class:`hazardval.Scenario` default), tuned on one
  Stage 1 row.
- ``calibrated``: the setting :func:`hazardval.experiments.calibration.calibrate` found to
  reproduce the paper's Table 2 best (Table 3 held out). It is stored with the command,
  the calibration's fingerprint and its errors in ``profiles/calibrated.json``.

A profile is a dict of :class:`hazardval.Scenario` keywords; a stage started from it
(``stage("stage1", profile="calibrated")``) records its name in the dataset.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

from ..errors import HazardvalError

_FOLDER = Path(__file__).resolve().parent / "profiles"
PROFILES = ("spec", "calibrated")


@functools.lru_cache(maxsize=8)
def _record(name: str) -> dict:
    if name not in PROFILES:
        raise HazardvalError(f"profile must be one of {', '.join(map(repr, PROFILES))}; got {name!r}")
    if name == "spec":
        return {"setting": {}, "provenance": {"source": "the SPEC's defaults"}}
    return json.loads((_FOLDER / f"{name}.json").read_text())


def profile_setting(name: str) -> dict:
    """The Scenario keywords of profile ``name`` (``{}`` for ``spec``)."""
    return dict(_record(name)["setting"])


def profile_provenance(name: str) -> dict:
    """How profile ``name`` was made (command, calibration fingerprint, errors)."""
    return dict(_record(name)["provenance"])
