"""The ``path`` entropy schedule (CSA's evolution path as an entropy target, more.core)."""

import math

import numpy as np
import pytest
from scipy.stats import kendalltau
from test_dual_update import FixedModel, random_problem

from more.core import MORE, gaussian_entropy, gaussian_kl, kendall_tau
from more.features import Quadratic
from more.ls import LS


@pytest.mark.parametrize("trial", range(12))
def test_path_schedule_keeps_kl_and_entropy_bounds(trial):
    rng = np.random.default_rng(300 + trial)
    d = int(rng.integers(1, 8))
    eps = float(10.0 ** rng.uniform(-2, 0.3))
    model = random_problem(rng, d, definite=trial % 3 != 0)
    opt = MORE(
        d,
        rng.standard_normal(d),
        1.0,
        seed=trial,
        surrogate=FixedModel(model),
        epsilon=eps,
        samples=2,
        gamma=0.9,
        entropy_schedule="path",
    )
    for _ in range(6):
        old_mean, old_cov = opt.mean, opt.cov
        h = gaussian_entropy(old_cov)
        expected = h - 0.1 * (h - opt.entropy_floor) + opt.path_correction
        X = opt.ask()
        opt.tell(X, np.zeros(len(X)))
        info = opt.last_update_info
        assert info["updated"], info
        if not info.get("beta_clipped"):
            assert np.isclose(info["beta"], expected)
        else:
            assert expected > h and np.isclose(info["beta"], h)
        assert gaussian_kl(opt.mean, opt.cov, old_mean, old_cov) <= eps * (1 + 1e-3)
        assert gaussian_entropy(opt.cov) >= info["beta"] - 1e-6


def test_path_by_hand_linear_model_grows_entropy():
    """A linear model (constant gradient): every mean step points the same way.

    d = 1, c = 0.5, damp = 1.5, epsilon = 0.5 (r = 1).  The first update starts from
    p = 0, so beta = H - (1 - gamma)(H - H0) - d c / (2 damp) = H - loss - 1/6.  The
    path then is p1 = sqrt(c (2 - c)) z1 = sqrt(0.75) z1 with z1 the first whitened
    step; with the steps aligned ``|p|`` keeps growing, and once ``|p|^2 >= 2`` the
    correction is + d c / (2 damp) = +1/6 nats: the bound forces the entropy up.
    """
    model = Quadratic(np.zeros((1, 1)), np.array([10.0]), 0.0)  # f = 10 x: push to +inf
    opt = MORE(
        1,
        np.zeros(1),
        1.0,
        seed=0,
        surrogate=FixedModel(model),
        epsilon=0.5,
        samples=2,
        gamma=0.99,
        min_std=1e-3,
        entropy_schedule="path",
        path_c=0.5,
        path_damp=1.5,
    )
    h0 = gaussian_entropy(opt.cov)
    X = opt.ask()
    opt.tell(X, np.zeros(2))
    info = opt.last_update_info
    loss = 0.01 * (h0 - opt.entropy_floor)
    assert math.isclose(info["beta"], h0 - loss - 1.0 / 6.0, rel_tol=1e-12)
    z1 = opt.mean[0] / 1.0  # whitened step from N(0, 1)
    assert z1 > 0
    assert math.isclose(opt.path[0], math.sqrt(0.75) * z1, rel_tol=1e-12)
    for _ in range(10):
        X = opt.ask()
        opt.tell(X, np.zeros(2))
    assert float(opt.path @ opt.path) >= 2.0
    assert math.isclose(opt.path_correction, 1.0 / 6.0, rel_tol=1e-12)
    h = gaussian_entropy(opt.cov)
    X = opt.ask()
    opt.tell(X, np.zeros(2))
    info = opt.last_update_info
    assert info["updated"] and not info.get("beta_clipped")
    assert info["beta"] > h  # the lower bound is above the old entropy
    assert gaussian_entropy(opt.cov) >= info["beta"] - 1e-6 > h


def test_path_shrinks_faster_when_the_mean_stands_still():
    """At the model's optimum the steps vanish, |p| -> 0: beta = H - loss - d c / (2 damp)."""
    d = 3
    model = Quadratic(-np.eye(d), np.zeros(d), 0.0)  # optimum at the initial mean
    opt = MORE(
        d,
        np.zeros(d),
        1.0,
        seed=1,
        surrogate=FixedModel(model),
        samples=2,
        gamma=0.99,
        entropy_schedule="path",
    )
    for _ in range(30):
        h = gaussian_entropy(opt.cov)
        X = opt.ask()
        opt.tell(X, np.zeros(2))
    c = 4.0 / (d + 7.0)
    loss = 0.01 * (h - opt.entropy_floor)
    assert float(opt.path @ opt.path) < 1e-12
    assert math.isclose(
        opt.last_update_info["beta"], h - loss - d * c / (2 * (1 + c)), rel_tol=1e-9
    )


@pytest.mark.parametrize("aligned", [True, False])
def test_path_boost_adds_only_the_growing_half_of_the_path_term(aligned):
    """``path-boost``: beta = H - boost loss + max(path term, 0) (module doc).

    With a linear model the steps align, the path term turns positive and is added; with the
    optimum at the mean the path vanishes, its term is -d c / (2 damp) and is dropped, so
    beta is the thesis schedule's ``H - boost loss``.
    """
    d = 2
    if aligned:
        model = Quadratic(np.zeros((d, d)), np.full(d, 10.0), 0.0)
    else:
        model = Quadratic(-np.eye(d), np.zeros(d), 0.0)
    opt = MORE(d, np.zeros(d), 1.0, seed=2, surrogate=FixedModel(model), samples=2,
               gamma=0.99, min_std=1e-3, step_ref=0.1, entropy_schedule="path-boost")
    for _ in range(25):
        h = gaussian_entropy(opt.cov)
        boost, term = opt.entropy_boost, opt.path_correction
        X = opt.ask()
        opt.tell(X, np.zeros(2))
        info = opt.last_update_info
        want = h - boost * 0.01 * (h - opt.entropy_floor) + max(term, 0.0)
        if not info.get("beta_clipped"):
            assert math.isclose(info["beta"], want, rel_tol=1e-12, abs_tol=1e-12)
    assert (term > 0) == aligned


def test_unknown_schedule_is_refused():
    with pytest.raises(ValueError, match=r"entropy_schedule: expected one of thesis, path"):
        MORE(2, surrogate=FixedModel(None), entropy_schedule="csa")


def test_validity_term_by_hand():
    """Returns ranked as the model ranks them: tau = 1, no term; reversed: tau = -1.

    d = 2, c = 4 / 9, gain 0.05, target 0.8.  The first batch has no earlier model to rank
    it.  The second is ranked exactly (tau = 1): tau_bar = 1 >= target, no correction.  The
    third is ranked in reverse (tau = -1): tau_bar = (1 - c) 1 + c (-1) = 1 - 2c = 1/9, and
    beta loses d gain (target - 1/9) = 0.1 (0.8 - 1/9) nats more than the path schedule.
    """
    d, c = 2, 4.0 / 9.0
    model = Quadratic(-np.eye(d), np.array([1.0, -2.0]), 0.0)
    opt = MORE(d, np.zeros(d), 1.0, seed=3, surrogate=FixedModel(model), samples=5,
               gamma=0.99, entropy_schedule="path", validity_gain=0.05, validity_target=0.8)
    for sign, tau, tau_bar in [(1.0, None, None), (1.0, 1.0, 1.0), (-1.0, -1.0, 1 - 2 * c)]:
        h = gaussian_entropy(opt.cov)
        path_term = opt.path_correction
        X = opt.ask()
        opt.tell(X, sign * model(X))
        info = opt.last_update_info
        assert info.get("model_tau") == (None if tau is None else pytest.approx(tau))
        assert opt.model_validity == (None if tau_bar is None else pytest.approx(tau_bar))
        extra = 0.0 if tau_bar is None else 0.1 * max(0.0, 0.8 - tau_bar)
        want = h - 0.01 * (h - opt.entropy_floor) + path_term - extra
        assert math.isclose(info["beta"], want, rel_tol=1e-12, abs_tol=1e-12)
    assert math.isclose(opt.validity_correction, 0.1 * (0.8 - 1.0 / 9.0), rel_tol=1e-12)


def test_validity_ranks_the_new_batch_with_the_model_fitted_before_it():
    """Out of sample: tau compares the *previous* fit's predictions with the new returns."""
    def f(X):
        return -np.sum((X - 1.0) ** 2, axis=1) + np.sin(3.0 * X[:, 0])

    opt = MORE(2, np.zeros(2), 1.0, seed=4, surrogate=LS(), samples=8, pool_size=16,
               gamma=0.99, entropy_schedule="path", validity_gain=0.02)
    X = opt.ask()
    opt.tell(X, f(X))
    for _ in range(3):
        before = opt.last_model
        X = opt.ask()
        R = f(X)
        opt.tell(X, R)
        assert opt.last_update_info["model_tau"] == pytest.approx(
            kendalltau(before(X), R).statistic, abs=1e-12)
        assert opt.last_model is not before  # the fit that follows uses the batch


@pytest.mark.parametrize("bad, message", [
    ({"validity_gain": -0.1}, r"validity_gain: expected a finite number >= 0, got -0.1"),
    ({"validity_gain": float("nan")}, r"validity_gain: expected a finite number >= 0, got nan"),
    ({"validity_target": 1.5}, r"validity_target: expected a number in \[0, 1\], got 1.5"),
])
def test_bad_validity_options(bad, message):
    with pytest.raises(ValueError, match=message):
        MORE(2, surrogate=FixedModel(None), **bad)


@pytest.mark.parametrize("n, ties", [(3, False), (7, True), (13, False), (13, True), (40, True)])
def test_kendall_tau_equals_scipys_tau_b(n, ties):
    rng = np.random.default_rng(n)
    x = rng.standard_normal(n)
    y = x + rng.standard_normal(n)
    if ties:
        x, y = np.round(x), np.round(2 * y) / 2
    assert kendall_tau(x, y) == pytest.approx(kendalltau(x, y).statistic, abs=1e-12)
    assert math.isnan(kendall_tau(np.ones(n), y))  # no untied pair: undefined
