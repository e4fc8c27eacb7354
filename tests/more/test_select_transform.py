"""The ``"select"`` reward transform (issue 31): the pool-fitted surrogates choose the rank
scores or the robust transform at every fit by their leave-one-out predictions."""

import numpy as np
import pytest

from more import SamplePool, make_optimizer
from more.estimators.auto import LSAuto
from more.estimators.kf import KF
from more.estimators.ls import LS
from more.estimators.ridge import ridge_fit, ridge_fit_loo
from more.estimators.rls import RLS
from more.features import Quadratic
from more.maps.lowrank import LowRank
from more.preprocessing import Preprocessing
from more.transform_rules import AUTO_SWITCH, loo_agreement, select_transform

SELECT = {"reward_transform": "select"}


def quadratic_pool(seed: int, d: int, n: int) -> tuple[SamplePool, np.ndarray, np.ndarray]:
    """``n`` samples of ``N(0.3, 0.5^2 I)`` with the rewards of a concave quadratic."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((d, d))
    true = Quadratic(-(A @ A.T) - np.eye(d), rng.standard_normal(d), 1.0)
    mean, cov = np.full(d, 0.3), 0.25 * np.eye(d)
    X = rng.multivariate_normal(mean, cov, size=n)
    pool = SamplePool(d, n)
    pool.add(X, true(X))
    return pool, mean, cov


def noise_pool(seed: int, d: int, n: int) -> tuple[SamplePool, np.ndarray, np.ndarray]:
    """Rewards that no model predicts: independent of the samples."""
    rng = np.random.default_rng(seed)
    pool = SamplePool(d, n)
    pool.add(rng.standard_normal((n, d)), rng.standard_normal(n))
    return pool, np.zeros(d), np.eye(d)


def test_ridge_fit_loo_equals_ridge_fit_and_refits():
    """Every column: ``ridge_fit``'s coefficients, and residuals equal to the refits
    without each sample, by hand."""
    rng = np.random.default_rng(3)
    n, D = 25, 9
    H = np.hstack([np.ones((n, 1)), rng.standard_normal((n, D - 1))])
    Y = rng.standard_normal((n, 2))
    for lam in (1e-6, 0.5):
        beta, e = ridge_fit_loo(H, Y, lam)
        for k in range(2):
            np.testing.assert_allclose(beta[:, k], ridge_fit(H, Y[:, k], lam), rtol=1e-9,
                                       atol=1e-12)  # fmt: skip
            refit = [Y[i, k] - H[i] @ ridge_fit(np.delete(H, i, 0), np.delete(Y[:, k], i), lam)
                     for i in range(n)]  # fmt: skip
            np.testing.assert_allclose(e[:, k], refit, rtol=1e-8, atol=1e-10)


def test_ridge_fit_loo_marks_an_interpolating_fit():
    """As many samples as coefficients: every sample is interpolated, no residual is finite."""
    rng = np.random.default_rng(4)
    H = np.hstack([np.ones((6, 1)), rng.standard_normal((6, 5))])
    beta, e = ridge_fit_loo(H, rng.standard_normal((6, 1)), 0.0)
    assert np.all(np.isinf(e)) and np.all(np.isfinite(beta))
    assert loo_agreement(np.arange(6.0), e[:, 0]) == -np.inf


def test_select_rule_by_hand():
    assert select_transform({"rank": 0.2, "robust": AUTO_SWITCH}) == "robust"
    assert select_transform({"rank": 0.2, "robust": AUTO_SWITCH - 1e-9}) == "rank"  # the bar
    assert select_transform({"rank": 0.95, "robust": 0.9}) == "rank"  # and better than rank
    assert select_transform({"rank": -np.inf, "robust": -np.inf}) == "rank"
    y = np.array([1.0, 2.0, 3.0, 4.0])
    assert loo_agreement(y, np.array([0.1, -0.1, 0.1, -0.1])) == pytest.approx(1.0)
    assert loo_agreement(y, 2.0 * y - 5.0) == pytest.approx(-1.0)  # predictions 5 - y


@pytest.mark.parametrize("make", [
    lambda pre: LS(pre), lambda pre: LS(pre, LowRank(rank=3)), lambda pre: LSAuto(pre),
])
def test_select_takes_robust_on_a_quadratic_and_gives_its_model(make):
    """A noise-free quadratic: the robust fit predicts every left-out sample exactly, so it is
    chosen, and the model is the one the surrogate fits with ``"robust"`` alone (the low-rank
    map with rank 3 of d = 4 fits this quadratic exactly: its agreement is 1)."""
    pool, mean, cov = quadratic_pool(1, 4, 60)
    sur = make(Preprocessing(**SELECT))
    model = sur.fit(pool, mean, cov)
    assert sur.preprocessing.current_transform == "robust"
    assert sur.last_agreement["robust"] == pytest.approx(1.0)
    assert sur.last_agreement["rank"] < 1.0
    alone = make(Preprocessing(reward_transform="robust")).fit(pool, mean, cov)
    X = np.random.default_rng(2).standard_normal((10, 4))
    np.testing.assert_allclose(model(X), alone(X), rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("make", [lambda pre: LS(pre), lambda pre: LSAuto(pre)])
def test_select_keeps_the_rank_scores_where_nothing_predicts(make):
    pool, mean, cov = noise_pool(5, 3, 40)
    sur = make(Preprocessing(**SELECT))
    model = sur.fit(pool, mean, cov)
    assert sur.preprocessing.current_transform == "rank"
    assert max(sur.last_agreement.values()) < AUTO_SWITCH
    alone = make(Preprocessing(reward_transform="rank")).fit(pool, mean, cov)
    X = np.random.default_rng(6).standard_normal((10, 3))
    np.testing.assert_allclose(model(X), alone(X), rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("surrogate", [RLS, KF])
def test_a_recursive_surrogate_refuses_select(surrogate):
    with pytest.raises(ValueError, match="reward_transform: 'select'"):
        surrogate(Preprocessing(**SELECT))
    with pytest.raises(ValueError, match="reward_transform"):
        make_optimizer("more-rls", dim=3, mean=np.zeros(3), sigma=1.0, seed=0, **SELECT)


def test_pool_fitted_variants_default_to_select():
    for name in ("more-ls", "more-ls-block", "more-ls-lowrank", "more-ls-auto"):
        opt = make_optimizer(name, dim=6, mean=np.zeros(6), sigma=1.0, seed=0)
        assert opt.search.surrogate.preprocessing.reward_transform == "select", name
    for name in ("more-rls", "more-kf", "more-rls-lowrank", "more-blr-published"):
        opt = make_optimizer(name, dim=6, mean=np.zeros(6), sigma=1.0, seed=0)
        assert opt.search.surrogate.preprocessing.reward_transform == "auto", name
