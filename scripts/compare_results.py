"""Compare two results databases column by column: are the runs bit-for-bit the same?

``python scripts/compare_results.py BEFORE AFTER`` (each a results folder or its
``results.sqlite``). Runs are matched by their key (task, optimiser, options, objective
options, seed, budget, and the instance where the schema has one); for every table
(``runs``, ``iterations``, ``target_hits``) every column is compared by exact equality
(NaN equals NaN, blobs byte by byte), except those that measure the clock or the machine
(:data:`SKIPPED`). Prints one line per optimiser and the columns that differ; exits 1
when anything differs or a run is missing on one side, else 0. Used to show that a
refactor left the numbers unchanged (issue 21).
"""

from __future__ import annotations

import argparse
import math
import sqlite3
import sys
from collections import defaultdict
from pathlib import Path

KEY = ("task", "optimizer", "options", "objective_options", "seed", "budget")
SKIPPED = {
    "runs": {"id", "versions", "started", "ended"},
    "iterations": {"run_id"},
    "target_hits": {"run_id"},
}
"""Columns not compared: row ids and the package versions; besides, every column that
measures the clock (:func:`_is_clock`)."""


def _is_clock(column: str) -> bool:
    """Wall-clock and CPU times: ``time_*``, ``cpu_*``, ``wall_time``."""
    return column.startswith(("time_", "cpu_")) or column == "wall_time"


def _open(path: str) -> sqlite3.Connection:
    p = Path(path)
    if p.is_dir():
        p = p / "results.sqlite"
    if not p.is_file():
        raise SystemExit(f"compare_results: no results database at {p}")
    return sqlite3.connect(f"file:{p}?mode=ro", uri=True)


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def _rows(con: sqlite3.Connection, table: str) -> dict[tuple, dict[str, object]]:
    """Rows of ``table`` by (run key, the table's own key columns)."""
    have = {r[1] for r in con.execute("PRAGMA table_info(runs)")}
    key = [c for c in (*KEY, "instance") if c in have]
    runs = {r[0]: tuple(r[1:]) for r in con.execute(f"SELECT id, {', '.join(key)} FROM runs")}
    cols = [r[1] for r in con.execute(f"PRAGMA table_info({table})")]
    own = {"runs": (), "iterations": ("iteration",), "target_hits": ("target",)}[table]
    out = {}
    for row in con.execute(f"SELECT * FROM {table}"):
        rec = dict(zip(cols, row, strict=True))
        run = rec["id"] if table == "runs" else rec["run_id"]
        out[(runs[run], *(rec[c] for c in own))] = rec
    return out


def compare(before: str, after: str) -> int:
    a, b = _open(before), _open(after)
    failures = 0
    per_opt: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    counts: dict[str, int] = defaultdict(int)
    for table, skipped in SKIPPED.items():
        ra, rb = _rows(a, table), _rows(b, table)
        for key in sorted(set(ra) ^ set(rb), key=str):
            side = "after" if key in ra else "before"
            print(f"{table}: {key} missing {side}")
            failures += 1
        for key in set(ra) & set(rb):
            opt = key[0][1]
            if table == "runs":
                counts[opt] += 1
            for col, va in ra[key].items():
                if col in skipped or _is_clock(col):
                    continue
                if not _same(va, rb[key][col]):
                    per_opt[opt][f"{table}.{col}"] += 1
                    failures += 1
    for opt in sorted(counts):
        diffs = per_opt.get(opt)
        verdict = "identical" if not diffs else "DIFFERS in " + ", ".join(
            f"{c} ({n} rows)" for c, n in sorted(diffs.items()))
        print(f"{opt:20s} {counts[opt]:3d} runs: {verdict}")
    print("bit-for-bit: " + ("yes" if failures == 0 else f"no ({failures} differences)"))
    return 0 if failures == 0 else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before")
    ap.add_argument("after")
    args = ap.parse_args(argv)
    return compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
