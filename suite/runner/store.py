"""The results store: one SQLite file per output folder (``DIR/results.sqlite``).

Tables (schema version :data:`~suite.runner.schema.SCHEMA_VERSION`, kept in ``PRAGMA
user_version``): ``runs``, ``iterations``, ``target_hits`` and ``manifest``, their columns
the fields of the records (:mod:`suite.runner.schema`); rows are read back by column name.

One process writes (the sweep's driver); every change is one transaction; the journal is
WAL so readers (``reach leaderboard`` during a sweep) never block the writer. A file whose
version or tables differ from this schema is refused with a :class:`ReachError`, and so is
any SQLite error (a corrupted file): one line naming the file.

A new file is made under a temporary name and renamed into place with its schema, so a
``results.sqlite`` is never a half-made one; an empty (zero-byte) file is therefore
refused by the writer as it is by the readers, never taken for a new one. Readers open
the file read-only; where the folder cannot be written (a read-only mount, another
user's folder), SQLite cannot make the WAL's shared-memory file, and a file without a
write-ahead log beside it is then opened ``immutable`` (no sweep can be writing it).

>>> store = open_results("results/quick")
>>> rows = store.runs(task="viapoint", status="finished")
"""

from __future__ import annotations

import functools
import json
import os
import sqlite3
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Protocol
from urllib.parse import quote

from suite.errors import ReachError
from suite.runner.records import IterationRecord, RunKey, RunRow, RunSummary
from suite.runner.schema import (
    EXPECTED_COLUMNS,
    ITERATION_FIELDS,
    KEY_FIELDS,
    RESULTS_FILE,
    SCHEMA,
    SCHEMA_VERSION,
    SUMMARY_FIELDS,
    _theta_array,
    _theta_blob,
)


class Store(Protocol):
    """What every report reads: a folder's :class:`ResultsStore`, an archive or a folder
    merged with archives (:mod:`suite.runner.reference`); ``path``: its file or folder."""

    path: Path

    def manifest(self) -> dict[str, Any]:
        """What made the runs (:mod:`suite.runner.manifest`)."""
        ...

    def runs(self, task: str | None = None, optimizer: str | None = None,
             status: str | None = None, instance: int | None = None) -> list[RunRow]:
        """The runs, in the run key's order (of ``task``, ... where given)."""
        ...

    def iterations(self, run_id: int) -> list[IterationRecord]:
        """The stored iterations of run ``run_id`` (none for an archive's rows)."""
        ...

    def close(self) -> None:
        """Let the file go."""
        ...


def _sqlite_errors(method):
    """Turn any ``sqlite3.Error`` of a store method into one ReachError naming the file."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except sqlite3.Error as exc:
            raise ReachError(f"{self.path}: results file error ({exc})") from exc

    return wrapper


class ResultsStore:
    """The SQLite results file at ``path`` (created with the schema if missing).

    Raises:
        ReachError: the file is not an SQLite database, is damaged, or has another schema.
    """

    def __init__(self, path: str | Path, *, readonly: bool = False) -> None:
        self.path = Path(path)
        self._db: sqlite3.Connection | None = None
        if readonly and not self.path.is_file():
            raise ReachError(f"{self.path}: no results file here")
        if self.path.is_file() and self.path.stat().st_size == 0:
            raise ReachError(f"{self.path}: an empty file (0 bytes), not a results file; "
                             "delete it or use another output folder")
        try:
            if not readonly and not self.path.exists():
                self._create()
            self._open(readonly)
        except sqlite3.Error as exc:
            self.close()
            raise ReachError(f"{self.path}: not a readable results file ({exc})") from exc
        except ReachError:
            self.close()
            raise

    def _create(self) -> None:
        """Make the file with its schema under a temporary name, then link it into place."""
        temp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        temp.unlink(missing_ok=True)
        try:
            db = sqlite3.connect(temp)
            try:
                with db:
                    db.execute("PRAGMA journal_mode = WAL")
                    db.executescript(SCHEMA)
                    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            finally:
                db.close()  # the last connection checkpoints and removes the -wal file
            try:
                os.link(temp, self.path)  # never replaces a file made meanwhile
            except FileExistsError:
                pass
        finally:
            temp.unlink(missing_ok=True)

    def _connect_readonly(self) -> sqlite3.Connection:
        uri = f"file:{quote(str(self.path))}?mode=ro"  # a '?' or '#' in a folder name
        try:
            db = sqlite3.connect(uri, uri=True, timeout=30.0)
            db.execute("PRAGMA user_version").fetchone()  # opens the WAL's -shm file
            return db
        except sqlite3.OperationalError as exc:
            # EROFS: "unable to open database file"; EACCES: "attempt to write a readonly
            # database" (SQLite could not make the -shm file beside it)
            if "unable to open" not in str(exc) and "readonly database" not in str(exc):
                raise
            wal = self.path.with_name(self.path.name + "-wal")
            if wal.exists() and wal.stat().st_size > 0:
                raise ReachError(
                    f"{self.path}: cannot open it read-only ({exc}): the folder cannot be "
                    f"written and a write-ahead log ({wal.name}) is beside it (a sweep writing "
                    "or killed); copy the folder somewhere writable"
                ) from exc
        # an unwritable folder: no -shm can be made, and with no log no writer is there
        return sqlite3.connect(f"{uri}&immutable=1", uri=True, timeout=30.0)

    def _open(self, readonly: bool) -> None:
        if readonly:
            self._db = self._connect_readonly()
        else:
            self._db = sqlite3.connect(self.path, timeout=30.0)
        self._db.row_factory = sqlite3.Row
        self._db.execute("PRAGMA foreign_keys = ON")
        version = self._db.execute("PRAGMA user_version").fetchone()[0]
        tables = self._db.execute(
            "SELECT count(*) FROM sqlite_master WHERE type = 'table'"
        ).fetchone()[0]
        if version == 0 and tables == 0 and not readonly:
            with self._db:
                self._db.execute("PRAGMA journal_mode = WAL")
                self._db.executescript(SCHEMA)
                self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        elif version != SCHEMA_VERSION:
            raise ReachError(
                f"{self.path}: results schema version {version}, this reach reads version "
                f"{SCHEMA_VERSION}; use another output folder"
            )
        self._check_tables()
        if not readonly:
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute("PRAGMA synchronous = NORMAL")

    def _check_tables(self) -> None:
        """Refuse a file whose tables or columns differ from :data:`EXPECTED_COLUMNS`."""
        for table, expected in EXPECTED_COLUMNS.items():
            got = tuple(r[1] for r in self._db.execute(f"PRAGMA table_info({table})"))
            if not got:
                raise ReachError(f"{self.path}: not a results file of this schema (no table "
                                 f"{table!r}); use another output folder")
            missing = [c for c in expected if c not in got]
            extra = [c for c in got if c not in expected]
            if missing or extra:
                what = "; ".join(filter(None, [
                    f"missing columns {', '.join(missing)}" if missing else "",
                    f"unknown columns {', '.join(extra)}" if extra else "",
                ]))
                raise ReachError(f"{self.path}: table {table!r} differs from this schema "
                                 f"({what}); use another output folder")

    # -- life cycle ----------------------------------------------------------------------
    def close(self) -> None:
        """Close the connection."""
        if self._db is not None:
            self._db.close()
            self._db = None

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """One transaction: committed on success, rolled back on any exception."""
        with self._db:
            yield self._db

    # -- writing (the driver only) -------------------------------------------------------
    @_sqlite_errors
    def start_run(self, key: RunKey, versions: dict[str, str]) -> int:
        """Mark ``key`` as running from scratch and return its id.

        An unfinished row of the same key (``running`` or ``failed``) is reset and its
        partial iterations and hits deleted, in the same transaction.
        """
        with self.transaction() as db:
            run_id = self._run_id(db, key)
            stamp = json.dumps(versions, sort_keys=True)
            if run_id is not None:
                db.execute("DELETE FROM iterations WHERE run_id = ?", (run_id,))
                db.execute("DELETE FROM target_hits WHERE run_id = ?", (run_id,))
                cleared = ", ".join(f"{f}=NULL" for f in SUMMARY_FIELDS)
                db.execute(f"UPDATE runs SET status='running', versions=?, started=?, {cleared} "
                           "WHERE id=?", (stamp, time.time(), run_id))
                return run_id
            cols = (*KEY_FIELDS, "status", "versions", "started")
            cur = db.execute(
                f"INSERT INTO runs ({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))})",
                (*(getattr(key, f) for f in KEY_FIELDS), "running", stamp, time.time()),
            )
            return int(cur.lastrowid)

    @staticmethod
    def _run_id(db: sqlite3.Connection, key: RunKey) -> int | None:
        where = " AND ".join(f"{f}=?" for f in KEY_FIELDS)
        row = db.execute(f"SELECT id FROM runs WHERE {where}",
                         tuple(getattr(key, f) for f in KEY_FIELDS)).fetchone()
        return None if row is None else int(row[0])

    @staticmethod
    def _insert_iterations(db: sqlite3.Connection, run_id: int,
                           records: Iterable[IterationRecord]) -> None:
        db.executemany(
            f"INSERT INTO iterations (run_id, {', '.join(ITERATION_FIELDS)}) "
            f"VALUES (?{', ?' * len(ITERATION_FIELDS)})",
            [(run_id, *(getattr(r, f) for f in ITERATION_FIELDS)) for r in records],
        )

    @_sqlite_errors
    def add_iterations(self, run_id: int, records: Iterable[IterationRecord]) -> None:
        """Append iteration records of a running run (one transaction)."""
        with self.transaction() as db:
            self._insert_iterations(db, run_id, records)

    @_sqlite_errors
    def finish_run(
        self, run_id: int, summary: RunSummary, records: Iterable[IterationRecord] = ()
    ) -> None:
        """Store the last ``records``, the hits and the end of run ``run_id`` (one transaction)."""
        values = [getattr(summary, f) for f in SUMMARY_FIELDS]
        values[SUMMARY_FIELDS.index("best_theta")] = _theta_blob(summary.best_theta)
        with self.transaction() as db:
            self._insert_iterations(db, run_id, records)
            db.executemany(
                "INSERT INTO target_hits (run_id, target, episodes, wall_time) "
                "VALUES (?, ?, ?, ?)",
                [(run_id, float(t), e, summary.hit_times.get(t))
                 for t, e in summary.hits.items()],
            )
            assignments = ", ".join(f"{f}=?" for f in SUMMARY_FIELDS)
            db.execute(f"UPDATE runs SET status=?, {assignments} WHERE id=?",
                       (summary.status, *values, run_id))

    @_sqlite_errors
    def write_manifest(self, manifest: dict[str, Any]) -> None:
        """Replace the folder's manifest (values stored as JSON)."""
        with self.transaction() as db:
            db.execute("DELETE FROM manifest")
            db.executemany("INSERT INTO manifest (key, value) VALUES (?, ?)",
                           [(k, json.dumps(v, sort_keys=True)) for k, v in manifest.items()])

    # -- reading -------------------------------------------------------------------------
    @_sqlite_errors
    def manifest(self) -> dict[str, Any]:
        """The folder's manifest (empty if none was written)."""
        rows = self._db.execute("SELECT key, value FROM manifest ORDER BY key").fetchall()
        return {r["key"]: json.loads(r["value"]) for r in rows}

    @_sqlite_errors
    def status(self, key: RunKey) -> str | None:
        """``running`` / ``finished`` / ``failed`` of ``key``, or None if never started."""
        where = " AND ".join(f"{f}=?" for f in KEY_FIELDS)
        row = self._db.execute(f"SELECT status FROM runs WHERE {where}",
                               tuple(getattr(key, f) for f in KEY_FIELDS)).fetchone()
        return None if row is None else str(row[0])

    @_sqlite_errors
    def delete_runs(self, optimizer: str) -> int:
        """Delete every run of ``optimizer`` with its iterations and hits (``--rerun``: its
        code changed); how many runs went."""
        with self.transaction() as db:
            ids = [r[0] for r in db.execute("SELECT id FROM runs WHERE optimizer=?",
                                            (optimizer,))]
            for table in ("iterations", "target_hits"):
                db.executemany(f"DELETE FROM {table} WHERE run_id=?", [(i,) for i in ids])
            db.execute("DELETE FROM runs WHERE optimizer=?", (optimizer,))
        return len(ids)

    @_sqlite_errors
    def finished_keys(self) -> set[RunKey]:
        """Keys of every finished run."""
        rows = self._db.execute(f"SELECT {', '.join(KEY_FIELDS)} FROM runs "
                                "WHERE status='finished'")
        return {RunKey(**dict(r)) for r in rows}

    @_sqlite_errors
    def runs(
        self, task: str | None = None, optimizer: str | None = None, status: str | None = None,
        instance: int | None = None,
    ) -> list[RunRow]:
        """Rows of ``runs`` (filtered) with their hits, ordered by their key."""
        filters = {k: v for k, v in (("task", task), ("optimizer", optimizer),
                                     ("status", status), ("instance", instance))
                   if v is not None}
        where = " AND ".join(f"{k}=?" for k in filters) or "1=1"
        rows = self._db.execute(
            f"SELECT * FROM runs WHERE {where} ORDER BY {', '.join(KEY_FIELDS)}",
            tuple(filters.values()),
        ).fetchall()
        hits: dict[int, dict[float, int | None]] = {}
        times: dict[int, dict[float, float | None]] = {}
        for h in self._db.execute(
            "SELECT run_id, target, episodes, wall_time FROM target_hits WHERE run_id IN "
            f"(SELECT id FROM runs WHERE {where}) ORDER BY run_id, target DESC",
            tuple(filters.values()),
        ):
            hits.setdefault(h["run_id"], {})[float(h["target"])] = h["episodes"]
            times.setdefault(h["run_id"], {})[float(h["target"])] = h["wall_time"]
        return [self._row(r, hits.get(r["id"], {}), times.get(r["id"], {})) for r in rows]

    @staticmethod
    def _row(r: sqlite3.Row, hits: dict[float, int | None],
             hit_times: dict[float, float | None]) -> RunRow:
        values = {f: r[f] for f in SUMMARY_FIELDS}
        values["best_theta"] = _theta_array(values["best_theta"])
        summary = RunSummary(status=r["status"], hits=hits, hit_times=hit_times, **values)
        return RunRow(id=r["id"], key=RunKey(**{f: r[f] for f in KEY_FIELDS}),
                      status=r["status"], versions=json.loads(r["versions"]),
                      started=r["started"], summary=summary)

    @_sqlite_errors
    def iterations(self, run_id: int) -> list[IterationRecord]:
        """Iteration records of run ``run_id``, in order."""
        rows = self._db.execute(
            f"SELECT {', '.join(ITERATION_FIELDS)} FROM iterations WHERE run_id=? "
            "ORDER BY iteration", (run_id,),
        ).fetchall()
        return [IterationRecord(**dict(r)) for r in rows]


def results_path(out_dir: str | Path) -> Path:
    """``DIR/results.sqlite``."""
    return Path(out_dir) / RESULTS_FILE


def open_results(out_dir: str | Path, *, create: bool = False) -> ResultsStore:
    """The results store of output folder ``out_dir``.

    Args:
        out_dir: the sweep's output folder.
        create: create the folder and the file if missing (the runner); otherwise the
            file must exist and is opened read-only (leaderboards, rendering).
    """
    if not isinstance(out_dir, str | os.PathLike) or not os.fspath(out_dir):
        # Path("") is the working directory: refuse instead of reading or writing there
        raise ReachError(f"out_dir: expected a results folder, got {out_dir!r}")
    out_dir = Path(out_dir)
    if create:
        out_dir.mkdir(parents=True, exist_ok=True)
        return ResultsStore(results_path(out_dir))
    if not out_dir.is_dir():
        raise ReachError(f"{out_dir}: no such results folder")
    return ResultsStore(results_path(out_dir), readonly=True)


# the record classes are imported from suite.runner.records, not re-exported from here
__all__ = [
    "EXPECTED_COLUMNS", "KEY_FIELDS", "RESULTS_FILE", "ResultsStore", "SCHEMA_VERSION",
    "Store", "open_results", "results_path",
]
