"""The sweep dataset: its layout, its CF attributes and its provenance.

One run per cell of ``structure x density x lethality x objective x seed``; one data
variable per metric. The objective dimension holds canonical objective labels such as
``behavioral(alpha=0.8,eta=2)``; its coordinates ``family``, ``alpha``, ``eta``,
``delta`` and ``beta`` give each objective's family and parameters (NaN where the family
has no such parameter). The dimension must not be called ``method``, which
``Dataset.sel`` takes as its interpolation argument (``ds.sel(method="shannon")`` would
silently select nothing).
"""

from __future__ import annotations

import datetime
import hashlib
import json
import platform
from pathlib import Path

import numpy as np

from ..model.execution import METRIC_DESCRIPTIONS, METRIC_UNITS, METRICS
from ..model.objectives import parse_objective
from ..model.scenario import Scenario
from ..errors import OutputError
from .environment import environment_json, git_commit
from .files import atomic_write, describe

#: The objective dimension (see the module docstring for why it is not ``method``).
OBJECTIVE_DIM = "objective"
#: The coordinate (along :data:`OBJECTIVE_DIM`) naming each objective's family.
FAMILY = "family"
SCENARIO_DIMS = ("structure", "density", "lethality")
DIMS = (*SCENARIO_DIMS, OBJECTIVE_DIM, "seed")
#: Format of the layout; 2 renamed the method dimension and dropped the flat ``scenario_*`` attrs;
#: 3 named the dimension ``objective`` and its family coordinate ``family``.
FORMAT_VERSION = 3
#: Attribute with the analysis parameters (JSON) a stage notebook used with the dataset,
#: recorded by ``run_stage(..., analysis=...)`` so that later pages read them back.
ANALYSIS_ATTR = "analysis_parameters"
#: Attributes that differ between two runs of the same sweep (time, command line, machine).
VOLATILE_ATTRS = ("created", "command", "backend", "git_commit")

# CF attributes of the coordinates (no units for strings).
COORDINATE_ATTRS = {
    "structure": {"long_name": "hazard structure"},
    "density": {"long_name": "hazard density (fraction of cells holding a hazard)", "units": "1"},
    "lethality": {"long_name": "lethality l(c) of a hazard cell", "units": "1"},
    OBJECTIVE_DIM: {"long_name": "objective of the valuation layer (canonical label)"},
    "seed": {"long_name": "seed of the world and execution draws", "units": "1"},
    FAMILY: {"long_name": "family of the objective"},
    "alpha": {"long_name": "Prelec alpha of Behavioral valuation (NaN: not used)", "units": "1"},
    "eta": {"long_name": "risk-penalty weight eta (NaN: not used)", "units": "1"},
    "delta": {"long_name": "chance-constraint bound delta on R_fail (NaN: not used)", "units": "1"},
    "beta": {"long_name": "Prelec beta of Behavioral valuation (NaN: not used)", "units": "1"},
}


def _metric_attrs(name: str) -> dict:
    unit = METRIC_UNITS[name]  # CF units: counts are dimensionless ("1"); the quantity is the long_name
    return {"long_name": METRIC_DESCRIPTIONS[name], "units": unit if unit == "nats" else "1", "quantity": unit}


def to_dataset(sweep, results: np.ndarray, *, fingerprint: str, command=None, backend=None):
    """Assemble a sweep's results, ``(scenarios, objectives, seeds, METRICS)``, into the documented layout."""
    import numba
    import xarray as xr

    from .. import __version__

    shape = (len(sweep.structures), len(sweep.densities), len(sweep.lethalities), len(sweep.objectives), len(sweep.seeds))
    objectives = [parse_objective(m) for m in sweep.objectives]
    data_vars = {name: (DIMS, results[..., i].reshape(shape), _metric_attrs(name)) for i, name in enumerate(METRICS)}
    coords = {
        "structure": list(sweep.structures),
        "density": np.array(sweep.densities, dtype=float),
        "lethality": np.array(sweep.lethalities, dtype=float),
        OBJECTIVE_DIM: [m.label for m in objectives],
        "seed": np.array(sweep.seeds, dtype=np.int64),
        FAMILY: (OBJECTIVE_DIM, [m.family for m in objectives]),
        **{name: (OBJECTIVE_DIM, [m.get(name) for m in objectives]) for name in ("alpha", "eta", "delta", "beta")},
    }
    params = {k: v for k, v in Scenario(**sweep.scenario).parameters().items() if k not in SCENARIO_DIMS}
    attrs = {
        "title": f"hazardval {sweep.name} sweep",
        "Conventions": "CF-1.10",
        "stage": sweep.name,
        "profile": sweep.profile,
        "format_version": FORMAT_VERSION,
        "hazardval_version": __version__,
        "git_commit": git_commit(),
        "numpy_version": np.__version__,
        "numba_version": numba.__version__,
        "xarray_version": xr.__version__,
        "python_version": platform.python_version(),
        "environment": environment_json(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": command or "hazardval.experiments.run_sweep(...)",
        "backend": backend or "",
        "scenario_parameters": json.dumps(params, sort_keys=True),
        "fingerprint": fingerprint,
        "layout": f"dims {' x '.join(DIMS)}; one run per cell",
    }
    dataset = xr.Dataset(data_vars, coords=coords, attrs=attrs)
    for name, coordinate_attrs in COORDINATE_ATTRS.items():
        dataset[name].attrs.update(coordinate_attrs)
    dataset.attrs[CHECKSUM_ATTR] = content_checksum(dataset)  # as written (write_dataset sets it again)
    return dataset


def scenario_parameters(dataset) -> dict:
    """The shared scenario parameters a sweep dataset records (all but its facets)."""
    return json.loads(dataset.attrs["scenario_parameters"])


#: Attribute holding the checksum of a final dataset's content (see :func:`content_checksum`).
CHECKSUM_ATTR = "content_checksum"


#: The checksum scheme: ``blake2b-2:`` covers the values and the attributes (``blake2b:``, values only, is refused).
CHECKSUM_SCHEME = "blake2b-2:"


def _canonical(value):
    """An attribute as netCDF gives it back (numpy scalars and arrays as Python values)."""
    return np.asarray(value).tolist() if isinstance(value, (np.ndarray, np.generic, list, tuple, bool)) else value


def content_checksum(dataset, ignore=()) -> str:
    """A checksum of the dataset's content: every data variable and coordinate (its name, type,
    shape, bytes, strings as UTF-8, and its attributes) and every dataset attribute but the
    checksum itself and those named in ``ignore``, in name order. So a changed value, label,
    profile, command or recorded parameter changes it."""
    digest = hashlib.blake2b(digest_size=16)
    for name in sorted(map(str, dataset.variables)):
        variable = dataset[name]
        values = np.asarray(variable.values)
        text = values.dtype.kind in "OUS"  # strings by their text (an object array's bytes are pointers)
        data = "\0".join(map(str, values.ravel().tolist())).encode() if text else np.ascontiguousarray(values).tobytes()
        digest.update(f"{name}|{'str' if text else values.dtype.str}|{values.shape}|".encode() + data)
        digest.update(_attrs_text(variable.attrs).encode())
    skipped = {CHECKSUM_ATTR, *ignore}
    digest.update(_attrs_text({k: v for k, v in dataset.attrs.items() if k not in skipped}).encode())
    return CHECKSUM_SCHEME + digest.hexdigest()


def _attrs_text(attrs) -> str:
    return json.dumps({str(k): _canonical(v) for k, v in attrs.items()}, sort_keys=True, default=str)


def write_dataset(dataset, out):
    """Write ``dataset`` to netCDF atomically (see :func:`~hazardval.experiments.files.atomic_write`),
    its :func:`content_checksum` in the attribute ``content_checksum`` (also set on ``dataset``).

    The file is made in memory first: HDF5 writing straight onto a full disk can crash
    the process, while the bytes are then written with the disk-full check of
    ``atomic_write`` (one-line :class:`~hazardval.experiments.files.WriteError`).
    """
    dataset.attrs[CHECKSUM_ATTR] = content_checksum(dataset)
    import dask

    # The data are in memory: no dask scheduler is involved, in particular not a default
    # distributed client (xarray would ask it for a lock on the in-memory target).
    with dask.config.set(scheduler="synchronous"):
        data = dataset.to_netcdf(engine="h5netcdf")
    atomic_write(out, data)


def load_dataset(path):
    """Open a dataset of hazardval into memory, its content checksum verified.

    Raises
    ------
    OutputError
        One line naming the file when it is not a regular file (a FIFO would block), cannot
        be read as netCDF, carries no ``content_checksum`` (or one of the values-only scheme of
        earlier versions), or its values or attributes do not match it.
    """
    import xarray as xr

    kind = describe(Path(path).resolve())  # a link is read through; a FIFO would block the reader
    if kind is not None or not Path(path).exists():
        raise OutputError(f"dataset {path} must be an existing regular file; it is {kind or 'missing'}")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as dataset:
            dataset = dataset.load()
    except (OSError, ValueError, KeyError, TypeError) as error:
        reason = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise OutputError(f"{path} is not a readable netCDF dataset ({reason})") from None
    recorded = dataset.attrs.get(CHECKSUM_ATTR)
    remedy = "make it again (run the command that wrote it)"
    if not isinstance(recorded, str) or not recorded.startswith(CHECKSUM_SCHEME):
        what = "has no content checksum" if recorded is None else "has a checksum of an older scheme (values only)"
        raise OutputError(f"dataset {path} {what}, so its values and attributes cannot be verified", remedy=remedy)
    if recorded != content_checksum(dataset):
        raise OutputError(f"dataset {path} is damaged or edited: its values or attributes do not match its "
                          "content checksum", remedy=remedy)
    return dataset

