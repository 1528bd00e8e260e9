"""Experiments: the paper's Stage 1 / Stage 2 sweeps as self-describing xarray datasets.

- :mod:`~hazardval.experiments.stages`: the stages as data (Table 1);
- :mod:`~hazardval.experiments.sweep`: the sweep engine (chunks, checkpoints, local or dask workers);
- :mod:`~hazardval.experiments.schema`: the dataset layout (dims, CF attributes, provenance);
- :mod:`~hazardval.experiments.files`: atomic writes and early checks of output paths.
"""

from .stages import FACETS, SCENARIO_KEYS, STAGES, Stage, check_scenario_keys, stage
from .files import atomic_write, check_writable
from .schema import (
    DIMS,
    FORMAT_VERSION,
    METHOD_DIM,
    SCENARIO_DIMS,
    VOLATILE_ATTRS,
    load_dataset,
    scenario_parameters,
    to_dataset,
    upgrade,
    write_dataset,
)
from .sweep import (
    SEEDS_PER_CHUNK,
    Checkpoint,
    CheckpointError,
    chunks_of,
    fingerprint,
    run_chunk,
    run_stage,
    run_sweep,
    scenarios_of,
    validate_stage,
)

__all__ = [
    "DIMS", "METHOD_DIM", "SCENARIO_DIMS", "atomic_write", "load_dataset", "scenario_parameters", "upgrade",
    "FACETS", "FORMAT_VERSION", "SCENARIO_KEYS", "SEEDS_PER_CHUNK", "STAGES", "VOLATILE_ATTRS",
    "Checkpoint", "CheckpointError", "Stage", "check_scenario_keys", "check_writable", "chunks_of",
    "fingerprint", "run_chunk", "run_stage", "run_sweep", "scenarios_of", "stage",
    "to_dataset", "validate_stage", "write_dataset",
]
