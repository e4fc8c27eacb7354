"""Rankings that say how sure they are (issue 19): the rank-sum test and the pooled board."""

from __future__ import annotations

import math

import pytest
from scipy.stats import mannwhitneyu

from suite.report.pooled import FAILURE_PENALTY, BoardResult, pooled_ranking
from suite.report.significance import Outcome, order_scores, rank_sum_p, significant


def test_all_solved_equals_scipys_rank_sum_test_on_the_runtimes():
    a = [120, 340, 95, 410, 230, 180]
    b = [510, 620, 300, 880, 450, 700, 390]
    expected = mannwhitneyu(a, b, alternative="two-sided").pvalue
    got = rank_sum_p([Outcome(h, 0.0) for h in a], [Outcome(h, 0.0) for h in b])
    assert got == pytest.approx(expected, rel=1e-12)
    assert rank_sum_p([Outcome(h, 0.0) for h in a], [Outcome(h, 0.0) for h in b],
                      comparisons=4) == pytest.approx(min(1.0, 4 * expected), rel=1e-12)


def test_failures_rank_after_every_success_ordered_by_best_error():
    # by hand: the joint order is 100 < 200 < 900 < (fail 0.02) < (fail 0.5) = (fail 0.5)
    # < (fail inf); scipy on those positions gives the same statistic as on any scores
    # with that order
    a = [Outcome(100, 0.0), Outcome(None, 0.5), Outcome(900, 0.0)]
    b = [Outcome(200, 0.0), Outcome(None, 0.02), Outcome(None, 0.5), Outcome(None, math.inf)]
    x, y = order_scores(a, b)
    assert list(x) == [100, 902, 900] and list(y) == [200, 901, 902, 903]
    positions_a, positions_b = [1, 5.5, 3], [2, 4, 5.5, 7]
    expected = mannwhitneyu(positions_a, positions_b, alternative="two-sided").pvalue
    assert rank_sum_p(a, b) == pytest.approx(expected, rel=1e-12)


def test_identical_sides_and_empty_sides_are_not_significant():
    same = [Outcome(None, math.inf)] * 5
    assert rank_sum_p(same, same) == 1.0
    assert rank_sum_p([], same) == 1.0
    clear = rank_sum_p([Outcome(h, 0) for h in range(10, 20)],
                       [Outcome(None, 1.0)] * 10)
    assert significant(clear) and not significant(rank_sum_p(
        [Outcome(h, 0) for h in range(10, 20)], [Outcome(None, 1.0)] * 10, comparisons=1e9))


def test_pooled_ranking_puts_a_failing_optimiser_below_one_that_solves_every_task():
    results = [
        # "fast-but-brittle": best on two tasks, fails the third
        BoardResult("viapoint", 6000, "brittle", 900.0, 5, 5),
        BoardResult("hole", 4000, "brittle", 400.0, 5, 5),
        BoardResult("noisy", 6000, "brittle", math.inf, 0, 5),
        # "steady": three times slower everywhere, solves everything
        BoardResult("viapoint", 6000, "steady", 2700.0, 5, 5),
        BoardResult("hole", 4000, "steady", 1200.0, 5, 5),
        BoardResult("noisy", 6000, "steady", 3000.0, 5, 5),
        BoardResult("viapoint", 6000, "partial", 3000.0, 5, 5),  # not run on the others
        BoardResult("nobody", 1000, "steady", math.inf, 0, 5),
        BoardResult("nobody", 1000, "brittle", math.inf, 0, 5),
    ]
    entries, left_out = pooled_ranking(results)
    assert left_out == ["nobody"]
    ranked = {e.label: e for e in entries}
    assert ranked["steady"].rank == 1 and ranked["brittle"].rank == 2
    # by hand: steady 3 * 3 * 1 -> (9)^(1/3); brittle 1 * 1 * (10 * 6000 / 3000)
    assert ranked["steady"].score == pytest.approx(9 ** (1 / 3))
    assert ranked["brittle"].score == pytest.approx((FAILURE_PENALTY * 6000 / 3000) ** (1 / 3))
    assert ranked["brittle"].boards_solved == 2 and ranked["steady"].boards_solved == 3
    assert ranked["partial"].rank == 0 and set(ranked["partial"].missing) == {"hole", "noisy"}
