"""Recordings: numpy arrays of a run, the raw frame log, CSV/JSON files and replay."""

from syncgraph.recording.files import csv_columns, read_csv, run_metadata, run_paths, save_run, write_csv
from syncgraph.recording.model import Recording, from_telemetry
from syncgraph.recording.sglog import SglogWriter, read_sglog

__all__ = ["Recording", "SglogWriter", "csv_columns", "from_telemetry", "read_csv", "read_sglog",
           "run_metadata", "run_paths", "save_run", "write_csv"]
