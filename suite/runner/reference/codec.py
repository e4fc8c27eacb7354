"""An archive's board files: one JSON line per run, checked field by field on the way in.

A line holds the run's key, its status, its summary (no ``best_theta``) and its target
hits ``[[target, episodes, wall seconds], ...]``. Floats are written by ``repr`` (exact
round trip), lines sorted by run key, gzip with a zero time stamp: the same runs give the
same bytes, so a board's SHA-256 in the manifest names its content.

Reading is strict: every damage (a truncated gzip, a line that is no JSON object, a field
missing or of the wrong type or NaN, a row of another board) is one :class:`ReachError` naming
the file, the line and the field.
"""

from __future__ import annotations

import gzip
import hashlib
import json
import math
import types
import typing
import zlib
from dataclasses import fields
from pathlib import Path
from typing import Any

from suite.errors import ReachError
from suite.runner.records import RunKey, RunRow, RunSummary

BOARD_SUFFIX = ".jsonl.gz"
SUMMARY_KEYS = tuple(f.name for f in fields(RunSummary)
                     if f.name not in ("status", "hits", "hit_times", "best_theta"))
STATUSES = ("finished", "failed")
_KEY_FIELDS = tuple(f.name for f in fields(RunKey))
_HINTS = {**typing.get_type_hints(RunKey), **typing.get_type_hints(RunSummary)}


def board_file(directory: Path, task: str) -> Path:
    """The board file of ``task`` in an archive folder."""
    return directory / f"{task}{BOARD_SUFFIX}"


def board_task(path: Path) -> str:
    """The task a board file holds, from its name."""
    return path.name[: -len(BOARD_SUFFIX)]


def digest(data: bytes) -> str:
    """The SHA-256 of a board file's bytes (what the manifest records)."""
    return hashlib.sha256(data).hexdigest()


def row_json(row: RunRow) -> str:
    """One archive line of ``row``: key, status, summary (no best_theta), hits."""
    s = row.summary
    data: dict[str, Any] = {**row.key.as_dict(), "status": row.status}
    data.update({k: getattr(s, k) for k in SUMMARY_KEYS})
    data["hits"] = [[t, s.hits[t], s.hit_times.get(t)] for t in sorted(s.hits, reverse=True)]
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


def encode_board(rows: list[RunRow]) -> bytes:
    """The bytes of a board file holding ``rows`` (in the order given)."""
    return gzip.compress("".join(row_json(r) + "\n" for r in rows).encode(), mtime=0)


def _kinds(hint: Any) -> tuple[type, ...]:
    args = typing.get_args(hint) if isinstance(hint, types.UnionType) else (hint,)
    return tuple(type(None) if a is type(None) else a for a in args)


def _expected(kinds: tuple[type, ...]) -> str:
    words = {int: "an integer", float: "a number", str: "a string", type(None): "null"}
    return " or ".join(words.get(k, k.__name__) for k in kinds)


def _typed(value: Any, kinds: tuple[type, ...]) -> bool:
    if isinstance(value, bool):
        return False
    if float in kinds and isinstance(value, int):
        return True
    return isinstance(value, kinds)


def row_of(line: str, where: str, row_id: int = 0) -> RunRow:
    """The :class:`RunRow` of an archive line (``best_theta`` None, no iterations).

    ``where`` (``FILE: line N``) starts every error's message."""
    try:
        data = json.loads(line)
    except ValueError as exc:
        raise ReachError(f"{where}: not a JSON line ({exc})") from None
    if not isinstance(data, dict):
        raise ReachError(f"{where}: expected a JSON object, got {type(data).__name__}")

    def field(name: str, kinds: tuple[type, ...]) -> Any:
        if name not in data:
            raise ReachError(f"{where}: field {name!r} is missing")
        value = data[name]
        if isinstance(value, float) and math.isnan(value):  # json reads NaN; no run writes it
            raise ReachError(f"{where}: field {name!r}: NaN where a number is due")
        if not _typed(value, kinds):
            raise ReachError(f"{where}: field {name!r}: expected {_expected(kinds)}, "
                             f"got {value!r}")
        return value  # as written: a rebuild from these rows gives the same bytes

    key = RunKey(**{f: field(f, _kinds(_HINTS[f])) for f in _KEY_FIELDS})
    status = field("status", (str,))
    if status not in STATUSES:
        raise ReachError(f"{where}: field 'status': expected one of {STATUSES}, got {status!r}")
    summary = {k: field(k, _kinds(_HINTS[k])) for k in SUMMARY_KEYS}
    hits_list = field("hits", (list,))
    hits: dict[float, int | None] = {}
    times: dict[float, float | None] = {}
    for i, hit in enumerate(hits_list):
        if (not isinstance(hit, list) or len(hit) != 3 or not _typed(hit[0], (float,))
                or not _typed(hit[1], (int, type(None)))
                or not _typed(hit[2], (float, type(None)))
                or any(isinstance(v, float) and math.isnan(v) for v in hit)):
            raise ReachError(f"{where}: field 'hits', entry {i}: expected [target, episodes "
                             f"or null, seconds or null], got {hit!r}")
        hits[float(hit[0])], times[float(hit[0])] = hit[1], hit[2]
    return RunRow(id=row_id, key=key, status=status, versions={}, started=None,
                  summary=RunSummary(status=status, hits=hits, hit_times=times, **summary))


def read_board(path: Path) -> tuple[bytes, list[RunRow]]:
    """The bytes of the board file ``path`` and its rows, each checked (see the module doc);
    every row must be of the file's own task."""
    try:
        data = path.read_bytes()
        text = gzip.decompress(data).decode("utf-8")
    except OSError as exc:
        raise ReachError(f"{path}: cannot read it ({getattr(exc, 'strerror', None) or exc})") \
            from None
    except (EOFError, zlib.error, gzip.BadGzipFile) as exc:
        raise ReachError(f"{path}: not a whole gzip file (truncated or damaged: {exc})") \
            from None
    except UnicodeDecodeError as exc:
        raise ReachError(f"{path}: not UTF-8 text inside the gzip ({exc})") from None
    task = board_task(path)
    rows = []
    for n, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        row = row_of(line, f"{path}: line {n}")
        if row.key.task != task:
            raise ReachError(f"{path}: line {n}: field 'task': {row.key.task!r} in the board "
                             f"file of {task!r}")
        rows.append(row)
    return data, rows
