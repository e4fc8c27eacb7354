"""The ``path`` entropy schedule (CSA's evolution path as an entropy target, more.core)."""

import math

import numpy as np
import pytest
from test_dual_update import FixedModel, random_problem

from more.core import MORE, gaussian_entropy, gaussian_kl
from more.features import Quadratic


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
