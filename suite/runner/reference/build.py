"""Building an archive: :func:`build_archive` adds a results folder's protocol runs.

The archive is written as one unit, under a lock (one writer at a time; a second
``reach archive`` into it is refused naming the first's pid). Each board file and the
manifest are written whole (:func:`suite.files.write_whole`), boards first; the manifest,
written last, records each board's row count and SHA-256. A build killed between its
boards and its manifest leaves boards that the manifest does not describe: readers refuse
that archive in one line, and the next build repairs it (it reads whatever whole boards
are there, checked row by row) and removes the temporaries that the killed build left.

Two kinds of archive:

- **the repository's** (``suite/reference/<protocol>/``, :func:`reference_dir`): every
  registered optimiser with its defaults, from one set of library versions and one BLAS
  (libraries and the kernels they chose), built from committed code. A folder made with
  other versions or another BLAS is refused: the numbers would not repeat bit for bit.
  Another CPU model with the same kernels is taken, its machine recorded in the build's
  entry of the manifest: the archive's cells rerun bit for bit on an AMD EPYC with
  SkylakeX kernels as on the Intel Xeon that built them
  (``tests/suite/test_reference.py`` reruns them wherever versions and BLAS match), and
  protocol v1's physics pins are the same on both;
- **contributed** (``contributor="NAME"``, ``reach archive --contributed NAME``): anyone's
  protocol runs, of any optimiser (a plug-in too) with any options, from any machine. Each
  build's CPU, BLAS and library versions are recorded in its entry of the manifest, and
  only a folder of another protocol, or one whose instances are other problems than the
  code's (their fingerprints differ), is refused. ``reach leaderboard DIR --reference v1
  --reference ARCHIVE`` merges it, its rows marked ``[NAME]``.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from more import OPTIMIZERS
from suite.errors import ReachError, unknown_name
from suite.files import (
    make_folder,
    remove_new_folder,
    remove_stale_temporaries,
    write_whole,
)
from suite.runner.lock import FolderLock
from suite.runner.manifest import git_commit, instance_fingerprint, machine, versions
from suite.runner.protocol import Protocol, get_protocol
from suite.runner.records import RunRow
from suite.runner.reference.codec import BOARD_SUFFIX, board_file, digest, encode_board
from suite.runner.reference.merge import changed_instances, differences
from suite.runner.reference.roster import REFERENCE_ROOT, is_protocol_cell, skip_reason
from suite.runner.reference.store import (
    ARCHIVE_MANIFEST,
    CONTRIBUTED,
    ArchiveStore,
    contributor,
    run_order,
)
from suite.runner.store import open_results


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


def missing_cells(protocol: Protocol, rows: Iterable[RunRow], built_in: bool = True
                  ) -> list[dict[str, Any]]:
    """Every (board, optimiser) cell with fewer runs than the protocol asks, with the runs
    present and the reason; the optimisers are the registry's (``built_in``) or those the
    rows hold (a contributed archive)."""
    have: dict[tuple[str, str], int] = {}
    for r in rows:
        have[(r.key.task, r.key.optimizer)] = have.get((r.key.task, r.key.optimizer), 0) + 1
    names = list(OPTIMIZERS) if built_in else sorted({name for _, name in have})
    out = []
    for b in protocol.boards:
        expected = len(b.instances) * len(protocol.seeds)
        for name in names:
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


def _folder_rows(runs_dir: str | Path, protocol: str) -> tuple[dict[str, Any], list[RunRow],
                                                               int]:
    """The folder's manifest, its finished runs and how many others it holds."""
    with open_results(runs_dir) as store:
        folder = store.manifest()
        rows = store.runs(status="finished")
        others = len(store.runs()) - len(rows)
    ran = folder.get("protocol")
    if ran != protocol:
        raise ReachError(f"{runs_dir}: holds runs of "
                         f"{f'protocol {ran!r}' if ran else 'no protocol'}, not of "
                         f"{protocol!r} (run `reach run {protocol} --out {runs_dir}`)")
    return folder, rows, others


def _refuse_dirty(archive_dir: Path, allow_dirty: bool, commit: str) -> None:
    """The repository's own archive is built from committed code: a checkout with local
    changes (``commit`` ends in ``-dirty``) is refused unless ``allow_dirty`` (then
    recorded)."""
    dirty = commit.endswith("-dirty")
    ours = archive_dir.resolve().is_relative_to(REFERENCE_ROOT.resolve())
    if dirty and ours and not allow_dirty:
        raise ReachError(f"--out {archive_dir}: the repository's archive is built from "
                         "committed code, and this checkout has uncommitted changes; commit "
                         "them first (or give --allow-dirty, which the manifest records)")


CONTRIBUTOR_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,39}")


def check_contributor(name: str, archive_dir: Path) -> None:
    """A contributed archive's name marks its rows (``[NAME]``): 1-40 letters, digits,
    ``.``, ``_`` or ``-``, not ``ref ...``; and it is never the repository's own folder."""
    if not CONTRIBUTOR_NAME.fullmatch(name) or name.lower().startswith("ref"):
        raise ReachError(f"--contributed: expected a name of 1-40 letters, digits, '.', '_' or "
                         f"'-' (not starting with 'ref'), got {name!r}")
    if archive_dir.resolve().is_relative_to(REFERENCE_ROOT.resolve()):
        raise ReachError(f"--out {archive_dir}: the repository's archives are not contributed "
                         "ones; write a contributed archive into a folder of your own")


def changed_instances_here(folder: dict[str, Any]) -> list[str]:
    """The ``task/instance`` keys of a folder's manifest whose fingerprint differs from what
    this code's instance generator gives (another problem under the same name):
    :func:`~suite.runner.reference.merge.changed_instances` against the code's."""
    here = {key: instance_fingerprint(key.rsplit("/", 1)[0], int(key.rsplit("/", 1)[1]))
            for key in folder.get("instances", {})}
    return changed_instances(folder, {"instances": here})


def build_archive(runs_dir: str | Path, archive_dir: str | Path, protocol: str = "v1",
                  command: str = "", replace: Iterable[str] = (),
                  allow_dirty: bool = False, contributor_name: str | None = None,
                  boards: Iterable[str] | None = None) -> ArchiveReport:
    """Add the finished protocol runs of the folder ``runs_dir`` to the archive in
    ``archive_dir`` (created); rows already there are kept as they are, but those of an
    optimiser that has left the registry are dropped (the archive ranks what the code has).

    ``replace``: registered optimisers whose code or defaults changed; their archived rows
    are all dropped and only the folder's runs of them are archived, so that the archive
    keeps equal to the code (cells the folder lacks become missing, "not built yet").
    ``boards``: with ``replace``, only their rows on these boards are dropped (a default
    that changed at some dimensions only, e.g. a batch rule that is the same at d = 25);
    their rows on the other boards are kept as they are.  None: every board.

    Refused in one line: a folder of another protocol (or none), or one whose versions,
    CPU model or BLAS kernels differ from the archive's; another build writing there; the
    repository's own archive (``suite/reference/``) from a checkout with uncommitted
    changes, unless ``allow_dirty`` (recorded in the build's entry).

    ``contributor_name``: write (or grow) a contributed archive of that name instead (the
    module doc): any optimiser, any machine; refused only for another protocol or a
    changed instance."""
    proto = get_protocol(protocol)
    archive_dir = Path(archive_dir)
    replace = set(replace)
    if contributor_name is not None:
        check_contributor(contributor_name, archive_dir)
    for name in sorted(replace):
        if name not in OPTIMIZERS and contributor_name is None:
            raise unknown_name("optimiser in --replace", name, OPTIMIZERS)
    if boards is not None:
        boards = set(boards)
        if not replace:
            raise ReachError("--boards: limits --replace to some boards; give --replace NAME "
                             "as well")
        known = [b.task for b in proto.boards]
        if unknown := sorted(boards - set(known)):
            raise unknown_name(f"board in --boards (protocol {protocol})", unknown[0], known)
    folder, rows, ignored = _folder_rows(runs_dir, protocol)
    if contributor_name is not None and (changed := changed_instances_here(folder)):
        raise ReachError(f"{runs_dir}: instance {changed[0]} is another problem than this "
                         "code's (its fingerprint differs); its runs cannot join an archive "
                         f"of protocol {protocol}")
    commit = git_commit()  # before the build writes its board files into the checkout
    if contributor_name is None:
        _refuse_dirty(archive_dir, allow_dirty, commit)
    made = not archive_dir.exists()
    try:
        make_folder(archive_dir, "--out")
        with FolderLock(archive_dir, doing="archive build"):
            remove_stale_temporaries(archive_dir)
            return _build_locked(proto, folder, rows, ignored, archive_dir, runs_dir,
                                 {"command": command, "commit": commit,
                                  "contributor": contributor_name}, replace, boards)
    except BaseException:
        if made:  # a build that wrote nothing leaves no folder
            remove_new_folder(archive_dir)
        raise


def _build_locked(proto: Protocol, folder: dict[str, Any], rows: list[RunRow], ignored: int,
                  archive_dir: Path, runs_dir: str | Path, build: dict[str, Any],
                  replace: set[str], boards: set[str] | None = None) -> ArchiveReport:
    exists = (archive_dir / ARCHIVE_MANIFEST).is_file()
    # an interrupted build leaves boards its manifest does not describe: read them as they
    # are (each row still checked) and write both anew
    old = ArchiveStore(archive_dir, rebuild=True) if exists else None
    info = old.manifest() if old else {}
    name = build["contributor"]
    built_in = name is None
    if old and contributor(info) != name:
        kind = (f"the contributed archive {contributor(info)!r}" if contributor(info)
                else "an archive of registered optimisers")
        raise ReachError(f"--out {archive_dir}: holds {kind}; "
                         + (f"give --contributed {contributor(info)} to add to it"
                            if contributor(info) else "it takes no --contributed runs")
                         + ", or build into an empty folder")
    if old and built_in:  # the CPU model aside (module doc): versions and BLAS decide
        problems = differences(folder, info, machine=("BLAS",))
        if problems:
            raise ReachError(f"{archive_dir}: cannot add the runs of {runs_dir}: "
                             f"{problems[0]} Build a new archive in an empty folder.")
    cells = [r for r in rows if is_protocol_cell(r.key, proto, built_in)]
    ignored += len(rows) - len(cells)
    old_rows = old.runs() if old else []
    # a name that has left the registry leaves the repository's archive: it ranks what the
    # code has (a contributed archive keeps its plug-ins)
    registered = [r for r in old_rows if not built_in or r.key.optimizer in OPTIMIZERS]
    archived = {r.key: r for r in registered if r.key.optimizer not in replace
                or (boards is not None and r.key.task not in boards)}
    report = ArchiveReport(archive_dir, ignored=ignored, dropped=len(old_rows) - len(registered),
                           replaced=len(registered) - len(archived))
    for r in cells:
        if r.key in archived:
            report.kept += 1
        else:
            archived[r.key] = r
            report.added += 1
    by_task: dict[str, list[RunRow]] = {}
    for r in sorted(archived.values(), key=run_order):
        by_task.setdefault(r.key.task, []).append(r)
    digests = {}
    for task, task_rows in by_task.items():
        data = encode_board(task_rows)
        digests[task] = digest(data)
        write_whole(board_file(archive_dir, task), data, "--out")
    for stale in archive_dir.glob(f"*{BOARD_SUFFIX}"):  # boards left without rows
        if stale.name[: -len(BOARD_SUFFIX)] not in by_task:
            stale.unlink()
    all_rows = [r for rs in by_task.values() for r in rs]
    report.rows = {b.task: len(by_task.get(b.task, [])) for b in proto.boards}
    report.missing = missing_cells(proto, all_rows, built_in)
    write_whole(archive_dir / ARCHIVE_MANIFEST,
                _manifest_text(proto, folder, info, build, report, digests, all_rows),
                "--out")
    return report


def _manifest_text(proto: Protocol, folder: dict[str, Any], info: dict[str, Any],
                   this: dict[str, Any], report: ArchiveReport, digests: dict[str, str],
                   rows: list[RunRow]) -> str:
    sweeps = [{"command": s.get("command"), "commit": s.get("commit", "unknown")}
              for s in folder.get("sweeps", [])]
    build = {"command": this["command"], "created": time.time(), "added": report.added,
             "commit": this["commit"], "runs_folder_sweeps": sweeps,
             **({"built_with_uncommitted_changes": True} if this["commit"].endswith("-dirty")
                else {})}
    build["machine"] = folder.get("machine") or machine()  # each build says where it ran
    if this["contributor"] is not None:  # runs from anywhere: and with what
        build |= {"versions": folder.get("versions") or versions(),
                  "physics": folder.get("physics", {})}
    made_at = [s["commit"] for s in sweeps if s["commit"] != "unknown"] or [build["commit"]]
    seconds = estimated_seconds(rows)
    manifest = {
        "protocol": proto.as_dict(), "commit": made_at[-1],
        "versions": info.get("versions") or folder.get("versions") or versions(),
        "machine": info.get("machine") or folder.get("machine") or machine(),
        "builds": [*info.get("builds", []), build],
        "rebuild": [f"reach run {proto.name} --out results/{proto.name}-reference",
                    f"reach archive results/{proto.name}-reference --out "
                    f"suite/reference/{proto.name}"],
        "rows": report.rows,
        "sha256": dict(sorted(digests.items())),
        "seconds_per_optimizer": {k: round(v, 3) for k, v in sorted(seconds.items())},
        "missing": report.missing,
    }
    if this["contributor"] is not None:
        manifest["source"] = {"kind": CONTRIBUTED, "name": this["contributor"]}
        tasks = {r.key.task for r in rows}
        manifest["instances"] = {**info.get("instances", {}), **{
            k: v for k, v in folder.get("instances", {}).items()
            if k.rsplit("/", 1)[0] in tasks}}
        manifest["physics"] = {**folder.get("physics", {}), **info.get("physics", {})}
        manifest["rebuild"] = [f"reach archive RUNS_FOLDER --out ARCHIVE --contributed "
                               f"{this['contributor']}"]
    return json.dumps(manifest, indent=1, sort_keys=True) + "\n"

