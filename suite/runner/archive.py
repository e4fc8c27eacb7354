"""The reference archive of a protocol: the runs of every built-in optimiser on it, kept in
the repository so that a new optimiser is ranked without rerunning the others.

Layout (``suite/reference/<protocol>/``, package data, :func:`reference_dir`)::

    manifest.json          protocol, commit, versions, machine (CPU, BLAS kernels), the
                           builds that filled it (command, commit, time, runs added), rows
                           per board, wall seconds per optimiser, the cells still missing
                           with their reasons
    <task>.jsonl.gz        one JSON line per run: its key, its summary (no best_theta),
                           its target hits [[target, episodes, wall seconds], ...]

Compact: run summaries and target hits only, no per-iteration rows (those stay in the
sweep's folder): about 0.2 kB per run gzipped. Floats are written by ``repr`` (exact
round trip), lines sorted by run key, gzip with a zero time stamp: a rebuild from the same
runs gives the same bytes.

Built by a resumable sweep and :func:`build_archive`::

    reach run v1 --out results/v1-reference          # the reference roster; resumes
    reach archive results/v1-reference --out suite/reference/v1

``reach run v1`` without ``--optimizers`` runs :func:`reference_roster`: every built-in
optimiser the registry has (its optional dependencies installed), less the cells of
:data:`SKIPPED` (too costly here, each with its reason). ``reach archive`` adds the
finished protocol runs of the folder to the archive: rows already archived stay as they
are, so the archive grows across sessions (a session may run a few cells into a new
folder and archive them); a folder made with other library versions or on another CPU
model or BLAS is refused in one line (numbers repeat bit for bit only on one machine).
The manifest lists every (board, optimiser) cell of the registry's roster that has fewer
runs than the protocol asks, with its reason.

:class:`ArchiveStore` reads an archive as a read-only results store (``runs``,
``manifest``; no iterations), and :class:`ReferenceStore` puts a folder's runs and the
archive's on one store, the archive's optimisers marked ``[ref v1]``, for every report
(``reach leaderboard DIR --reference v1``).
"""

from __future__ import annotations

import gzip
import json
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from more import OPTIMIZERS
from more.registry import is_available
from suite.errors import ReachError, unknown_name
from suite.runner.config import OptimizerChoice
from suite.runner.manifest import git_commit, machine, same_blas, versions
from suite.runner.protocol import Protocol, get_protocol
from suite.runner.records import RunKey, RunRow, RunSummary, canonical_options
from suite.runner.store import KEY_FIELDS, ResultsStore, open_results

ARCHIVE_MANIFEST = "manifest.json"
REFERENCE_ROOT = Path(__file__).resolve().parents[1] / "reference"  # suite/reference/

_FULL_QUADRATIC = ("a full quadratic surrogate of D = 1 + d + d(d+1)/2 = 5,151 features: 1-50 s "
                   "of CPU per ask+tell at d = 100 (docs/results/bench-scaling.md), hours to days "
                   "per 50,000-episode run on 2 cores")
# optimiser -> (dimensions left out of the reference build, why); names not in the registry
# are ignored (the roster is read from it)
SKIPPED: dict[str, tuple[tuple[int, ...], str]] = {
    **{name: ((100,), _FULL_QUADRATIC) for name in (
        "more-rls", "more-ls", "more-blr-published", "more-kf")},
    "lq-cmaes": ((100,), "its linear-quadratic surrogate grows to a full quadratic model "
                 "with the data: 10-17 ms of CPU per episode at d = 25 already "
                 "(docs/results/heldout-structured.md), not measured at d = 100"),
    "turbo": ((8, 25, 50, 100), "Bayesian optimisation on a GP refitted every batch: 65-90 ms "
              "of CPU per episode at d = 25 and 200 episodes (docs/results/field-baselines.md), "
              "hours per run at the protocol's budgets; its board runs 200 episodes there"),
    "ngopt": ((100,), "nevergrad's portfolio was not timed at d = 100 "
              "(docs/results/bench-scaling.md stops at d = 50 for it)"),
}

SUMMARY_KEYS = tuple(f.name for f in fields(RunSummary)
                     if f.name not in ("status", "hits", "hit_times", "best_theta"))


def reference_dir(protocol: str) -> Path:
    """The archive of ``protocol`` in the package: ``suite/reference/<protocol>/``."""
    return REFERENCE_ROOT / protocol


def skip_reason(optimizer: str, dim: int) -> str | None:
    """Why the reference build leaves ``optimizer`` out at dimension ``dim`` (None: it runs)."""
    if optimizer not in OPTIMIZERS:
        return None
    if not is_available(optimizer):
        return f"its optional dependency ({OPTIMIZERS[optimizer].requires}) is not installed"
    dims, why = SKIPPED.get(optimizer, ((), ""))
    return why if dim in dims else None


def reference_roster(protocol: Protocol) -> dict[str, list[OptimizerChoice]]:
    """Per task of ``protocol``: every built-in optimiser (registry order) that the reference
    build runs there, with default options."""
    return {b.task: [OptimizerChoice(name, where="the reference roster") for name in OPTIMIZERS
                     if skip_reason(name, b.dim) is None] for b in protocol.boards}


def is_protocol_cell(key: RunKey, protocol: Protocol) -> bool:
    """Whether ``key`` is a run of ``protocol`` (board, budget, instance, seed, objective
    options) by a built-in optimiser with its default options: what the archive keeps."""
    board = next((b for b in protocol.boards if b.task == key.task), None)
    return (board is not None and key.budget == board.budget
            and key.instance in board.instances and key.seed in protocol.seeds
            and key.objective_options == canonical_options(protocol.objective_options)
            and key.optimizer in OPTIMIZERS and key.options == canonical_options({}))


# -- rows as JSON lines ------------------------------------------------------------------
def row_json(row: RunRow) -> str:
    """One archive line of ``row``: key, status, summary (no best_theta), hits."""
    s = row.summary
    data: dict[str, Any] = {**row.key.as_dict(), "status": row.status}
    data.update({k: getattr(s, k) for k in SUMMARY_KEYS})
    data["hits"] = [[t, s.hits[t], s.hit_times.get(t)] for t in sorted(s.hits, reverse=True)]
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


def row_of(line: str, row_id: int) -> RunRow:
    """The :class:`RunRow` of an archive line (``best_theta`` None, no iterations)."""
    data = json.loads(line)
    key = RunKey(**{f: data[f] for f in KEY_FIELDS})
    hits = {float(t): e for t, e, _ in data["hits"]}
    times = {float(t): w for t, _, w in data["hits"]}
    summary = RunSummary(status=data["status"], hits=hits, hit_times=times,
                         **{k: data[k] for k in SUMMARY_KEYS})
    return RunRow(id=row_id, key=key, status=data["status"], versions={}, started=None,
                  summary=summary)


def _order(key: RunKey) -> tuple:
    return tuple(getattr(key, f) for f in KEY_FIELDS)  # the store's ORDER BY


def _board_file(directory: Path, task: str) -> Path:
    return directory / f"{task}.jsonl.gz"


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


# -- reading -----------------------------------------------------------------------------
class ArchiveStore:
    """An archive folder read as a read-only results store: ``runs()``, ``manifest()``,
    ``iterations()`` (always empty: the archive keeps no iterations)."""

    def __init__(self, directory: str | Path) -> None:
        self.path = Path(directory)
        manifest = self.path / ARCHIVE_MANIFEST
        if not manifest.is_file():
            raise ReachError(f"{self.path}: no reference archive here (no {ARCHIVE_MANIFEST})")
        try:
            self._manifest = json.loads(manifest.read_text(encoding="utf-8"))
            rows = [row_of(line, 0) for f in sorted(self.path.glob("*.jsonl.gz"))
                    for line in gzip.decompress(f.read_bytes()).decode().splitlines() if line]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ReachError(f"{self.path}: not a readable reference archive ({exc})") from exc
        rows.sort(key=lambda r: _order(r.key))
        self._rows = [replace(r, id=-(i + 1)) for i, r in enumerate(rows)]

    def manifest(self) -> dict[str, Any]:
        return dict(self._manifest)

    def runs(self, task: str | None = None, optimizer: str | None = None,
             status: str | None = None, instance: int | None = None) -> list[RunRow]:
        return [r for r in self._rows if (task is None or r.key.task == task)
                and (optimizer is None or r.key.optimizer == optimizer)
                and (status is None or r.status == status)
                and (instance is None or r.key.instance == instance)]

    def iterations(self, run_id: int) -> list:
        return []

    def close(self) -> None:
        pass

    def __enter__(self) -> ArchiveStore:
        return self

    def __exit__(self, *exc) -> None:
        pass


def _shown(path: Path) -> str:
    """``suite/reference/v1`` for the package's archives, else the path as given."""
    try:
        return path.resolve().relative_to(REFERENCE_ROOT.parents[1]).as_posix()
    except ValueError:
        return str(path)


def reference_mark(protocol: str) -> str:
    """The suffix of the archive's optimisers on a merged board: ``" [ref v1]"``."""
    return f" [ref {protocol}]"


class ReferenceStore:
    """A results folder's runs and a reference archive's on one read-only store, the
    archive's optimiser names marked (:func:`reference_mark`); the folder's manifest, with
    a ``reference`` entry saying what was merged. Every report reads it as a store."""

    def __init__(self, store: ResultsStore, archive: ArchiveStore, protocol: str) -> None:
        self.store, self.archive, self.path = store, archive, store.path
        mark = reference_mark(protocol)
        self._reference = [replace(r, key=replace(r.key, optimizer=r.key.optimizer + mark))
                           for r in archive.runs(status="finished")]
        info = archive.manifest()
        self._manifest = {**store.manifest(), "reference": {
            "protocol": protocol, "path": _shown(archive.path), "mark": mark.strip(),
            "runs": len(self._reference), "commit": info.get("commit"),
            "machine": info.get("machine", {}), "missing": len(info.get("missing", []))}}

    def manifest(self) -> dict[str, Any]:
        return dict(self._manifest)

    def runs(self, task: str | None = None, optimizer: str | None = None,
             status: str | None = None, instance: int | None = None) -> list[RunRow]:
        ref = [r for r in self._reference if (task is None or r.key.task == task)
               and (optimizer is None or r.key.optimizer == optimizer)
               and (status is None or r.status == status)
               and (instance is None or r.key.instance == instance)]
        return sorted([*self.store.runs(task, optimizer, status, instance), *ref],
                      key=lambda r: _order(r.key))

    def iterations(self, run_id: int) -> list:
        return [] if run_id < 0 else self.store.iterations(run_id)

    def close(self) -> None:
        self.store.close()

    def __enter__(self) -> ReferenceStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def differences(folder: dict[str, Any], archive: dict[str, Any]) -> list[str]:
    """Warning lines where a folder's manifest and an archive's differ in the versions of
    the libraries that decide the numbers, the CPU model or the BLAS kernels."""
    out = []
    ours, theirs = folder.get("versions", {}), archive.get("versions", {})
    changed = [f"{k} {ours.get(k)} (reference {theirs.get(k)})" for k in sorted(theirs)
               if k != "python" and ours.get(k) != theirs.get(k)]
    if changed:
        out.append(f"versions differ from the reference archive's: {', '.join(changed)}")
    for what in ("cpu", "blas"):
        a, b = folder.get("machine", {}).get(what), archive.get("machine", {}).get(what)
        if (a != b) if what == "cpu" else not same_blas(a, b):
            out.append(f"{what} differs from the reference archive's: {a} (reference {b}); "
                       "numbers repeat bit for bit only on one machine, the statistics across")
    return out


def open_reference(out_dir: str | Path, protocol: str,
                   archive_dir: str | Path | None = None) -> tuple[ReferenceStore, list[str]]:
    """The folder ``out_dir`` merged with the archive of ``protocol`` and the warning lines.

    The folder must hold runs of the protocol (its manifest names it); one ReachError line
    otherwise."""
    get_protocol(protocol)
    store = open_results(out_dir)
    try:
        ran = store.manifest().get("protocol")
        if ran != protocol:
            raise ReachError(
                f"{out_dir}: --reference {protocol}: the folder holds runs of "
                f"{f'protocol {ran!r}' if ran else 'no protocol'}; run `reach run {protocol} "
                f"--optimizers NAME --out {out_dir}` into a new folder")
        archive = ArchiveStore(archive_dir or reference_dir(protocol))
        merged = ReferenceStore(store, archive, protocol)
    except BaseException:
        store.close()
        raise
    return merged, differences(store.manifest(), archive.manifest())


# -- building ----------------------------------------------------------------------------
@dataclass
class ArchiveReport:
    """What :func:`build_archive` did."""

    path: Path
    added: int = 0
    kept: int = 0  # already archived
    dropped: int = 0  # archived rows of optimisers no longer registered
    replaced: int = 0  # archived rows of the ``replace`` optimisers, dropped
    ignored: int = 0  # runs of the folder that are no protocol cell, or unfinished
    rows: dict[str, int] | None = None
    missing: list[dict[str, Any]] | None = None


def missing_cells(protocol: Protocol, rows: Iterable[RunRow]) -> list[dict[str, Any]]:
    """Every (board, built-in optimiser) cell with fewer runs than the protocol asks, with
    the runs present and the reason."""
    have: dict[tuple[str, str], int] = {}
    for r in rows:
        have[(r.key.task, r.key.optimizer)] = have.get((r.key.task, r.key.optimizer), 0) + 1
    out = []
    for b in protocol.boards:
        expected = len(b.instances) * len(protocol.seeds)
        for name in OPTIMIZERS:
            present = have.get((b.task, name), 0)
            if present < expected:
                reason = skip_reason(name, b.dim) or "not built yet"
                out.append({"task": b.task, "dim": b.dim, "optimizer": name,
                            "runs": present, "expected": expected, "reason": reason})
    return out


def estimated_seconds(rows: Iterable[RunRow]) -> dict[str, float]:
    """Wall seconds the archive's runs took, summed per optimiser (its stored time_total):
    what a rerun of those baselines costs on one core of the machine that built it."""
    out: dict[str, float] = {}
    for r in rows:
        out[r.key.optimizer] = out.get(r.key.optimizer, 0.0) + float(r.summary.time_total or 0)
    return out


def build_archive(runs_dir: str | Path, archive_dir: str | Path, protocol: str = "v1",
                  command: str = "", replace: Iterable[str] = ()) -> ArchiveReport:
    """Add the finished protocol runs of the folder ``runs_dir`` to the archive in
    ``archive_dir`` (created); rows already there are kept as they are, but those of an
    optimiser that has left the registry are dropped (the archive ranks what the code has).

    ``replace``: registered optimisers whose code or defaults changed; their archived rows
    are all dropped and only the folder's runs of them are archived, so that the archive
    keeps equal to the code (cells the folder lacks become missing, "not built yet").

    Refused in one line: a folder of another protocol (or none), or one whose versions,
    CPU model or BLAS kernels differ from the archive's."""
    proto = get_protocol(protocol)
    archive_dir = Path(archive_dir)
    replace = set(replace)
    for name in sorted(replace):
        if name not in OPTIMIZERS:
            raise unknown_name("optimiser in --replace", name, OPTIMIZERS)
    with open_results(runs_dir) as store:
        folder = store.manifest()
        rows = store.runs(status="finished")
        ignored = len(store.runs()) - len(rows)
    if folder.get("protocol") != protocol:
        ran = folder.get("protocol")
        raise ReachError(f"{runs_dir}: holds runs of "
                         f"{f'protocol {ran!r}' if ran else 'no protocol'}, not of "
                         f"{protocol!r} (run `reach run {protocol} --out {runs_dir}`)")
    old = (ArchiveStore(archive_dir) if (archive_dir / ARCHIVE_MANIFEST).is_file() else None)
    info = old.manifest() if old else {}
    if old:
        problems = differences(folder, info)
        if problems:
            raise ReachError(f"{archive_dir}: cannot add the runs of {runs_dir}: "
                             f"{problems[0]}; build a new archive in an empty folder")
    cells = [r for r in rows if is_protocol_cell(r.key, proto)]
    ignored += len(rows) - len(cells)
    old_rows = old.runs() if old else []
    # a name that has left the registry leaves the archive: it ranks what the code has
    registered = [r for r in old_rows if r.key.optimizer in OPTIMIZERS]
    archived = {r.key: r for r in registered if r.key.optimizer not in replace}
    report = ArchiveReport(archive_dir, ignored=ignored, dropped=len(old_rows) - len(registered),
                           replaced=len(registered) - len(archived))
    for r in cells:
        if r.key in archived:
            report.kept += 1
        else:
            archived[r.key] = r
            report.added += 1
    archive_dir.mkdir(parents=True, exist_ok=True)
    by_task: dict[str, list[RunRow]] = {}
    for r in sorted(archived.values(), key=lambda r: _order(r.key)):
        by_task.setdefault(r.key.task, []).append(r)
    for task, task_rows in by_task.items():
        text = "".join(row_json(r) + "\n" for r in task_rows)
        _write_atomic(_board_file(archive_dir, task), gzip.compress(text.encode(), mtime=0))
    all_rows = [r for rs in by_task.values() for r in rs]
    report.rows = {b.task: len(by_task.get(b.task, [])) for b in proto.boards}
    report.missing = missing_cells(proto, all_rows)
    seconds = estimated_seconds(all_rows)
    sweeps = [{"command": s.get("command"), "commit": s.get("commit", "unknown")}
              for s in folder.get("sweeps", [])]
    build = {"command": command, "created": time.time(), "added": report.added,
             "commit": git_commit(), "runs_folder_sweeps": sweeps}
    made_at = [s["commit"] for s in sweeps if s["commit"] != "unknown"] or [build["commit"]]
    manifest = {
        "protocol": proto.as_dict(), "commit": made_at[-1],
        "versions": info.get("versions") or folder.get("versions") or versions(),
        "machine": info.get("machine") or folder.get("machine") or machine(),
        "builds": [*info.get("builds", []), build],
        "rebuild": [f"reach run {protocol} --out results/{protocol}-reference",
                    f"reach archive results/{protocol}-reference --out "
                    f"suite/reference/{protocol}"],
        "rows": report.rows, "seconds_per_optimizer": {k: round(v, 3) for k, v in
                                                       sorted(seconds.items())},
        "missing": report.missing,
    }
    _write_atomic(archive_dir / ARCHIVE_MANIFEST,
                  (json.dumps(manifest, indent=1, sort_keys=True) + "\n").encode())
    return report


__all__ = ["ARCHIVE_MANIFEST", "SKIPPED", "ArchiveReport", "ArchiveStore", "ReferenceStore",
           "build_archive", "differences", "is_protocol_cell", "missing_cells", "open_reference",
           "reference_dir", "reference_mark", "reference_roster", "skip_reason"]
