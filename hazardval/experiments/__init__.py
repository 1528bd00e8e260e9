"""Experiments: the paper's Stage 1 / Stage 2 sweeps as self-describing xarray datasets.

- :mod:`~hazardval.experiments.stages`: the stages as data (Table 1);
- :mod:`~hazardval.experiments.sweep`: the sweep engine (chunks, checkpoints, local or dask workers);
- :mod:`~hazardval.experiments.schema`: the dataset layout (dims, CF attributes, provenance);
- :mod:`~hazardval.experiments.cost`: the cost of a sweep, estimated and checked before any work;
- :mod:`~hazardval.experiments.backends`: local workers (they die with their parent) and dask (bounded failures);
- :mod:`~hazardval.experiments.files`: atomic writes, output locks and early checks of output paths;
- :mod:`~hazardval.experiments.checkpoint`: the one checkpoint store (checksummed, locked, manifest-checked);
- :mod:`~hazardval.experiments.progress`: progress bars on a terminal, plain lines in a log.
"""

from .stages import FACETS, SCENARIO_KEYS, STAGES, Stage, check_scenario_keys, stage
from .cost import Estimate, Limits
from .checkpoint import CheckpointError, CheckpointStore, checkpointed
from .files import LockedError, WriteError, atomic_write, check_writable, output_lock
from .schema import (
    DIMS,
    FORMAT_VERSION,
    FAMILY,
    OBJECTIVE_DIM,
    SCENARIO_DIMS,
    VOLATILE_ATTRS,
    load_dataset,
    scenario_parameters,
    to_dataset,
    write_dataset,
)
from .sweep import (
    SEEDS_PER_CHUNK,
    chunks_of,
    estimate_cost,
    fingerprint,
    run_chunk,
    run_stage,
    run_sweep,
    scenarios_of,
    validate_stage,
)

__all__ = [
    "DIMS", "FAMILY", "OBJECTIVE_DIM", "SCENARIO_DIMS", "atomic_write", "load_dataset", "scenario_parameters",
    "FACETS", "FORMAT_VERSION", "SCENARIO_KEYS", "SEEDS_PER_CHUNK", "STAGES", "VOLATILE_ATTRS",
    "CheckpointError", "CheckpointStore", "checkpointed", "Estimate", "Limits", "LockedError", "Stage", "WriteError", "estimate_cost",
    "output_lock", "check_scenario_keys", "check_writable", "chunks_of",
    "fingerprint", "run_chunk", "run_stage", "run_sweep", "scenarios_of", "stage",
    "to_dataset", "validate_stage", "write_dataset",
]
