"""The schema of the results file (:mod:`suite.runner.store`), built from the record
dataclasses of :mod:`suite.runner.records`.

Tables (schema version :data:`SCHEMA_VERSION`, kept in ``PRAGMA user_version``); their
columns are the fields of the records in :mod:`suite.runner.records`, so the SQL below is
built from those dataclasses and rows are read back by column name:

``runs``
    one row per run: the :class:`RunKey` fields (unique together), ``status``
    (``running`` / ``finished`` / ``failed``), ``versions`` (JSON of the libraries that
    decide a run's numbers), ``started`` and the :class:`RunSummary` fields
    (``best_theta`` as a float64 blob).
``iterations``
    one row per iteration of a run: the :class:`IterationRecord` fields.
``target_hits``
    per run and target of its task's ladder, the first episode that reached it and the
    run's wall time then (NULL: never); written with the run's end.
``manifest``
    what produced the folder: the sweep's configuration and runs, the command line, the
    versions (:mod:`suite.runner.manifest`).
"""

from __future__ import annotations

import typing
from dataclasses import fields
from typing import Any

import numpy as np

from suite.runner.records import IterationRecord, RunKey, RunSummary

SCHEMA_VERSION = 3  # 3: instances in the run key, CPU time, wall time per hit
RESULTS_FILE = "results.sqlite"

KEY_FIELDS = tuple(f.name for f in fields(RunKey))
SUMMARY_FIELDS = tuple(f.name for f in fields(RunSummary)
                       if f.name not in ("status", "hits", "hit_times"))
ITERATION_FIELDS = tuple(f.name for f in fields(IterationRecord))


def _sql_type(hint: Any) -> str:
    text = str(hint)
    for marker, sql in (("ndarray", "BLOB"), ("float", "REAL"), ("int", "INTEGER"),
                        ("str", "TEXT")):
        if marker in text:
            return sql
    raise TypeError(f"no SQL type for {hint!r}")


def _columns(cls: type, names: tuple[str, ...]) -> list[str]:
    hints = typing.get_type_hints(cls)
    return [f"{n} {_sql_type(hints[n])}" for n in names]


def _schema() -> str:
    key = _columns(RunKey, KEY_FIELDS)
    summary = _columns(RunSummary, SUMMARY_FIELDS)
    iteration = _columns(IterationRecord, ITERATION_FIELDS)
    runs = ",\n    ".join([
        "id INTEGER PRIMARY KEY", *[c + " NOT NULL" for c in key],
        "status TEXT NOT NULL CHECK (status IN ('running', 'finished', 'failed'))",
        "versions TEXT NOT NULL", "started REAL", *summary,
        f"UNIQUE ({', '.join(KEY_FIELDS)})",
    ])
    iterations = ",\n    ".join([
        "run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE", *iteration,
        "PRIMARY KEY (run_id, iteration)",
    ])
    return (
        f"CREATE TABLE runs (\n    {runs}\n);\n"
        f"CREATE TABLE iterations (\n    {iterations}\n) WITHOUT ROWID;\n"
        "CREATE TABLE target_hits (\n"
        "    run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,\n"
        "    target REAL NOT NULL,\n    episodes INTEGER,\n    wall_time REAL,\n"
        "    PRIMARY KEY (run_id, target)\n) WITHOUT ROWID;\n"
        "CREATE TABLE manifest (\n    key TEXT PRIMARY KEY,\n    value TEXT NOT NULL\n);\n"
    )


SCHEMA = _schema()
EXPECTED_COLUMNS: dict[str, tuple[str, ...]] = {
    "runs": ("id", *KEY_FIELDS, "status", "versions", "started", *SUMMARY_FIELDS),
    "iterations": ("run_id", *ITERATION_FIELDS),
    "target_hits": ("run_id", "target", "episodes", "wall_time"),
    "manifest": ("key", "value"),
}


def _theta_blob(theta: np.ndarray | None) -> bytes | None:
    if theta is None:
        return None
    return np.ascontiguousarray(theta, dtype="<f8").tobytes()


def _theta_array(blob: bytes | None) -> np.ndarray | None:
    return None if blob is None else np.frombuffer(blob, dtype="<f8").copy()
