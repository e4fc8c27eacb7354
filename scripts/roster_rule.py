"""Issue 29's roster rule on a reference archive (or a results folder): which MORE variants
earn their place.

A MORE variant stays registered if it is the thesis's or a paper's algorithm as published
(:data:`PUBLISHED`), or if on at least one board it is the best MORE variant or not
significantly worse than it: the two-sided rank-sum test on the runtimes to the headline
target (``suite/report/significance.py``, the leaderboard's test). "Best" is the
leaderboard's order among the MORE variants (aRT at the headline target, then runs solved,
then the best error).

The p-values are not corrected for the number of boards, unlike the leaderboard's "vs
next" column: a variant leaves only if it is significantly worse on *every* board, an
intersection-union test (Berger 1982, "Multiparameter hypothesis testing and acceptance
sampling", Technometrics 24), whose level is that of its per-board tests. Bonferroni over
7 or 8 boards would also make the d = 50 and d = 100 boards mute: with 5 runs against 5
the smallest two-sided rank-sum p is 2/252 = 0.0079, times 7 boards 0.056 > 0.05. The
best is chosen after seeing the data, which favours "worse"; the rule accepts that.

    python scripts/roster_rule.py                       # suite/reference/v1
    python scripts/roster_rule.py --folder results/v1-reference

Prints one markdown table: per variant and board the aRT at the headline (runs solved), the
uncorrected p against the board's best MORE variant (``*``: significantly worse, ``best``),
and the verdict.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from more import OPTIMIZERS
from suite.report.leaderboard import compute_leaderboard
from suite.report.significance import rank_sum_p, significant
from suite.runner.reference import ArchiveStore, reference_dir
from suite.runner.store import ResultsStore

# the algorithms as published, kept whatever their numbers (docs/lab/removed-variants.md)
PUBLISHED = {
    "more-rls": "thesis Alg. 2 (recursive least squares)",
    "more-ls": "thesis 4.1.2, eq. 4.2 (least squares on the pool)",
    "more-kf": "thesis 6.2 (Kalman filter with a prediction step)",
    "more-blr-published": "Abdolmaleki et al. 2015 as published",
    "cas-more": "Hüttenrauch and Neumann 2024",
}


def more_variants() -> list[str]:
    """The registered MORE variants: ``more-*`` and CAS-MORE."""
    return [n for n in OPTIMIZERS if n.startswith("more-") or n == "cas-more"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folder", help="a results folder (default: the archive)")
    parser.add_argument("--archive", default=str(reference_dir("v1")))
    args = parser.parse_args()
    store = (ResultsStore(Path(args.folder) / "results.sqlite") if args.folder
             else ArchiveStore(args.archive))
    board = compute_leaderboard(store)
    names = more_variants()
    n = len(board.boards)
    cells: dict[str, list[str]] = {name: [] for name in names}
    holds: dict[str, list[str]] = {name: [] for name in names}
    header = []
    for b in board.boards:
        k = b.ladder.headline_index
        entries = [e for e in b.entries if e.optimizer in names and not e.options]
        if not entries:
            continue
        best = entries[0]  # the leaderboard's order
        header.append(f"{b.task} (best: {best.optimizer})")
        ran = {e.optimizer: e for e in entries}
        for name in names:
            e = ran.get(name)
            if e is None:
                cells[name].append("-")
                continue
            p = rank_sum_p(best.outcomes, e.outcomes)  # uncorrected (module doc)
            worse = e is not best and significant(p)
            if not worse:
                holds[name].append(b.task)
            mark = "best" if e is best else f"p = {p:.2g}{' *' if worse else ''}"
            cells[name].append(f"{e.art[k]:,.0f} ({e.hits[k]}/{e.runs}), {mark}")
    print(f"Rank-sum p against the board's best MORE variant, uncorrected, {n} boards "
          "(* p < 0.05)\n")
    print("| variant | " + " | ".join(header) + " | verdict |")
    print("|---|" + "---|" * len(header) + "---|")
    for name in names:
        if name in PUBLISHED:
            verdict = f"kept: {PUBLISHED[name]}"
        elif all(c == "-" for c in cells[name]):
            verdict = "not on these boards"
        elif holds[name]:
            verdict = f"kept: holds on {', '.join(holds[name])}"
        else:
            verdict = "**remove**: significantly worse than the best on every board it ran"
        print(f"| {name} | " + " | ".join(cells[name]) + f" | {verdict} |")


if __name__ == "__main__":
    main()
