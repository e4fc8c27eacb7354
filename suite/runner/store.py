"""The results store: one SQLite file per output folder (``DIR/results.sqlite``).

Layout (schema version :data:`SCHEMA_VERSION`, kept in ``PRAGMA user_version``):

``runs``
    one row per run, identified by ``(task, optimizer, options, seed, budget)`` where
    ``options`` is the canonical JSON of the optimiser options (sorted keys). Columns:
    ``status`` (``running`` / ``finished`` / ``failed``), ``error`` (text of a failure),
    ``stop_reason`` (``budget`` or the optimiser's ``stop()`` reason), ``versions`` (JSON of
    the suite, mujoco, dm_control, cmaes and numpy versions), ``started`` / ``ended``
    (Unix times), ``dim``, ``episodes`` (spent), ``iterations``, ``best_return``,
    ``final_return`` (mean return of the last iteration), ``solved_at`` (1-based index of
    the first episode that reached the task's target, NULL if none) and ``best_theta``
    (float64 blob of the best parameter vector seen); ``time_total``, ``time_evaluate``
    and ``time_optimizer`` (seconds of the run in the worker: all, in ``obj.evaluate``,
    in ``opt.ask``, ``opt.tell`` and ``opt.stop``; the rest is the runner's own overhead).
``iterations``
    one row per iteration of a run: ``episodes`` (so far), ``best_return`` and
    ``mean_return`` of the iteration, ``best_so_far``, ``solved_at`` (so far, as above),
    ``mean_norm`` (``|mean|``), ``sigma`` (``sqrt(trace(cov) / dim)``), ``entropy``
    (of the Gaussian search distribution, nats) and ``wall_time`` (seconds since the run
    started).

One process writes (the sweep's driver); every change is one transaction; the journal is
WAL so readers (``reach leaderboard`` during a sweep) never block the writer. A file of
another schema version is refused with a :class:`~suite.errors.ReachError`.

>>> store = open_results("results/quick")
>>> best = store.best_runs(task="viapoint")       # one BestRun per finished run
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from suite.errors import ReachError

SCHEMA_VERSION = 1
RESULTS_FILE = "results.sqlite"

_SCHEMA = """
CREATE TABLE runs (
    id           INTEGER PRIMARY KEY,
    task         TEXT    NOT NULL,
    optimizer    TEXT    NOT NULL,
    options      TEXT    NOT NULL,
    seed         INTEGER NOT NULL,
    budget       INTEGER NOT NULL,
    status       TEXT    NOT NULL CHECK (status IN ('running', 'finished', 'failed')),
    error        TEXT,
    stop_reason  TEXT,
    versions     TEXT    NOT NULL,
    started      REAL,
    ended        REAL,
    dim          INTEGER,
    episodes     INTEGER,
    iterations   INTEGER,
    best_return  REAL,
    final_return REAL,
    solved_at    INTEGER,
    best_theta   BLOB,
    time_total   REAL,
    time_evaluate REAL,
    time_optimizer REAL,
    UNIQUE (task, optimizer, options, seed, budget)
);
CREATE TABLE iterations (
    run_id      INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
    iteration   INTEGER NOT NULL,
    episodes    INTEGER NOT NULL,
    best_return REAL    NOT NULL,
    mean_return REAL    NOT NULL,
    best_so_far REAL    NOT NULL,
    solved_at   INTEGER,
    mean_norm   REAL,
    sigma       REAL,
    entropy     REAL,
    wall_time   REAL    NOT NULL,
    PRIMARY KEY (run_id, iteration)
) WITHOUT ROWID;
"""

ITERATION_FIELDS = (
    "iteration", "episodes", "best_return", "mean_return", "best_so_far", "solved_at",
    "mean_norm", "sigma", "entropy", "wall_time",
)


def canonical_options(options: dict[str, Any] | None) -> str:
    """The canonical JSON of optimiser options (sorted keys, no spaces): part of a run's key."""
    return json.dumps(options or {}, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class RunKey:
    """What identifies a run: ``(task, optimizer, options JSON, seed, budget)``."""

    task: str
    optimizer: str
    options: str  # canonical JSON, see canonical_options
    seed: int
    budget: int

    @property
    def options_dict(self) -> dict[str, Any]:
        return json.loads(self.options)

    def label(self) -> str:
        """``task/optimizer[options]/seed``, for progress lines and errors."""
        opts = "" if self.options == "{}" else self.options
        return f"{self.task}/{self.optimizer}{opts}/seed {self.seed}"


@dataclass(frozen=True)
class IterationRecord:
    """One iteration of a run, as stored in ``iterations`` (see the module doc)."""

    iteration: int
    episodes: int
    best_return: float
    mean_return: float
    best_so_far: float
    solved_at: int | None
    mean_norm: float
    sigma: float
    entropy: float
    wall_time: float

    def row(self) -> tuple:
        return tuple(getattr(self, f) for f in ITERATION_FIELDS)


@dataclass
class RunSummary:
    """The end of a run, as stored in ``runs`` (see the module doc)."""

    status: str  # finished | failed
    dim: int | None = None
    episodes: int = 0
    iterations: int = 0
    best_return: float | None = None
    final_return: float | None = None
    solved_at: int | None = None
    best_theta: np.ndarray | None = None
    stop_reason: str | None = None
    error: str | None = None
    ended: float = field(default_factory=time.time)
    time_total: float | None = None
    time_evaluate: float | None = None
    time_optimizer: float | None = None


@dataclass(frozen=True)
class BestRun:
    """The best parameter vector of one finished run (what rendering needs)."""

    task: str
    optimizer: str
    options: dict[str, Any]
    seed: int
    theta: np.ndarray
    best_return: float
    budget: int = 0
    solved_at: int | None = None
    run_id: int = 0


@dataclass(frozen=True)
class RunRow:
    """A row of ``runs`` as read back (``options`` parsed, ``best_theta`` as an array)."""

    id: int
    key: RunKey
    status: str
    error: str | None
    stop_reason: str | None
    versions: dict[str, str]
    started: float | None
    ended: float | None
    dim: int | None
    episodes: int | None
    iterations: int | None
    best_return: float | None
    final_return: float | None
    solved_at: int | None
    best_theta: np.ndarray | None
    time_total: float | None = None
    time_evaluate: float | None = None
    time_optimizer: float | None = None


def _theta_blob(theta: np.ndarray | None) -> bytes | None:
    if theta is None:
        return None
    return np.ascontiguousarray(theta, dtype="<f8").tobytes()


def _theta_array(blob: bytes | None) -> np.ndarray | None:
    return None if blob is None else np.frombuffer(blob, dtype="<f8").copy()


class ResultsStore:
    """The SQLite results file at ``path`` (created with the schema if missing).

    Raises:
        ReachError: the file is not an SQLite database, or has another schema version.
    """

    def __init__(self, path: str | Path, *, readonly: bool = False) -> None:
        self.path = Path(path)
        if readonly and not self.path.is_file():
            raise ReachError(f"{self.path}: no results file here (run `reach run --out DIR` first)")
        try:
            if readonly:
                self._db = sqlite3.connect(f"file:{self.path}?mode=ro", uri=True, timeout=30.0)
            else:
                self._db = sqlite3.connect(self.path, timeout=30.0)
            self._db.execute("PRAGMA foreign_keys = ON")
            version = self._db.execute("PRAGMA user_version").fetchone()[0]
            tables = self._db.execute(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table'"
            ).fetchone()[0]
        except sqlite3.DatabaseError as exc:
            raise ReachError(f"{self.path}: not a results file of reach ({exc})") from exc
        if version == 0 and tables == 0 and not readonly:
            with self._db:
                self._db.execute("PRAGMA journal_mode = WAL")
                self._db.executescript(_SCHEMA)
                self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        elif version != SCHEMA_VERSION:
            self._db.close()
            raise ReachError(
                f"{self.path}: results schema version {version}, this reach reads version "
                f"{SCHEMA_VERSION}; use another --out folder or an older reach"
            )
        if not readonly:
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute("PRAGMA synchronous = NORMAL")

    # -- life cycle ----------------------------------------------------------------------
    def close(self) -> None:
        """Close the connection."""
        self._db.close()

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
    def start_run(self, key: RunKey, versions: dict[str, str]) -> int:
        """Mark ``key`` as running from scratch and return its id.

        An unfinished row of the same key (``running`` or ``failed``) is reset and its
        partial iterations deleted, in the same transaction.
        """
        with self.transaction() as db:
            row = db.execute(
                "SELECT id FROM runs WHERE task=? AND optimizer=? AND options=? AND seed=? "
                "AND budget=?", (key.task, key.optimizer, key.options, key.seed, key.budget),
            ).fetchone()
            if row is not None:
                run_id = int(row[0])
                db.execute("DELETE FROM iterations WHERE run_id = ?", (run_id,))
                db.execute(
                    "UPDATE runs SET status='running', error=NULL, stop_reason=NULL, versions=?, "
                    "started=?, ended=NULL, dim=NULL, episodes=NULL, iterations=NULL, "
                    "best_return=NULL, final_return=NULL, solved_at=NULL, best_theta=NULL, "
                    "time_total=NULL, time_evaluate=NULL, time_optimizer=NULL WHERE id=?",
                    (json.dumps(versions, sort_keys=True), time.time(), run_id),
                )
                return run_id
            cur = db.execute(
                "INSERT INTO runs (task, optimizer, options, seed, budget, status, versions, "
                "started) VALUES (?, ?, ?, ?, ?, 'running', ?, ?)",
                (key.task, key.optimizer, key.options, key.seed, key.budget,
                 json.dumps(versions, sort_keys=True), time.time()),
            )
            return int(cur.lastrowid)

    def add_iterations(self, run_id: int, records: Iterable[IterationRecord]) -> None:
        """Append iteration records of a running run (one transaction)."""
        with self.transaction() as db:
            db.executemany(
                f"INSERT INTO iterations (run_id, {', '.join(ITERATION_FIELDS)}) "
                f"VALUES (?{', ?' * len(ITERATION_FIELDS)})",
                [(run_id, *r.row()) for r in records],
            )

    def finish_run(
        self, run_id: int, summary: RunSummary, records: Iterable[IterationRecord] = ()
    ) -> None:
        """Store the last ``records`` and the end of run ``run_id`` (one transaction)."""
        records = list(records)
        with self.transaction() as db:
            if records:
                db.executemany(
                    f"INSERT INTO iterations (run_id, {', '.join(ITERATION_FIELDS)}) "
                    f"VALUES (?{', ?' * len(ITERATION_FIELDS)})",
                    [(run_id, *r.row()) for r in records],
                )
            db.execute(
                "UPDATE runs SET status=?, error=?, stop_reason=?, ended=?, dim=?, episodes=?, "
                "iterations=?, best_return=?, final_return=?, solved_at=?, best_theta=?, "
                "time_total=?, time_evaluate=?, time_optimizer=? WHERE id=?",
                (summary.status, summary.error, summary.stop_reason, summary.ended, summary.dim,
                 summary.episodes, summary.iterations, summary.best_return,
                 summary.final_return, summary.solved_at, _theta_blob(summary.best_theta),
                 summary.time_total, summary.time_evaluate, summary.time_optimizer, run_id),
            )

    # -- reading -------------------------------------------------------------------------
    def status(self, key: RunKey) -> str | None:
        """``running`` / ``finished`` / ``failed`` of ``key``, or None if never started."""
        row = self._db.execute(
            "SELECT status FROM runs WHERE task=? AND optimizer=? AND options=? AND seed=? "
            "AND budget=?", (key.task, key.optimizer, key.options, key.seed, key.budget),
        ).fetchone()
        return None if row is None else str(row[0])

    def finished_keys(self) -> set[RunKey]:
        """Keys of every finished run."""
        rows = self._db.execute(
            "SELECT task, optimizer, options, seed, budget FROM runs WHERE status='finished'"
        )
        return {RunKey(*r) for r in rows}

    def runs(
        self, task: str | None = None, optimizer: str | None = None, status: str | None = None
    ) -> list[RunRow]:
        """Rows of ``runs`` (filtered), ordered by task, optimiser, options, seed, budget."""
        where, params = _where(task=task, optimizer=optimizer, status=status)
        rows = self._db.execute(
            "SELECT id, task, optimizer, options, seed, budget, status, error, stop_reason, "
            "versions, started, ended, dim, episodes, iterations, best_return, final_return, "
            "solved_at, best_theta, time_total, time_evaluate, time_optimizer "
            f"FROM runs{where} "
            "ORDER BY task, optimizer, options, seed, budget", params,
        ).fetchall()
        return [
            RunRow(
                id=r[0], key=RunKey(r[1], r[2], r[3], r[4], r[5]), status=r[6], error=r[7],
                stop_reason=r[8], versions=json.loads(r[9]), started=r[10], ended=r[11],
                dim=r[12], episodes=r[13], iterations=r[14], best_return=r[15],
                final_return=r[16], solved_at=r[17], best_theta=_theta_array(r[18]),
                time_total=r[19], time_evaluate=r[20], time_optimizer=r[21],
            )
            for r in rows
        ]

    def iterations(self, run_id: int) -> list[IterationRecord]:
        """Iteration records of run ``run_id``, in order."""
        rows = self._db.execute(
            f"SELECT {', '.join(ITERATION_FIELDS)} FROM iterations WHERE run_id=? "
            "ORDER BY iteration", (run_id,),
        ).fetchall()
        return [IterationRecord(*r) for r in rows]

    def best_runs(self, task: str | None = None, optimizer: str | None = None) -> list[BestRun]:
        """The best parameter vector of every finished run (filtered by task / optimiser).

        Ordered by task, optimiser, options and then best return, highest first: for each
        ``(task, optimizer)`` the first entry is the best over seeds, e.g.
        ``{(b.task, b.optimizer): b for b in reversed(store.best_runs())}``.
        """
        where, params = _where(task=task, optimizer=optimizer, status="finished")
        rows = self._db.execute(
            "SELECT id, task, optimizer, options, seed, budget, best_return, solved_at, "
            f"best_theta FROM runs{where} AND best_theta IS NOT NULL "
            "ORDER BY task, optimizer, options, best_return DESC, seed", params,
        ).fetchall()
        return [
            BestRun(task=r[1], optimizer=r[2], options=json.loads(r[3]), seed=r[4],
                    theta=_theta_array(r[8]), best_return=float(r[6]), budget=r[5],
                    solved_at=r[7], run_id=r[0])
            for r in rows
        ]


def _where(**filters: Any) -> tuple[str, tuple]:
    items = [(k, v) for k, v in filters.items() if v is not None]
    if not items:
        return " WHERE 1=1", ()
    return " WHERE " + " AND ".join(f"{k}=?" for k, _ in items), tuple(v for _, v in items)


def results_path(out_dir: str | Path) -> Path:
    """``DIR/results.sqlite``."""
    return Path(out_dir) / RESULTS_FILE


def open_results(out_dir: str | Path, *, create: bool = False) -> ResultsStore:
    """The results store of output folder ``out_dir``.

    Args:
        out_dir: the folder given to ``reach run --out``.
        create: create the folder and the file if missing (the runner); otherwise the
            file must exist and is opened read-only (leaderboards, rendering).
    """
    out_dir = Path(out_dir)
    if create:
        out_dir.mkdir(parents=True, exist_ok=True)
        return ResultsStore(results_path(out_dir))
    if not out_dir.is_dir():
        raise ReachError(f"{out_dir}: no such results folder")
    return ResultsStore(results_path(out_dir), readonly=True)


def best_per_task(runs: Sequence[BestRun]) -> dict[tuple[str, str], BestRun]:
    """The best run over seeds (and options) for each ``(task, optimizer)``."""
    best: dict[tuple[str, str], BestRun] = {}
    for run in runs:
        k = (run.task, run.optimizer)
        if k not in best or run.best_return > best[k].best_return:
            best[k] = run
    return best


__all__ = [
    "BestRun", "IterationRecord", "RESULTS_FILE", "ResultsStore", "RunKey", "RunRow",
    "RunSummary", "SCHEMA_VERSION", "best_per_task", "canonical_options", "open_results",
    "results_path",
]
