"""Experiments: the paper's Stage 1 / Stage 2 sweeps as self-describing xarray datasets.

- :mod:`~hazardval.experiments.stages`: the stages as data (Table 1);
- :mod:`~hazardval.experiments.sweep`: the sweep engine (chunks, checkpoints, local or dask
  workers) and the dataset it writes.
"""

from .stages import FACETS, SCENARIO_KEYS, STAGES, Stage, check_scenario_keys, stage
from .sweep import (
    FORMAT_VERSION,
    SEEDS_PER_CHUNK,
    VOLATILE_ATTRS,
    Checkpoint,
    CheckpointError,
    check_writable,
    chunks_of,
    fingerprint,
    load_dataset,
    run_chunk,
    run_stage,
    run_sweep,
    scenarios_of,
    to_dataset,
    validate_stage,
    write_dataset,
)

__all__ = [
    "FACETS", "FORMAT_VERSION", "SCENARIO_KEYS", "SEEDS_PER_CHUNK", "STAGES", "VOLATILE_ATTRS",
    "Checkpoint", "CheckpointError", "Stage", "check_scenario_keys", "check_writable", "chunks_of",
    "fingerprint", "load_dataset", "run_chunk", "run_stage", "run_sweep", "scenarios_of", "stage",
    "to_dataset", "validate_stage", "write_dataset",
]
