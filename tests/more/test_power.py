"""Episodic PoWER (more.baselines.power): updates derived by hand."""

import math

import numpy as np
import pytest

from more.baselines.power import PoWER, power_weights


def test_positive_transform_of_the_returns():
    np.testing.assert_allclose(power_weights(np.array([7.0, 5.0, 6.0])),
                               [1.0, math.exp(-1.0), math.exp(-0.5)])
    np.testing.assert_allclose(power_weights(np.array([2.0, 2.0])), [1.0, 1.0])


def test_updates_derived_by_hand():
    """d = 1, n_best = 2: the mean moves to the Q-weighted average of the kept rollouts;
    the variance is adapted once two are kept, about the mean before the update."""
    opt = PoWER(1, np.zeros(1), 1.0, seed=0, n_best=2)
    opt.ask()
    opt.tell(np.array([[1.0]]), np.array([5.0]))  # one kept rollout: Q = 1
    assert opt.mean == pytest.approx([1.0])
    assert opt.cov == pytest.approx(np.array([[1.0]]))  # fewer than n_best: initial sigma
    opt.tell(np.array([[3.0]]), np.array([7.0]))  # kept (3, 7), (1, 5): Q = 1, e^-1
    e = math.exp(-1.0)
    m2 = 1.0 + (1.0 * (3 - 1) + e * (1 - 1)) / (1 + e)
    assert opt.mean == pytest.approx([m2])
    assert opt.cov == pytest.approx(np.array([[(1.0 * 2**2 + e * 0.0) / (1 + e)]]))
    opt.tell(np.array([[0.0]]), np.array([1.0]))  # worse than both: the store is the same
    m3 = (3.0 + e * 1.0) / (1 + e)
    assert opt.mean == pytest.approx([m3])
    assert opt.cov == pytest.approx(np.array([[((3 - m2) ** 2 + e * (1 - m2) ** 2) / (1 + e)]]))


class FixedExploration(PoWER):
    """PoWER with the class's other constant: the exploration variance not adapted."""

    adapt_variance = False


def test_fixed_exploration_keeps_the_initial_variance():
    opt = FixedExploration(2, sigma=0.3, seed=0, n_best=2)
    assert type(opt.restarted(2.0)) is FixedExploration
    for _ in range(5):
        X = opt.ask()
        opt.tell(X, -np.sum(X**2, axis=1))
    np.testing.assert_allclose(opt.cov, 0.09 * np.eye(2))


@pytest.mark.parametrize(("options", "message"), [
    ({"n_best": 1}, "n_best: expected an integer >= 2"),
    ({"samples": 0}, "samples: expected an integer >= 1"),
])
def test_bad_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        PoWER(3, **options)
