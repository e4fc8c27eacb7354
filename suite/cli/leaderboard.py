"""``reach leaderboard DIR [--format md|html|csv]``: the leaderboard of a results folder."""

from __future__ import annotations

import argparse

from suite.report.leaderboard import FORMATS, leaderboard_of


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``reach leaderboard``."""
    parser.add_argument("dir", metavar="DIR", help="a results folder of `reach run --out`")
    parser.add_argument("--format", choices=FORMATS, default="md",
                        help="markdown (default), html or csv (full precision)")


def run(args: argparse.Namespace) -> int:
    """Print the leaderboard; user errors raise ReachError (one line, exit 2)."""
    print(leaderboard_of(args.dir, args.format), end="")
    return 0
