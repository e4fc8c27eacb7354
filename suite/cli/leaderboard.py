"""``reach leaderboard DIR [--format md|html|csv] [--instance K]``: the leaderboard of a
results folder, over every (instance, seed) pair or of one instance."""

from __future__ import annotations

import argparse

from suite.report.leaderboard import FORMATS, leaderboard_of
from suite.tasks.instances import check_instance


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``reach leaderboard``."""
    parser.add_argument("dir", metavar="DIR", help="a results folder of `reach run --out`")
    parser.add_argument("--format", choices=FORMATS, default="md",
                        help="markdown (default), html or csv (full precision)")
    parser.add_argument("--instance", metavar="K",
                        help="only the runs of problem instance K (default: all, pooled)")


def run(args: argparse.Namespace) -> int:
    """Print the leaderboard; user errors raise ReachError (one line, exit 2)."""
    instance = None
    if args.instance is not None:
        try:
            instance = int(args.instance)
        except ValueError:
            instance = args.instance
        instance = check_instance(instance, "--instance")
    print(leaderboard_of(args.dir, args.format, instance, where="--instance"), end="")
    return 0
