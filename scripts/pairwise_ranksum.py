"""Rank-sum p-values of one optimiser against others on every board of a results folder.

The leaderboard marks each rank against the next only; this prints, per board, the test
of ``--reference`` against each ``--others`` on the runtimes to the headline target (1 cm),
the same test and the same Bonferroni correction (times the folder's boards) as the
board's "vs next" column (``suite/report/significance.py``), and whose aRT is lower.

    python scripts/pairwise_ranksum.py DIR --reference more-ls --others reps power pibb xnes

``DIR`` is a results folder or a reference archive (a folder with ``manifest.json``, such
as ``suite/reference/v1``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from suite.report.leaderboard import compute_leaderboard
from suite.report.significance import rank_sum_p, significant
from suite.runner.reference import ARCHIVE_MANIFEST, ArchiveStore
from suite.runner.store import ResultsStore


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder")
    parser.add_argument("--reference", required=True)
    parser.add_argument("--others", nargs="+", required=True)
    args = parser.parse_args()
    folder = Path(args.folder)
    store = (ArchiveStore(folder) if (folder / ARCHIVE_MANIFEST).is_file()
             else ResultsStore(folder / "results.sqlite"))
    board = compute_leaderboard(store)
    n = len(board.boards)
    print(f"| board | pair | aRT 1 cm (reference) | aRT 1 cm (other) | p (x{n} boards) |")
    print("|---|---|---:|---:|---:|")
    for b in board.boards:
        entries = {e.optimizer: e for e in b.entries}
        ref = entries.get(args.reference)
        if ref is None:
            continue
        k = b.ladder.headline_index
        for other in args.others:
            e = entries.get(other)
            if e is None:
                continue
            p = rank_sum_p(ref.outcomes, e.outcomes, n)
            mark = "*" if significant(p) else ""
            print(f"| {b.name} | {args.reference} vs {other} | {ref.art[k]:,.0f} "
                  f"({ref.hits[k]}/{ref.runs}) | {e.art[k]:,.0f} ({e.hits[k]}/{e.runs}) | "
                  f"{p:.3g}{mark} |")


if __name__ == "__main__":
    main()
