"""One ranking across tasks, in which failing a task cannot be hidden.

Per board (task, objective options, budget) every optimiser's aRT at the headline target
is divided by the best aRT on that board; an optimiser that never reached the target
there counts as :data:`FAILURE_PENALTY` times the board's budget, divided the same way
(the cost of a failure: ten full budgets, far beyond any success). The pooled score is
the geometric mean of these ratios over the boards (1 = the best everywhere); COCO
aggregates aRT ratios over functions the same way (Hansen et al. 2016, "COCO:
performance assessment", sec. 5). A board where no optimiser reached the target ranks
nobody and is left out; an optimiser missing from some board is not ranked (its score
would compare other tasks) and is listed with the boards it lacks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

FAILURE_PENALTY = 10.0


@dataclass(frozen=True)
class BoardResult:
    """An optimiser's aRT at the headline target on one board (inf: never reached)."""

    board: str
    budget: int
    label: str
    art: float
    solved_runs: int
    runs: int


@dataclass(frozen=True)
class PooledEntry:
    """One optimiser across the boards."""

    rank: int  # 0: not ranked (missing from some board)
    label: str
    score: float  # geometric mean of the aRT ratios (inf if unranked)
    ratios: dict[str, float]  # board -> aRT / best aRT (failures: penalty * budget / best)
    boards_solved: int  # boards where some run reached the headline target
    missing: tuple[str, ...]  # boards it was not run on


def pooled_ranking(results: Sequence[BoardResult]) -> tuple[list[PooledEntry], list[str]]:
    """The pooled ranking (module doc) and the boards left out (nobody reached the target)."""
    boards = sorted({r.board for r in results})
    best = {b: min((r.art for r in results if r.board == b), default=math.inf) for b in boards}
    counted = [b for b in boards if math.isfinite(best[b])]
    left_out = [b for b in boards if b not in counted]
    labels = sorted({r.label for r in results})
    entries = []
    for label in labels:
        mine = {r.board: r for r in results if r.label == label}
        missing = tuple(b for b in counted if b not in mine)
        ratios = {}
        for b in counted:
            if b in mine:
                r = mine[b]
                cost = r.art if math.isfinite(r.art) else FAILURE_PENALTY * r.budget
                ratios[b] = cost / best[b]
        score = (math.exp(sum(math.log(v) for v in ratios.values()) / len(ratios))
                 if ratios and not missing else math.inf)
        solved = sum(1 for b in counted if b in mine and mine[b].solved_runs > 0)
        entries.append(PooledEntry(0, label, score, ratios, solved, missing))
    ranked = sorted((e for e in entries if not e.missing), key=lambda e: (e.score, e.label))
    out = [PooledEntry(i + 1, e.label, e.score, e.ratios, e.boards_solved, e.missing)
           for i, e in enumerate(ranked)]
    out += [e for e in entries if e.missing]
    return out, left_out


__all__ = ["FAILURE_PENALTY", "BoardResult", "PooledEntry", "pooled_ranking"]
