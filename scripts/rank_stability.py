"""Do a results folder's ranks survive other instances? Its boards on disjoint instance sets.

Usage: ``python scripts/rank_stability.py DIR 1-5 6-10``: for each instance set, every
board's ranking (aRT at the headline target, successes, the significance mark against the
next rank) and the pooled ranking, one line each, so that the sets can be read side by
side (``docs/results/rank-stability.md``).
"""

from __future__ import annotations

import sys

from suite.report.leaderboard import compute_leaderboard
from suite.report.significance import significant
from suite.runner.config import parse_instances
from suite.runner.store import open_results


def describe(out_dir: str, instances: list[int]) -> list[str]:
    """One line per board and one for the pooled ranking, on ``instances`` only."""
    with open_results(out_dir) as store:
        board = compute_leaderboard(store, instances)
    lines = []
    for b in board.boards:
        h = b.ladder.headline_index
        cells = []
        for e in b.entries:
            mark = "" if e.p_next is None else (" *" if significant(e.p_next) else " ns")
            cells.append(f"{e.rank} {e.label} ({e.art[h]:,.0f}, {e.hits[h]}/{e.runs}){mark}")
        lines.append(f"{b.task}: " + ", ".join(cells))
    lines.append("pooled: " + ", ".join(f"{e.rank} {e.label} {e.score:.3g}"
                                        for e in board.pooled if e.rank))
    return lines


def main(argv: list[str]) -> int:
    if len(argv) < 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    for text in argv[2:]:
        print(f"instances {text}")
        for line in describe(argv[1], parse_instances(text, "instances")):
            print(f"  {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
