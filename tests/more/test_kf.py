"""Pool-free Kalman surrogates (more.estimators.kf): batch posterior, exact prediction,
learned noise."""

import numpy as np
import pytest

from more import make_optimizer
from more.estimators.kf import KF, whitened_step_kl
from more.features import Quadratic, affine_feature_map, quadratic_features
from more.kalman import KalmanState
from more.maps.full import FullMap
from more.pool import SamplePool
from more.preprocessing import Preprocessing
from more.whitening import Whitening

STANDARDIZE = Preprocessing(reward_transform="standardize")
RAW = Preprocessing(normalize=False)


def true_quadratic(rng, d):
    A = rng.standard_normal((d, d))
    return Quadratic(-(A @ A.T) - 0.5 * np.eye(d), rng.standard_normal(d), 2.0)


def random_distribution(rng, d, scale=1.0):
    B = rng.standard_normal((d, d))
    return rng.standard_normal(d), scale * (0.3 * B @ B.T + 0.2 * np.eye(d))


def feed(sur, rng, f, mean, cov, n, noise=0.0):
    """One fit on a pool of ``n`` fresh samples from ``N(mean, cov)``; returns them."""
    X = rng.multivariate_normal(mean, cov, size=n)
    y = f(X) + noise * rng.standard_normal(n)
    pool = SamplePool(len(mean), n)
    pool.add(X, y)
    model = sur.fit(pool, mean, cov)
    return X, y, model


@pytest.mark.parametrize("moving", [False, True])
def test_zero_drift_equals_the_batch_posterior(moving):
    """With zero drift (and no KL noise) the filter is Bayesian linear regression, eq. 2.6.

    Batch posterior in the first iteration's whitened coordinates z1 (prior N(m0, P0)):
    ``P = (P0^-1 + H^T H / s2)^-1``, ``m = P (H^T y / s2 + P0^-1 m0)``; the filter's
    belief, carried to the last iteration's coordinates, must be ``N(T m, T P T^T)`` with
    ``T`` the exact feature map from the last coordinates back to z1.
    """
    rng = np.random.default_rng(0)
    d, s2 = 3, 0.5
    f = true_quadratic(rng, d)
    kf = KF(RAW, drift=0.0, kl_noise=0.0, noise_var=s2, prior_var=2.0)
    mean, cov = random_distribution(rng, d)
    first = Whitening.from_distribution(mean, cov)
    Xs, ys = [], []
    for i in range(6):
        if moving and i > 0:
            mean, cov = random_distribution(rng, d)
        X, y, _ = feed(kf, rng, lambda X: f(X) + rng.standard_normal(len(X)), mean, cov, 4)
        Xs.append(X)
        ys.append(y)
    X, y = np.vstack(Xs), np.concatenate(ys)
    H = quadratic_features(first.transform(X))
    m0, P0 = FullMap(d).prior_mean(), kf.prior_var * np.eye(len(H.T))
    P0i = np.linalg.inv(P0)
    P = np.linalg.inv(P0i + H.T @ H / s2)
    m = P @ (H.T @ y / s2 + P0i @ m0)
    last = Whitening.from_distribution(mean, cov)
    # z1 = A z_last + b
    T = affine_feature_map(first.W @ last.W_inv, first.W @ (last.mu - first.mu))
    np.testing.assert_allclose(kf.state.m, T @ m, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(kf.state.P, T @ P @ T.T, rtol=1e-6, atol=1e-9)


def test_each_sample_enters_once():
    """Samples a fit has used (``counts > 0``) are not processed again."""
    rng = np.random.default_rng(1)
    d = 2
    f = true_quadratic(rng, d)
    mean, cov = np.zeros(d), np.eye(d)
    kf = KF(RAW, drift=0.0)
    X = rng.standard_normal((5, d))
    pool = SamplePool(d, 10)
    pool.add(X, f(X))
    kf.fit(pool, mean, cov)
    m1, P1 = kf.state.m.copy(), kf.state.P.copy()
    pool.mark_used()
    kf.fit(pool, mean, cov)  # same distribution, nothing new: the belief is unchanged
    np.testing.assert_allclose(kf.state.m, m1, atol=1e-12)
    np.testing.assert_allclose(kf.state.P, P1, atol=1e-12)


def test_prediction_step_keeps_an_exact_model_exact():
    """On an exactly quadratic objective the transition loses nothing when q moves.

    The filter first learns ``f`` (noise-free rewards, tiny noise variance); then the
    search distribution moves and shrinks, and the prediction step alone (no new
    samples) must give the same function ``f`` in the new coordinates; new samples from
    the new distribution keep it exact.  KL process noise widens ``P`` by
    ``kl_noise * KL`` on the diagonal and leaves the mean alone.
    """
    rng = np.random.default_rng(2)
    d = 3
    f = true_quadratic(rng, d)
    kf = KF(STANDARDIZE, drift=0.0, kl_noise=0.1, noise_var=1e-10, prior_var=1.0)
    mean, cov = random_distribution(rng, d)
    X, y, model = feed(kf, rng, f, mean, cov, 40)
    Xt = rng.standard_normal((20, d))
    np.testing.assert_allclose(model(Xt), f(Xt), rtol=1e-6, atol=1e-6)
    old_wh = kf.state.wh
    mean2 = mean + rng.standard_normal(d)
    cov2 = 0.1 * random_distribution(rng, d)[1]
    wh2 = Whitening.from_distribution(mean2, cov2)
    T_noise_free = KalmanState()
    T_noise_free.start(FullMap(d), 1.0)
    T_noise_free.m, T_noise_free.P = kf.state.m.copy(), kf.state.P.copy()
    T_noise_free.wh, T_noise_free.norm = kf.state.wh, kf.state.norm
    T_noise_free.carry_to(wh2, kf.state.norm)
    pool = SamplePool(d, 40)
    pool.add(X, y)
    pool.mark_used()  # the old samples: already in the filter
    model = kf.fit(pool, mean2, cov2)
    np.testing.assert_allclose(model.R, f.R, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(model.r, f.r, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(model(Xt), f(Xt), rtol=1e-6, atol=1e-6)
    kl = whitened_step_kl(old_wh, wh2)
    assert kf.last_step_kl == pytest.approx(kl) and kl > 0.1
    # P^- = T P T^T + 0.1 KL I (same normaliser here: the pool's rewards did not change)
    np.testing.assert_allclose(
        kf.state.P, T_noise_free.P + 0.1 * kl * np.eye(len(kf.state.m)), rtol=1e-9, atol=1e-12
    )
    _, _, model = feed(kf, rng, f, mean2, cov2, 10)
    np.testing.assert_allclose(
        model(mean2 + Xt @ np.linalg.cholesky(cov2).T),
        f(mean2 + Xt @ np.linalg.cholesky(cov2).T),
        rtol=1e-5,
        atol=1e-5,
    )


def test_step_kl_matches_the_gaussian_kl():
    from more.gaussian import gaussian_kl

    rng = np.random.default_rng(3)
    m0, c0 = random_distribution(rng, 4)
    m1, c1 = random_distribution(rng, 4)
    kl = whitened_step_kl(Whitening.from_distribution(m0, c0), Whitening.from_distribution(m1, c1))
    assert kl == pytest.approx(gaussian_kl(m1, c1, m0, c0), rel=1e-9)


def test_more_kf_solves_a_sphere():
    opt = make_optimizer("more-kf", dim=4, mean=np.full(4, 2.0), sigma=1.0, seed=0)
    for _ in range(300):
        X = opt.ask()
        opt.tell(X, -np.sum(X**2, axis=1))
    assert np.sum(opt.mean**2) < 1e-6
    assert opt.pool_size == opt.samples  # pool-free: the pool is the batch
