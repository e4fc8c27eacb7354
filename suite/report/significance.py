"""How sure a ranking is: rank-sum tests between optimisers on one board, as COCO does.

COCO (Hansen et al. 2016, "COCO: performance assessment", sec. 6) marks the differences
between two algorithms on a function by a two-sided rank-sum test on their runtimes, with
unsuccessful runs ranked after every successful one, and corrects the p-values for the
number of functions compared (Bonferroni). Here, per board and pair of optimisers:

* the runtime of a run is the episode at which it first reached the headline target;
* a run that never reached it ranks after every run that did, and among such runs the
  lower best error ranks first (COCO orders its unsuccessful runs by their final
  f-value the same way);
* the test is :func:`scipy.stats.mannwhitneyu` (two-sided, with its tie correction) on the
  runs' joint order; its p-value is multiplied by the number of boards of the
  leaderboard (Bonferroni over the tasks) and capped at 1.

A difference counts as significant at :data:`ALPHA` after the correction.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import mannwhitneyu

ALPHA = 0.05


@dataclass(frozen=True)
class Outcome:
    """One run as the test sees it: its first hit of the headline target (None: never) and
    its best error."""

    hit: int | None
    best_error: float


def order_scores(a: Sequence[Outcome], b: Sequence[Outcome]) -> tuple[np.ndarray, np.ndarray]:
    """Scores whose order is the runs' joint order (lower = better): the hit episode for a
    run that reached the target; for one that did not, a value above every hit, ordered by
    best error (ties stay ties)."""
    hits = [o.hit for o in (*a, *b) if o.hit is not None]
    above = float(max(hits, default=0)) + 1.0
    failures = sorted({o.best_error for o in (*a, *b) if o.hit is None})
    rank = {e: i for i, e in enumerate(failures)}  # inf errors are one tied value

    def score(o: Outcome) -> float:
        return float(o.hit) if o.hit is not None else above + rank[o.best_error]

    return np.array([score(o) for o in a]), np.array([score(o) for o in b])


def rank_sum_p(a: Sequence[Outcome], b: Sequence[Outcome], comparisons: int = 1) -> float:
    """Bonferroni-corrected two-sided p-value of the rank-sum test between ``a`` and ``b``
    (module doc); 1.0 when either side has no run or every run ties."""
    if not a or not b:
        return 1.0
    x, y = order_scores(a, b)
    if np.all(np.concatenate([x, y]) == x[0]):
        return 1.0
    p = float(mannwhitneyu(x, y, alternative="two-sided").pvalue)
    return min(1.0, p * max(int(comparisons), 1)) if math.isfinite(p) else 1.0


def significant(p: float) -> bool:
    """Whether a corrected p-value marks a significant difference (p < ALPHA)."""
    return p < ALPHA


__all__ = ["ALPHA", "Outcome", "order_scores", "rank_sum_p", "significant"]


def rank_sum_p_raw(a: Sequence[Outcome], b: Sequence[Outcome]) -> float:
    """The uncorrected two-sided p of the rank-sum test (for a correction over many pairs)."""
    return rank_sum_p(a, b, 1)


def holm(ps: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of ``ps`` (Holm 1979), in their order: the i-th smallest
    p becomes ``max over j <= i of min(1, (m - j + 1) p_(j))``; it controls the family-wise
    error at ALPHA like Bonferroni, and rejects at least as much.

    >>> holm([0.01, 0.04, 0.03])
    [0.03, 0.06, 0.06]
    """
    order = sorted(range(len(ps)), key=lambda i: ps[i])
    out = [1.0] * len(ps)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(ps) - rank) * float(ps[i])))
        out[i] = running
    return out
