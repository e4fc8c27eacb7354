"""Each surrogate recovers a noise-free quadratic; RLS equals the batch solution."""

import numpy as np
import pytest

from more import BLR, LS, RLS, SamplePool
from more.features import Quadratic, n_features, quadratic_features
from more.ls import loo_residuals
from more.surrogate import locality_weights


def concave_problem(seed, d, n):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((d, d))
    true = Quadratic(-(A @ A.T) - 0.5 * np.eye(d), rng.standard_normal(d), 3.0)
    mean = rng.standard_normal(d)
    B = rng.standard_normal((d, d))
    cov = 0.3 * (B @ B.T) + 0.2 * np.eye(d)
    X = rng.multivariate_normal(mean, cov, size=n)
    pool = SamplePool(d, n)
    pool.add(X, true(X))
    return true, pool, mean, cov, rng


def assert_same_model(model, true, rng, d):
    X = rng.standard_normal((20, d))
    np.testing.assert_allclose(model.R, true.R, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(model.r, true.r, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(model(X), true(X), rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("whiten", [True, False])
def test_ls_recovers_quadratic(whiten):
    d = 4
    true, pool, mean, cov, rng = concave_problem(0, d, 3 * n_features(d))
    assert_same_model(LS(ridge=0.0, whiten=whiten).fit(pool, mean, cov), true, rng, d)


def test_rls_recovers_quadratic():
    d = 4
    true, pool, mean, cov, rng = concave_problem(1, d, 3 * n_features(d))
    rls = RLS(drift=0.0, noise_var=1e-12, prior_var=1.0)
    assert_same_model(rls.fit(pool, mean, cov), true, rng, d)


def test_blr_full_dimensional_recovers_quadratic():
    d = 3
    true, pool, mean, cov, rng = concave_problem(2, d, 3 * n_features(d))
    blr = BLR(projection_dim=d, n_projections=5, prior_precision=1e-12, noise_var=1e-6, seed=0)
    assert_same_model(blr.fit(pool, mean, cov), true, rng, d)
    assert np.isclose(blr.last_weights.sum(), 1.0)


def test_blr_low_dimensional_is_finite_and_weighted():
    d = 6
    true, pool, mean, cov, rng = concave_problem(3, d, 80)
    blr = BLR(projection_dim=2, n_projections=10, seed=1)
    model = blr.fit(pool, mean, cov)
    assert all(np.all(np.isfinite(a)) for a in model)
    assert blr.last_weights.shape == (10,) and np.all(blr.last_weights >= 0)


def test_rls_without_drift_equals_batch_least_squares():
    """Algorithm 1 with Q = 0 is the batch posterior (eq. 2.6); broad prior -> OLS."""
    rng = np.random.default_rng(4)
    d, n = 3, 60
    D = n_features(d)
    X = rng.standard_normal((n, d))
    y = rng.standard_normal(n)  # noisy data, not a quadratic
    H = quadratic_features(X)
    for prior_var in (0.5, 1e6):
        rls = RLS(drift=0.0, noise_var=1.0, prior_var=prior_var, whiten=False, normalize=False)
        rls.m, rls.P = rls.prior(d)
        m0 = rls.m.copy()
        rls.update(H, y, np.zeros(n))
        A = np.eye(D) / prior_var + H.T @ H
        batch = np.linalg.solve(A, H.T @ y + m0 / prior_var)  # eq. 2.6, sigma^2 = 1
        np.testing.assert_allclose(rls.m, batch, rtol=1e-7, atol=1e-8)
        np.testing.assert_allclose(rls.P, np.linalg.inv(A), rtol=1e-6, atol=1e-9)
    ols = np.linalg.lstsq(H, y, rcond=None)[0]
    np.testing.assert_allclose(rls.m, ols, rtol=1e-4, atol=1e-5)


def test_rls_carry_over_is_exact_change_of_coordinates():
    """Re-expressing the state for a new distribution leaves the predictions unchanged."""
    d = 3
    true, pool, mean, cov, rng = concave_problem(5, d, 12)
    rls = RLS(drift=0.0, noise_var=0.5)
    rls.fit(pool, mean, cov)
    X = rng.standard_normal((10, d))
    before = rls._norm.inverse(quadratic_features(rls._wh.transform(X)) @ rls.m)
    from more.preprocessing import RewardNormalizer, Whitening

    wh = Whitening.from_distribution(mean + 1.0, 0.3 * cov)
    norm = RewardNormalizer(5.0, 7.0)
    rls._carry_over(wh, norm)
    after = norm.inverse(quadratic_features(wh.transform(X)) @ rls.m)
    np.testing.assert_allclose(after, before, rtol=1e-9, atol=1e-9)


def test_rls_uses_more_noise_for_older_samples():
    d = 2
    true, pool, mean, cov, rng = concave_problem(6, d, 20)
    pool.mark_used()
    pool.mark_used()
    plain = RLS(drift=1e-3, age_weight=0.0)
    aged = RLS(drift=1e-3, age_weight=5.0)
    plain.fit(pool, mean, cov)
    aged.fit(pool, mean, cov)
    assert np.trace(aged.P) > np.trace(plain.P)


def random_pool(seed, d, n):
    """Standard normal samples with standard normal rewards (noise, not a quadratic)."""
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, d))
    pool = SamplePool(d, n)
    pool.add(X, rng.standard_normal(n))
    return X, pool


def test_locality_weights_by_hand():
    d, h = 4, 0.5
    Z = np.zeros((3, d))
    Z[1, 0] = h * np.sqrt(d)  # |z|^2 = h^2 d: weight exp(-1/2)
    Z[2] = 1.0  # |z|^2 = d: weight exp(-1 / (2 h^2)) = exp(-2)
    np.testing.assert_allclose(locality_weights(Z, h), [1.0, np.exp(-0.5), np.exp(-2.0)])
    assert locality_weights(Z, None) is None


def test_ls_with_locality_is_weighted_least_squares():
    """Noisy data (not a quadratic): the fit is argmin sum w (h beta - y)^2, solved by hand."""
    d = 3
    X, pool = random_pool(6, d, 40)
    ls = LS(ridge=0.0, whiten=False, normalize=False, locality=0.7)
    model = ls.fit(pool, np.zeros(d), np.eye(d))
    H, sw = quadratic_features(X), np.sqrt(locality_weights(X, 0.7))
    beta = np.linalg.lstsq(H * sw[:, None], pool.y * sw, rcond=None)[0]
    np.testing.assert_allclose(model(X), H @ beta, rtol=1e-8, atol=1e-8)
    plain = LS(ridge=0.0, whiten=False, normalize=False).fit(pool, np.zeros(d), np.eye(d))
    assert not np.allclose(model(X), plain(X))


def test_rls_with_locality_is_the_weighted_batch_posterior():
    """Noise sigma^2 / w per sample, no drift: eq. 2.6 with the weights in its data term."""
    d = 3
    X, pool = random_pool(7, d, 30)
    rls = RLS(drift=0.0, noise_var=0.5, prior_var=2.0, whiten=False, normalize=False,
              locality=0.8)
    m0, _ = rls.prior(d)
    rls.fit(pool, np.zeros(d), np.eye(d))
    H, w = quadratic_features(X), locality_weights(X, 0.8)
    A = np.eye(n_features(d)) / 2.0 + (H * w[:, None]).T @ H / 0.5
    batch = np.linalg.solve(A, m0 / 2.0 + H.T @ (w * pool.y) / 0.5)
    np.testing.assert_allclose(rls.m, batch, rtol=1e-7, atol=1e-8)


@pytest.mark.parametrize("cls", [LS, RLS])
def test_bad_locality(cls):
    with pytest.raises(ValueError, match=r"locality: expected a positive finite number, got 0"):
        cls(locality=0)


def test_loo_residuals_equal_refits_without_each_sample():
    d = 2
    X, pool = random_pool(8, d, 25)
    H, y = quadratic_features(X), pool.y
    w, ridge = locality_weights(X, 0.6), 1e-3
    e = loo_residuals(H, y, w, ridge)
    penalty = ridge * np.r_[0.0, np.ones(H.shape[1] - 1)]
    for i in (0, 7, 24):
        keep = np.arange(len(y)) != i
        Hk, wk = H[keep], w[keep]
        beta = np.linalg.solve((Hk * wk[:, None]).T @ Hk + np.diag(penalty), Hk.T @ (wk * y[keep]))
        assert e[i] == pytest.approx(y[i] - H[i] @ beta, rel=1e-8, abs=1e-10)


def test_loo_locality_keeps_every_sample_for_a_noisy_quadratic():
    """Quadratic everywhere plus noise: a local fit only loses samples, the global one wins."""
    d = 3
    true, pool, mean, cov, rng = concave_problem(9, d, 3 * n_features(d))
    noisy = SamplePool(d, len(pool))
    noisy.add(pool.X, pool.y + 0.1 * rng.standard_normal(len(pool)))
    ls = LS(ridge=0.0, locality="loo")
    ls.fit(noisy, mean, cov)
    assert ls.chosen_locality is None


def test_loo_locality_fits_locally_where_the_objective_is_quadratic_only_near_the_mean():
    """f = -|x|^4 - |x|^2 / 10 around 0: the quartic dominates away from the mean."""
    d = 2
    rng = np.random.default_rng(10)
    X = rng.standard_normal((60, d))
    r2 = np.sum(X**2, axis=1)
    pool = SamplePool(d, 60)
    pool.add(X, -(r2**2) - 0.1 * r2)
    ls = LS(ridge=0.0, locality="loo")
    ls.fit(pool, np.zeros(d), np.eye(d))
    assert ls.chosen_locality is not None


def test_bad_locality_string():
    with pytest.raises(ValueError, match=r'locality: expected a positive number, "loo" or None'):
        LS(locality="cv")
