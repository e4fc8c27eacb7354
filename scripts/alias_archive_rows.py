"""Give an archive's runs of one optimiser to another that is the same optimiser there.

``more-rls`` at d > 50 is ``more-rls-lowrank``: the same model, options and seeds, so the
same run bit for bit (:mod:`more.maps.by_dim`; ``tests/more/test_map_by_dim.py`` checks
it on a hole-20x5 run). The archive's more-rls-lowrank rows at those dimensions are
therefore what more-rls does there, on the machine that built them; this script copies
them under the other name, rewrites the boards it touches, their digests, row counts,
missing cells and per-optimiser seconds, and records itself as a build of the manifest
(``derived``: what was copied, from what, and why it is the same). It refuses to copy
where the two names are not the same optimiser (the test above fails first) or where the
target already has rows, and an archive it cannot read.

Usage (the archive's builders; the repository's archive of v1 took it at d = 100)::

    .venv/bin/python scripts/alias_archive_rows.py suite/reference/v1 \\
        --from more-rls-lowrank --to more-rls --dims 100
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

from more.maps.by_dim import FULL_MAX_DIM
from suite.errors import ReachError
from suite.files import write_whole
from suite.runner.manifest import git_commit
from suite.runner.protocol import get_protocol
from suite.runner.records import RunKey
from suite.runner.reference.build import estimated_seconds, missing_cells
from suite.runner.reference.codec import board_file, digest, encode_board
from suite.runner.reference.store import ARCHIVE_MANIFEST, ArchiveStore, run_order

SAME_OPTIMIZER = {("more-rls-lowrank", "more-rls"): lambda d: d > FULL_MAX_DIM}
"""The pairs (from, to) this script may alias, and at which dimensions they are one."""


def alias(archive: Path, source: str, target: str, dims: list[int], command: str) -> int:
    """Copy ``source``'s rows at ``dims`` to ``target`` (module doc); the rows added."""
    same = SAME_OPTIMIZER.get((source, target))
    if same is None or not all(same(d) for d in dims):
        raise ReachError(f"--dims {dims}: {source} and {target} are not known to be one "
                         "optimiser there (SAME_OPTIMIZER)")
    commit = git_commit()  # before this script changes the tree
    store = ArchiveStore(archive)
    info = store.manifest()
    proto = get_protocol(info["protocol"]["name"])
    boards = {b.task for b in proto.boards if b.dim in dims}
    rows = store.runs()
    if any(r.key.optimizer == target and r.key.task in boards for r in rows):
        raise ReachError(f"{archive}: already holds runs of {target} on {sorted(boards)}")
    added = [replace(r, key=RunKey(**{**r.key.as_dict(), "optimizer": target}))
             for r in rows if r.key.optimizer == source and r.key.task in boards]
    rows = sorted(rows + added, key=run_order)
    digests = dict(info["sha256"])
    for task in sorted(boards):
        data = encode_board([r for r in rows if r.key.task == task])
        digests[task] = digest(data)
        write_whole(board_file(archive, task), data, "archive")
    build = {"command": command, "created": time.time(), "added": len(added),
             "commit": commit,
             "derived": f"{len(added)} runs of {source} at d = {dims} copied as {target}'s: "
                        f"the same optimiser there (more.maps.by_dim, "
                        f"tests/more/test_map_by_dim.py)"}
    info |= {"builds": [*info["builds"], build],
             "rows": {b.task: sum(r.key.task == b.task for r in rows) for b in proto.boards},
             "sha256": dict(sorted(digests.items())),
             "seconds_per_optimizer": {k: round(v, 3) for k, v in
                                       sorted(estimated_seconds(rows).items())},
             "missing": missing_cells(proto, rows)}
    write_whole(archive / ARCHIVE_MANIFEST, json.dumps(info, indent=1, sort_keys=True) + "\n",
                "archive")
    ArchiveStore(archive)  # reads back whole, every row and digest checked
    return len(added)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("archive", type=Path)
    parser.add_argument("--from", dest="source", required=True)
    parser.add_argument("--to", dest="target", required=True)
    parser.add_argument("--dims", type=int, nargs="+", required=True)
    args = parser.parse_args(argv)
    command = ("python scripts/alias_archive_rows.py " + " ".join(
        [str(args.archive), "--from", args.source, "--to", args.target, "--dims",
         *map(str, args.dims)]))
    try:
        n = alias(args.archive, args.source, args.target, args.dims, command)
    except ReachError as exc:
        print(f"alias_archive_rows: error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.archive}: {n} runs of {args.source} added as {args.target}'s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
