"""Episodic REPS (more.baselines.reps): the dual's temperature and one update by hand."""

import math

import numpy as np
import pytest

from more.baselines.reps import REPS, reps_weights

# two returns 0 and 1, weights (1/4, 3/4): then exp(1/eta) = 3 and the KL bound that
# binds is KL((1/4, 3/4) || (1/2, 1/2))
P = np.array([0.25, 0.75])
KL = float(np.sum(P * np.log(2 * P)))


def test_dual_gives_the_temperature_derived_by_hand():
    w, eta = reps_weights(np.array([0.0, 1.0]), KL)
    assert eta == pytest.approx(1 / math.log(3), rel=1e-6)
    np.testing.assert_allclose(w, P, atol=1e-7)


def test_weights_do_not_depend_on_the_scale_and_shift_of_the_returns():
    w, _ = reps_weights(np.array([0.0, 1.0]), KL)
    w2, _ = reps_weights(np.array([-7.0, 93.0]), KL)
    np.testing.assert_allclose(w, w2, atol=1e-12)


@pytest.mark.parametrize("epsilon", [0.1, 0.5, 1.0])
def test_kl_of_the_weights_is_the_bound(epsilon):
    """At the dual's minimiser the bound binds: KL(p || uniform) = epsilon (< log N)."""
    R = np.random.default_rng(1).normal(size=40)
    w, _ = reps_weights(R, epsilon)
    assert w.sum() == pytest.approx(1.0)
    assert float(np.sum(w * np.log(len(w) * w))) == pytest.approx(epsilon, abs=1e-6)
    assert np.all(np.diff(w[np.argsort(R)]) >= 0)  # more return, more weight


def test_one_update_derived_by_hand():
    """d = 1, samples 0 and 2 of returns 0 and 1: weights (1/4, 3/4), mean
    0/4 + 2 * 3/4 = 1.5, variance (1/4) 1.5^2 + (3/4) 0.5^2 = 0.75."""
    opt = REPS(1, np.zeros(1), 1.0, seed=0, samples=2, pool_size=2, epsilon=KL, ridge=0.0)
    opt.ask()
    opt.tell(np.array([[0.0], [2.0]]), np.array([0.0, 1.0]))
    assert opt.mean == pytest.approx([1.5], abs=1e-6)
    assert opt.cov == pytest.approx(np.array([[0.75]]), abs=1e-6)
    assert opt.last_update_info["kl"] == pytest.approx(KL, abs=1e-7)


def test_ridge_keeps_the_covariance_positive_definite():
    """Two samples in d = 3: the weighted ML covariance has rank 1; the ridge adds
    ridge * tr / d on the diagonal."""
    opt = REPS(3, np.zeros(3), 1.0, seed=0, samples=2, pool_size=2, ridge=1e-3)
    opt.ask()
    X = np.array([[0.0, 0, 0], [1.0, 1, 1]])
    opt.tell(X, np.array([0.0, 1.0]))
    w, _ = reps_weights(np.array([0.0, 1.0]), 0.5)
    m = w @ X
    ml = (w[:, None] * (X - m)).T @ (X - m)
    np.testing.assert_allclose(opt.cov, ml + 1e-3 * np.trace(ml) / 3 * np.eye(3), atol=1e-9)
    assert np.linalg.eigvalsh(opt.cov).min() > 0


def test_samples_of_earlier_iterations_are_reused_up_to_the_pool():
    opt = REPS(2, seed=0, samples=3, pool_size=5)
    for _ in range(3):
        X = opt.ask()
        opt.tell(X, -np.sum(X**2, axis=1))
    assert opt.last_update_info["pool"] == 5
    assert REPS(25).pool_size == 13 * 4  # the fewest batches of 13 holding 2 (d + 1) = 52


def test_restart_grows_the_batch_and_its_pool():
    opt = REPS(25, seed=0)
    nxt = opt.restarted(2.0)
    assert (nxt.samples, nxt.pool_size) == (26, 52)
    assert np.array_equal(nxt.mean, opt.mean) and nxt.rng is opt.rng


@pytest.mark.parametrize(("options", "message"), [
    ({"epsilon": 0.0}, "epsilon: expected a positive"),
    ({"samples": 1}, "samples: expected an integer >= 2"),
    ({"pool_size": 1}, "pool_size: expected an integer >= 2"),
    ({"ridge": -1.0}, "ridge: expected a finite number >= 0"),
])
def test_bad_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        REPS(3, **options)
