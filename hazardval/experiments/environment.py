"""The environment a result was made in: versions, numpy's SIMD level and the CPU.

Every dataset (``attrs['environment']``), executed page (its provenance) and profile
(``provenance.environment``) records :func:`environment`. Where a result cannot be made
again, :func:`environment_differences` names what differs between the recorded
environment and this one.

numpy picks its SIMD code by CPU at import (``found``: the dispatched levels this CPU runs;
``NPY_DISABLE_CPU_FEATURES`` switches them off); a computation whose floating point goes
through such code may give other bits on another CPU. The model's kernels (numba) and the
calibration's ranking (exactly rounded sums) do not: the tests run them both ways.
"""

from __future__ import annotations

import functools
import json
import platform
import subprocess
from importlib import metadata
from pathlib import Path

#: The packages whose versions are recorded (the ones a result's numbers go through).
PACKAGES = ("hazardval", "numpy", "numba", "llvmlite", "scipy", "xarray")


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def git_commit(folder=None) -> str:
    """The commit checked out in ``folder`` (default: the repository of this package), or "unknown"."""
    folder = folder or Path(__file__).resolve().parents[2]
    try:
        return subprocess.run(["git", "-C", str(folder), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):  # provenance is best effort
        return "unknown"


def numpy_simd() -> dict:
    """numpy's SIMD levels: ``baseline`` (compiled in) and ``found`` (dispatched ones this CPU runs)."""
    try:
        from numpy._core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__
    return {"baseline": list(__cpu_baseline__), "found": [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]}


@functools.lru_cache(maxsize=1)
def environment() -> dict:
    """This process's environment: python, the packages' versions, numpy's SIMD level, the CPU."""
    simd = numpy_simd()
    return {"python": platform.python_version(), **{name: _version(name) for name in PACKAGES},
            "numpy_simd_baseline": " ".join(simd["baseline"]), "numpy_simd_found": " ".join(simd["found"]) or "none",
            "cpu": _cpu_model(), "machine": platform.machine(), "system": platform.system()}


def environment_json() -> str:
    """:func:`environment` as one JSON string (a netCDF attribute)."""
    return json.dumps(environment(), sort_keys=True)


def environment_differences(recorded, current=None) -> dict:
    """``{name: (recorded, current)}`` of every entry that differs (``recorded``: a dict or its JSON)."""
    recorded = json.loads(recorded) if isinstance(recorded, str) else dict(recorded or {})
    current = environment() if current is None else current
    return {name: (recorded.get(name, "not recorded"), current.get(name, "not recorded"))
            for name in sorted(set(recorded) | set(current)) if recorded.get(name) != current.get(name)}


def describe_differences(differences: dict) -> str:
    """The differences of :func:`environment_differences` in one line (``"none"`` when there are none)."""
    return "; ".join(f"{name}: recorded {a}, here {b}" for name, (a, b) in differences.items()) or "none"
