"""MORE's model optimum as a candidate (``optimum_epsilon``, more-rls-opt): the candidate is
the fitted model's best point within the KL ball of the distribution it was fitted for,
derived here by hand on exact quadratic models, and it is asked right after the mean."""

from __future__ import annotations

import numpy as np
import pytest

from more import make_optimizer
from more.core import MORE
from more.estimators.ls import LS
from more.maps.full import Full
from more.preprocessing import Preprocessing
from more.updates.joint import JointUpdate
from more.updates.schedules import PathSchedule

D = 3
A = np.diag([1.0, 4.0, 9.0])


def quadratic(X, centre):
    return -np.einsum("ni,ij,nj->n", X - centre, A, X - centre)


def fitted_once(centre, optimum_epsilon, sigma=1.0):
    """MORE with an exact least-squares model, told one batch of ``-(x - c)^T A (x - c)``;
    with the distribution the model was fitted for."""
    pre = Preprocessing(whiten=True, reward_transform="standardize")
    opt = MORE(D, np.zeros(D), sigma, 0, surrogate=LS(pre, Full(), ridge=0.0),
               update=JointUpdate(PathSchedule()), samples=12, pool_size=12,
               optimum_epsilon=optimum_epsilon)
    mean, chol = opt.mean, np.linalg.cholesky(opt.cov)
    X = opt.ask()
    opt.tell(X, quadratic(X, centre))
    return opt, mean, chol


def test_inside_the_ball_the_candidate_is_the_models_optimum():
    """c = (0.5, 0, 0) lies 0.5 standard deviations from the mean, inside a ball of
    radius sqrt(2 * 2) = 2: the candidate is the exact model's argmax, c itself."""
    centre = np.array([0.5, 0.0, 0.0])
    opt, _, _ = fitted_once(centre, 2.0)
    np.testing.assert_allclose(opt.optimum, centre, atol=1e-8)
    X = opt.ask()
    assert np.array_equal(X[0], opt.mean) and np.array_equal(X[1], opt.optimum)


def test_outside_the_ball_the_candidate_is_the_best_point_on_its_edge():
    """c = (5, 0, 0) lies 5 standard deviations away; with epsilon 0.5 the candidate lies
    on the sphere |z| = 1 of the fitting distribution (here sigma = 1, z = x), and no point
    of that sphere scores higher on the model (the exact quadratic)."""
    centre = np.array([5.0, 0.0, 0.0])
    opt, mean, chol = fitted_once(centre, 0.5)
    z = np.linalg.solve(chol, opt.optimum - mean)
    assert np.linalg.norm(z) == pytest.approx(1.0, rel=1e-8)
    rng = np.random.default_rng(1)
    on_edge = rng.standard_normal((2000, D))
    on_edge /= np.linalg.norm(on_edge, axis=1, keepdims=True)
    best = quadratic(mean + on_edge @ chol.T, centre).max()
    assert quadratic(opt.optimum[None], centre)[0] >= best
    # along the first axis: the edge point nearest c, (1, 0, 0)
    np.testing.assert_allclose(opt.optimum, [1.0, 0.0, 0.0], atol=1e-6)


def test_off_by_default_and_refused_when_not_positive():
    opt = make_optimizer("more-rls", dim=D, seed=0)
    X = opt.ask()
    opt.tell(X, quadratic(X, np.ones(D)))
    assert opt.search.optimum_epsilon is None and opt.search.optimum is None
    with pytest.raises(ValueError, match=r"optimum_epsilon: expected a positive"):
        make_optimizer("more-rls-opt", dim=D, optimum_epsilon=0.0)


def test_more_rls_opt_asks_its_optimum_after_the_mean_and_keeps_it_after_a_restart():
    opt = make_optimizer("more-rls-opt", dim=D, mean=np.full(D, 2.0), sigma=0.5, seed=3)
    assert opt.search.optimum_epsilon == 2.0
    for _ in range(5):
        X = opt.ask()
        if opt.search.optimum is not None:
            assert np.array_equal(X[1], opt.search.optimum)
        opt.tell(X, quadratic(X, np.zeros(D)))
    assert opt.search.optimum is not None
    nxt = opt.search.restarted(2.0)
    assert nxt.optimum_epsilon == 2.0 and nxt.optimum is None  # a new search asks anew
