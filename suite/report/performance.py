"""COCO's performance measures over a set of runs: aRT per target and its bootstrap interval.

``aRT`` (average running time; Hansen et al. 2016, "COCO: performance assessment", sec. 3)
of a target over ``n`` runs, ``s`` of which reached it: the episodes spent by all runs,
a successful run counting its episodes until its first hit and an unsuccessful one all it
spent, divided by ``s``; ``inf`` when ``s = 0``. It is the expected cost of reaching the
target by restarting the algorithm until it succeeds.

Its confidence interval comes from the same restart picture (COCO's *simulated
restarts*): a simulated run draws runs uniformly with replacement until it draws a
successful one, and costs the spent episodes of the unsuccessful draws plus the hit of the
successful one; its expectation is the aRT. One bootstrap replicate is the mean of ``n``
simulated runs (the aRT of a resampled set of ``n`` runs), and the interval is the
percentile interval of :data:`BOOTSTRAP_SAMPLES` replicates, drawn from a fixed seed so
that a leaderboard is reproducible.

Stragglers (the stall check of issue 10): runs that did not reach a target within
:data:`STRAGGLER_FACTOR` times the median first hit of all runs, unsolved runs included
(an unsolved run counts as ``inf``, as in :func:`quartiles`). A benchmark user reads it as
"how often does a restart pay": aRT averages stalls away, this count shows them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

BOOTSTRAP_SAMPLES = 10_000
CONFIDENCE = 0.95
BOOTSTRAP_SEED = 0
STRAGGLER_FACTOR = 3.0


def art(hits: Sequence[int | None], spent: Sequence[int]) -> float:
    """aRT of one target: ``hits[i]`` the first-hit episode of run i (None: never) and
    ``spent[i]`` the episodes run i spent in all."""
    if len(hits) != len(spent):
        raise ValueError(f"hits and spent: expected equal lengths, got {len(hits)} and "
                         f"{len(spent)}")
    successes = sum(h is not None for h in hits)
    if successes == 0:
        return math.inf
    total = sum(int(h) if h is not None else int(e) for h, e in zip(hits, spent, strict=True))
    return total / successes


def art_interval(
    hits: Sequence[int | None],
    spent: Sequence[int],
    samples: int = BOOTSTRAP_SAMPLES,
    confidence: float = CONFIDENCE,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[float, float]:
    """Bootstrap percentile interval of the aRT by simulated restarts (module doc).

    Returns ``(inf, inf)`` without any success. The percentiles are taken as order
    statistics (``inverted_cdf``), so the bounds are values replicates actually took.
    """
    n = len(hits)
    succ = np.array([h for h in hits if h is not None], dtype=np.float64)
    fail = np.array([e for h, e in zip(hits, spent, strict=True) if h is None],
                    dtype=np.float64)
    if succ.size == 0:
        return math.inf, math.inf
    rng = np.random.default_rng(seed)
    draws = samples * n
    # failures before the first success: geometric with success probability s / n
    failures = rng.geometric(succ.size / n, size=draws) - 1
    cost = succ[rng.integers(succ.size, size=draws)]
    if fail.size and failures.sum():
        picks = fail[rng.integers(fail.size, size=int(failures.sum()))]
        owner = np.repeat(np.arange(draws), failures)
        cost = cost + np.bincount(owner, weights=picks, minlength=draws)
    replicates = cost.reshape(samples, n).mean(axis=1)
    tail = (1.0 - confidence) / 2.0
    lo, hi = np.percentile(replicates, [100 * tail, 100 * (1 - tail)], method="inverted_cdf")
    return float(lo), float(hi)


def stragglers(hits: Sequence[int | None], factor: float = STRAGGLER_FACTOR) -> int:
    """Runs with no hit or a first hit later than ``factor`` times the median hit (module doc)."""
    if not hits:
        return 0
    median = quartiles([math.inf if h is None else float(h) for h in hits])[0]
    return sum(h is None or h > factor * median for h in hits)


def quartiles(values: Sequence[float]) -> tuple[float, float, float]:
    """``(median, 25 %, 75 %)``; infinite values count as the largest (as in COCO's tables)."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0:
        return math.nan, math.nan, math.nan
    q1, med, q3 = np.percentile(arr, [25, 50, 75], method="inverted_cdf")
    return float(med), float(q1), float(q3)


__all__ = ["BOOTSTRAP_SAMPLES", "CONFIDENCE", "STRAGGLER_FACTOR", "art", "art_interval",
           "quartiles", "stragglers"]
