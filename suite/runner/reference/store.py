"""Reading an archive: :class:`ArchiveStore` (an archive folder as a read-only store) and
:class:`ReferenceStore` (a results folder's runs and an archive's on one store).

An archive is checked as a whole when it is opened, and any damage is one
:class:`~suite.errors.ReachError` naming the file, the line and the field:

- the manifest is a JSON object naming the protocol, with each board's row count and
  SHA-256 (``rows``, ``sha256``): a board file it does not list, a listed one that is
  missing, or one whose bytes or row count disagree (a copied, emptied or truncated file,
  a build killed between its boards and its manifest) is refused;
- every row is a cell of the protocol (a known board, its budget, a reporting instance, a
  protocol seed and, in the repository's archive, a registered optimiser with its default
  options; a contributed archive holds any optimiser) and of its own file;
- no cell is held twice.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

from suite.errors import ReachError
from suite.runner.protocol import get_protocol
from suite.runner.records import RunRow
from suite.runner.reference.codec import BOARD_SUFFIX, board_task, digest, read_board
from suite.runner.reference.roster import REFERENCE_ROOT, cell_problem
from suite.runner.schema import KEY_FIELDS
from suite.runner.store import ResultsStore

ARCHIVE_MANIFEST = "manifest.json"
CONTRIBUTED = "contributed"  # the manifest's source.kind of an archive made by anyone


def contributor(manifest: dict[str, Any]) -> str | None:
    """The name of a contributed archive (its manifest's ``source``); None for the
    repository's own (whose manifest has no ``source``)."""
    source = manifest.get("source")
    if isinstance(source, dict) and source.get("kind") == CONTRIBUTED:
        return str(source.get("name"))
    return None


def run_order(row: RunRow) -> tuple:
    """The store's ORDER BY: the run key's fields in order."""
    return tuple(getattr(row.key, f) for f in KEY_FIELDS)


def read_manifest(directory: Path, require_digests: bool = True) -> dict[str, Any]:
    """The manifest of the archive in ``directory``: a JSON object (one line otherwise)."""
    path = directory / ARCHIVE_MANIFEST
    if not path.is_file():
        raise ReachError(f"{directory}: no reference archive here (no {ARCHIVE_MANIFEST})")
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ReachError(f"{path}: not a readable archive manifest ({exc})") from None
    if not isinstance(manifest, dict):
        raise ReachError(f"{path}: expected a JSON object, got {type(manifest).__name__}")
    for name in ("protocol", "rows", "sha256")[: 3 if require_digests else 2]:
        if not isinstance(manifest.get(name), dict):
            raise ReachError(f"{path}: field {name!r}: expected an object, got "
                             f"{manifest.get(name)!r} (an archive written before issue 38 "
                             "lacks 'sha256': rebuild it with `reach archive`)")
    if not isinstance(manifest["protocol"].get("name"), str):
        raise ReachError(f"{path}: field 'protocol': no protocol name")
    return manifest


def read_rows(directory: Path, manifest: dict[str, Any], rebuild: bool = False
              ) -> list[RunRow]:
    """Every row of the archive in ``directory``, checked against ``manifest`` and its
    protocol (the module doc). ``rebuild`` (the builder's reading) takes whatever whole
    board files are there without their digests (repairing an interrupted build) and the
    rows of optimisers that have left the registry (which the build drops)."""
    check_digests = not rebuild
    try:
        protocol = get_protocol(manifest["protocol"]["name"])
    except ReachError as exc:
        raise ReachError(f"{directory / ARCHIVE_MANIFEST}: field 'protocol': {exc}") from None
    where = directory / ARCHIVE_MANIFEST
    files = {board_task(f): f for f in sorted(directory.glob(f"*{BOARD_SUFFIX}"))}
    if check_digests:
        for task, f in files.items():
            if task not in manifest["sha256"]:
                raise ReachError(f"{f}: a board file that {where} does not list (copied "
                                 "there?); remove it or rebuild the archive")
        for task in manifest["sha256"]:
            if task not in files:
                raise ReachError(f"{where}: lists board {task!r}, whose file is missing")
    rows: list[RunRow] = []
    seen: dict[tuple, str] = {}
    built_in = contributor(manifest) is None
    for task, f in files.items():
        data, board_rows = read_board(f)
        if check_digests and digest(data) != manifest["sha256"][task]:
            raise ReachError(f"{f}: its bytes differ from the SHA-256 that {where} records "
                             "(the file was changed, or an archive build was interrupted; "
                             "rerun `reach archive` to repair it)")
        if check_digests and len(board_rows) != manifest["rows"].get(task):
            raise ReachError(f"{f}: {len(board_rows)} rows, where {where} records "
                             f"{manifest['rows'].get(task)}")
        for n, row in enumerate(board_rows, start=1):
            problem = cell_problem(row.key, protocol, built_in)
            if problem is not None and not (rebuild and problem[0] == "optimizer"):
                raise ReachError(f"{f}: row {n}: field {problem[0]!r}: {problem[1]}")
            cell = run_order(row)
            if cell in seen:
                raise ReachError(f"{f}: row {n}: the run of {seen[cell]} again (one row "
                                 "per cell)")
            seen[cell] = f"row {n}"
            rows.append(row)
    return rows


class ArchiveStore:
    """An archive folder read as a read-only results store: ``runs()``, ``manifest()``,
    ``iterations()`` (always empty: the archive keeps no iterations); checked on opening
    (see the module doc)."""

    def __init__(self, directory: str | Path, rebuild: bool = False) -> None:
        self.path = Path(directory)
        self._manifest = read_manifest(self.path, require_digests=not rebuild)
        rows = read_rows(self.path, self._manifest, rebuild)
        rows.sort(key=run_order)
        self._rows = [replace(r, id=-(i + 1)) for i, r in enumerate(rows)]

    def manifest(self) -> dict[str, Any]:
        return dict(self._manifest)

    @property
    def protocol(self) -> str:
        return str(self._manifest["protocol"]["name"])

    @property
    def source(self) -> str:
        """What this archive's rows carry as their ``source``: ``ref v1`` for the repository's
        archive of v1, the contributor's name for a contributed one."""
        return self.mark.strip()[1:-1]

    @property
    def mark(self) -> str:
        """The suffix of this archive's optimisers on a merged board: ``" [ref v1]"`` for
        the repository's archive of v1, ``" [NAME]"`` for a contributed archive."""
        name = contributor(self._manifest)
        return reference_mark(self.protocol) if name is None else f" [{name}]"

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


def shown_path(path: Path) -> str:
    """``suite/reference/v1`` for the package's archives, else the path as given."""
    try:
        return path.resolve().relative_to(REFERENCE_ROOT.parents[1]).as_posix()
    except ValueError:
        return str(path)


def _reference_entry(archive: ArchiveStore, runs: int) -> dict[str, Any]:
    info = archive.manifest()
    return {"protocol": archive.protocol, "path": shown_path(archive.path),
            "mark": archive.mark.strip(), "contributed": contributor(info), "runs": runs,
            "commit": info.get("commit"), "machine": info.get("machine", {}),
            "versions": info.get("versions", {}), "missing": len(info.get("missing", []))}


def reference_mark(protocol: str) -> str:
    """The suffix of the archive's optimisers on a merged board: ``" [ref v1]"``."""
    return f" [ref {protocol}]"


class ReferenceStore:
    """A results folder's runs and those of one or more archives on one read-only store,
    each archive's rows with its ``source`` (:attr:`ArchiveStore.source`; their labels
    ``cmaes [ref v1]``, ``my-es [alice]``); the folder's manifest, with a ``references``
    entry saying what was merged, ``warnings`` and ``notes``: the sentences on machines,
    versions and physics that every report shows. Every report reads it as a store."""

    def __init__(self, store: ResultsStore, archives: list[ArchiveStore],
                 warnings: list[str] = (), notes: list[str] = ()) -> None:
        self.store, self.archives, self.path = store, archives, store.path
        self.notes = list(notes)
        marks = [a.mark for a in archives]
        for mark in marks:
            if marks.count(mark) > 1:
                raise ReachError(f"--reference: two archives mark their rows{mark}; give each "
                                 "archive once (contributed archives need distinct names)")
        finished = [a.runs(status="finished") for a in archives]
        rows = [(a, r) for a, runs in zip(archives, finished, strict=True) for r in runs]
        # negative ids (no iterations), unique over the archives
        self._reference = [replace(r, id=-(i + 1), source=a.source)
                           for i, (a, r) in enumerate(rows)]
        self._manifest = {**store.manifest(), "references": [
            _reference_entry(a, len(runs)) for a, runs in zip(archives, finished, strict=True)],
            "warnings": list(warnings), "notes": self.notes}

    def manifest(self) -> dict[str, Any]:
        return dict(self._manifest)

    def runs(self, task: str | None = None, optimizer: str | None = None,
             status: str | None = None, instance: int | None = None) -> list[RunRow]:
        ref = [r for r in self._reference if (task is None or r.key.task == task)
               and (optimizer is None or r.key.optimizer == optimizer)
               and (status is None or r.status == status)
               and (instance is None or r.key.instance == instance)]
        return sorted([*self.store.runs(task, optimizer, status, instance), *ref],
                      key=run_order)

    def iterations(self, run_id: int) -> list:
        return [] if run_id < 0 else self.store.iterations(run_id)

    def close(self) -> None:
        self.store.close()

    def __enter__(self) -> ReferenceStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
