"""``reach leaderboard DIR [--format md|html|csv] [--instance K] [--reference v1|ARCHIVE ...
[--page OUT]]``: the leaderboard of a results folder, over every (instance, seed) pair or of
one instance.

With ``--reference v1`` the folder (runs of ``reach run v1``) is put on the same boards as
the reference archive of protocol v1 (:mod:`suite.runner.reference`), the archive's
optimisers marked ``[ref v1]``; ``--reference ARCHIVE`` (repeatable) adds an archive folder,
such as a contributed one (its rows marked ``[NAME]``). A warning line on stderr says where
the folder's versions, CPU or BLAS differ from an archive's, and whether its physics is the
protocol's (:mod:`suite.runner.physics`). ``--page OUT`` also writes the merged board's report
page (``OUT/index.html``, ``OUT/leaderboard.md``, ``OUT/plots/``: ECDFs, learning
curves of the folder's runs, the scaling figure) into ``OUT``.
"""

from __future__ import annotations

import argparse
import sys

from suite.errors import ReachError
from suite.files import make_folder, write_whole
from suite.report.leaderboard import check_selection, compact_range, compute_leaderboard
from suite.report.page import write_report_page
from suite.report.plots import write_plots
from suite.report.tables import (
    FORMATS,
    LEADERBOARD_FILE,
    format_leaderboard,
    format_markdown,
    leaderboard_of,
)
from suite.runner.protocol import PROTOCOLS
from suite.runner.reference import open_reference
from suite.tasks.instances import check_instance


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``reach leaderboard``."""
    parser.add_argument("dir", metavar="DIR", help="a results folder of `reach run --out`")
    parser.add_argument("--format", choices=FORMATS, default="md",
                        help="markdown (default), html or csv (full precision)")
    parser.add_argument("--instance", metavar="K",
                        help="only the runs of problem instance K (default: all, pooled)")
    parser.add_argument("--reference", action="append", metavar="PROTOCOL|ARCHIVE",
                        help="rank the folder's protocol runs beside the reference archive "
                        f"of the protocol ({', '.join(PROTOCOLS)}) or an archive folder (a "
                        "contributed one); give it again to merge several")
    parser.add_argument("--tasks", nargs="+", metavar="TASK",
                        help="only these tasks' boards (the corrections and the pooled ranking "
                        "then cover the boards shown): e.g. the boards you ran")
    parser.add_argument("--versus", metavar="NAME",
                        help="every optimiser's rank-sum p against NAME on each board, "
                        "Holm-corrected, beside 'vs next' (e.g. --versus cmaes)")
    parser.add_argument("--page", metavar="OUT",
                        help="with --reference: write the merged report page and plots to OUT")


def run(args: argparse.Namespace) -> int:
    """Print the leaderboard; user errors raise ReachError (one line, exit 2)."""
    instance = None
    if args.instance is not None:
        try:
            instance = int(args.instance)
        except ValueError:
            instance = args.instance
        instance = check_instance(instance, "--instance")
    if args.page is not None and args.reference is None:
        raise ReachError("--page: only with --reference (a folder's own page is DIR/index.html)")
    tasks = None if args.tasks is None else [t for v in args.tasks for t in v.split(",") if t]
    if tasks == []:
        raise ReachError("--tasks: expected task names, got an empty string")
    if args.reference is None:
        print(leaderboard_of(args.dir, args.format, instance, where="--instance",
                             tasks=tasks, versus=args.versus), end="")
        return 0
    merged, warnings = open_reference(args.dir, args.reference)
    where = f"{args.dir} and the archives of --reference {' '.join(args.reference)}"
    with merged:
        held = sorted({row.key.instance for row in merged.runs()})
        if instance is not None and instance not in held:
            raise ReachError(f"--instance {instance}: {where} hold no run of instance "
                             f"{instance} (they hold instances {compact_range(held)})")
        check_selection(merged, where, tasks, args.versus)
        board = compute_leaderboard(merged, instance, tasks, args.versus)
        text = format_leaderboard(board, args.format)
        page = None
        if args.page:  # written before anything is printed: a refusal stays one line
            out = make_folder(args.page, "--page")
            whole = board if instance is None else compute_leaderboard(
                merged, tasks=tasks, versus=args.versus)  # the page covers every instance
            write_whole(out / LEADERBOARD_FILE, format_markdown(whole), "--page")
            write_plots(merged, out / "plots", tasks, whole.yours)
            page = write_report_page(merged, out, "--page", whole)
        for line in warnings:
            print(f"reach: warning: {line}", file=sys.stderr)
        for line in merged.notes:
            print(f"reach: note: {line}", file=sys.stderr)
        print(text, end="")
        if page is not None:
            print(f"report page: {page}", file=sys.stderr)
    return 0
