"""``reach archive DIR --out ARCHIVE [--protocol v1]``: add the finished protocol runs of a
results folder to a reference archive (:mod:`suite.runner.reference`).

::

    reach run v1 --out results/v1-reference            # resumable; --engine ray works
    reach archive results/v1-reference --out suite/reference/v1

Rows already archived are kept, those of optimisers no longer registered dropped; the
archive's manifest lists the cells still missing.  After a change of an optimiser's code or
defaults, rebuild its cells into a new folder and archive them with ``--replace NAME ...``:
its old rows all leave, the folder's runs of it come in, and the cells the folder lacks
are listed as missing (the archive always equals what the code does)::

    reach run v1 --optimizers more-rls --out results/v1-more-rls
    reach archive results/v1-more-rls --out suite/reference/v1 --replace more-rls

A change that only some dimensions see (a default that is a function of d and equal on
the other boards) rebuilds those boards only: ``--boards TASK ...`` limits ``--replace``
to them, and the optimiser's rows on the other boards stay::

    reach run v1 --optimizers more-rls --tasks viapoint-10x5 hole-10x5 --out results/d50
    reach archive results/d50 --out suite/reference/v1 --replace more-rls \
        --boards viapoint-10x5 hole-10x5

Anyone's v1 runs, of any optimiser and from any machine, make a *contributed* archive
(``--contributed NAME``; its rows are marked ``[NAME]`` on a merged board), which others
load with ``reach leaderboard DIR --reference v1 --reference ARCHIVE``::

    reach run v1 --optimizers my_es.py:MyES --out results/my-es
    reach archive results/my-es --out archives/my-es --contributed alice
"""

from __future__ import annotations

import argparse
import shlex
import sys

from suite.errors import ReachError
from suite.runner.protocol import PROTOCOLS
from suite.runner.reference import build_archive


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``reach archive``."""
    parser.add_argument("dir", metavar="DIR", help="a results folder of `reach run v1 --out`")
    parser.add_argument("--out", metavar="ARCHIVE", required=True,
                        help="the archive folder (created; e.g. suite/reference/v1)")
    parser.add_argument("--protocol", choices=tuple(PROTOCOLS), default="v1",
                        help="the protocol the folder ran (default v1)")
    parser.add_argument("--allow-dirty", action="store_true",
                        help="build the repository's own archive from a checkout with "
                        "uncommitted changes (refused otherwise; the manifest records it)")
    parser.add_argument("--contributed", metavar="NAME",
                        help="write a contributed archive named NAME (any optimiser, any "
                        "machine; its rows are marked [NAME] where it is merged)")
    parser.add_argument("--replace", nargs="+", metavar="NAME", default=[],
                        help="optimisers whose code or defaults changed: their archived rows "
                             "are dropped and only this folder's runs of them archived")
    parser.add_argument("--boards", nargs="+", metavar="TASK", default=None,
                        help="with --replace: drop and rebuild their rows on these boards "
                             "only (a default that changed at their dimensions alone); "
                             "their rows on the other boards are kept")


def run(args: argparse.Namespace) -> int:
    """Build or grow the archive and print its rows and missing cells."""
    if not args.out.strip():
        raise ReachError("--out: expected a folder, got an empty string")
    command = shlex.join(["reach", *(args.argv or [])])
    report = build_archive(args.dir, args.out, args.protocol, command=command,
                           replace=args.replace, allow_dirty=args.allow_dirty,
                           contributor_name=args.contributed, boards=args.boards)
    print(f"{report.path}: {report.added} runs added, {report.kept} already archived, "
          f"{report.ignored} not protocol cells or unfinished, left out"
          + (f", {report.dropped} of optimisers no longer registered dropped"
             if report.dropped else "")
          + (f", {report.replaced} old rows of {', '.join(sorted(set(args.replace)))} replaced"
             + (f" on {', '.join(sorted(set(args.boards)))}" if args.boards else "")
             if args.replace else ""), file=sys.stderr)
    for task, n in (report.rows or {}).items():
        print(f"  {task}: {n} runs", file=sys.stderr)
    missing = report.missing or []
    reasons: dict[str, int] = {}
    for cell in missing:
        reasons[cell["reason"]] = reasons.get(cell["reason"], 0) + 1
    print(f"missing cells (board x optimiser): {len(missing)}", file=sys.stderr)
    for reason, n in sorted(reasons.items(), key=lambda kv: -kv[1]):
        print(f"  {n}: {reason}", file=sys.stderr)
    return 0
