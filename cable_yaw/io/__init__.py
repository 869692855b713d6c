"""Run artefacts on disk: the log schema (:mod:`.schema`), the HDF5 run log's writer and reader
(:mod:`.runlog`) and the one atomic-write helper (:mod:`.atomic`)."""

from cable_yaw.io.atomic import write_json_atomic
from cable_yaw.io.runlog import RunLog, RunLogError, load_run, write_run
from cable_yaw.io.schema import ROOT_ATTRIBUTES, SCHEMA, SCHEMA_ID, AttrSpec, DatasetSpec, schema_markdown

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
