"""Run artefacts on disk: the HDF5 run log (schema ``cable-yaw/1``) and atomic JSON files."""

from cable_yaw.io.runlog import (
    ROOT_ATTRIBUTES,
    SCHEMA,
    SCHEMA_ID,
    AttrSpec,
    DatasetSpec,
    RunLog,
    RunLogError,
    load_run,
    schema_markdown,
    write_json_atomic,
    write_run,
)

__all__ = [
    "ROOT_ATTRIBUTES",
    "SCHEMA",
    "SCHEMA_ID",
    "AttrSpec",
    "DatasetSpec",
    "RunLog",
    "RunLogError",
    "load_run",
    "schema_markdown",
    "write_json_atomic",
    "write_run",
]
