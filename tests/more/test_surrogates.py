"""Each surrogate recovers a noise-free quadratic; RLS equals the batch solution."""

import numpy as np
import pytest

from more import BLR, LS, RLS, SamplePool
from more.estimators.auto import RLSAuto
from more.estimators.kf import KF
from more.features import Quadratic, n_features, quadratic_features
from more.kalman import KalmanState
from more.maps.full import FullMap
from more.preprocessing import Preprocessing
from more.rewards import RewardNormalizer
from more.whitening import Whitening

STANDARDIZE = Preprocessing(reward_transform="standardize")  # exact for any reward scale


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
    ls = LS(Preprocessing(whiten=whiten, reward_transform="standardize"), ridge=0.0)
    assert_same_model(ls.fit(pool, mean, cov), true, rng, d)


def test_rls_recovers_quadratic():
    d = 4
    true, pool, mean, cov, rng = concave_problem(1, d, 3 * n_features(d))
    rls = RLS(STANDARDIZE, drift=0.0, noise_var=1e-12, prior_var=1.0)
    assert_same_model(rls.fit(pool, mean, cov), true, rng, d)


def test_blr_full_dimensional_recovers_quadratic():
    d = 3
    true, pool, mean, cov, rng = concave_problem(2, d, 3 * n_features(d))
    blr = BLR(STANDARDIZE, projection_dim=d, n_projections=5, prior_var=1e12,
              noise_var=1e-6, seed=0)
    assert_same_model(blr.fit(pool, mean, cov), true, rng, d)
    assert np.isclose(blr.last_weights.sum(), 1.0)


def test_blr_low_dimensional_is_finite_and_weighted():
    d = 6
    true, pool, mean, cov, rng = concave_problem(3, d, 80)
    blr = BLR(STANDARDIZE, projection_dim=2, n_projections=10, seed=1)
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
        rls = RLS(Preprocessing(whiten=False, normalize=False), drift=0.0, noise_var=1.0,
                  prior_var=prior_var)
        rls.state.start(FullMap(d), rls.prior_var)
        m0 = rls.state.m.copy()
        rls.state.update(H, y, 0.0, rls.noise_var)
        A = np.eye(D) / prior_var + H.T @ H
        batch = np.linalg.solve(A, H.T @ y + m0 / prior_var)  # eq. 2.6, sigma^2 = 1
        np.testing.assert_allclose(rls.state.m, batch, rtol=1e-7, atol=1e-8)
        np.testing.assert_allclose(rls.state.P, np.linalg.inv(A), rtol=1e-6, atol=1e-9)
    ols = np.linalg.lstsq(H, y, rcond=None)[0]
    np.testing.assert_allclose(rls.state.m, ols, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("kappa", [0.0, 0.3, 1.0])
def test_rls_prior_curvature_is_the_prior_mean_of_the_batch_posterior(kappa):
    """``prior_curvature`` kappa: the filter starts from ``R0 = -kappa I`` (kappa = 0 the
    flat prior) and, without drift, ends at the batch posterior of that prior (eq. 2.6)."""
    rng = np.random.default_rng(7)
    d, n = 3, 40
    H = quadratic_features(rng.standard_normal((n, d)))
    y = rng.standard_normal(n)
    rls = RLS(Preprocessing(whiten=False, normalize=False), drift=0.0, noise_var=1.0,
              prior_var=2.0, prior_curvature=kappa)
    rls.state.start(FullMap(d), rls.prior_var, rls.prior_curvature)
    R0 = FullMap(d).to_quadratic(rls.state.m).R
    np.testing.assert_array_equal(R0, -kappa * np.eye(d))
    m0 = rls.state.m.copy()
    rls.state.update(H, y, 0.0, rls.noise_var)
    A = np.eye(len(m0)) / 2.0 + H.T @ H
    np.testing.assert_allclose(rls.state.m, np.linalg.solve(A, H.T @ y + m0 / 2.0),
                               rtol=1e-7, atol=1e-8)


def test_a_negative_prior_curvature_is_refused_by_name():
    for cls in (RLS, KF, RLSAuto):
        with pytest.raises(ValueError, match="prior_curvature"):
            cls(prior_curvature=-0.1)


def test_rls_carry_over_is_exact_change_of_coordinates():
    """Re-expressing the state for a new distribution leaves the predictions unchanged."""
    d = 3
    true, pool, mean, cov, rng = concave_problem(5, d, 12)
    rls = RLS(STANDARDIZE, drift=0.0, noise_var=0.5)
    rls.fit(pool, mean, cov)
    X = rng.standard_normal((10, d))
    st = rls.state
    before = st.norm.inverse(quadratic_features(st.wh.transform(X)) @ st.m)
    wh = Whitening.from_distribution(mean + 1.0, 0.3 * cov)
    norm = RewardNormalizer(5.0, 7.0)
    st.carry_to(wh, norm)
    after = norm.inverse(quadratic_features(wh.transform(X)) @ st.m)
    np.testing.assert_allclose(after, before, rtol=1e-9, atol=1e-9)


def test_rls_fit_equals_the_filter_run_by_hand():
    """RLS.fit: the whole pool through the Kalman state, from the prior, then carried over."""
    d = 2
    true, pool, mean, cov, rng = concave_problem(6, d, 20)
    rls = RLS(drift=1e-3, noise_var=0.7, prior_var=2.0)
    rls.fit(pool, mean, cov)
    Z, y, wh, norm = rls.preprocessing.apply(pool, mean, cov)
    ref = KalmanState()
    ref.start(FullMap(d), 2.0)
    ref.update(quadratic_features(Z), y, 1e-3, 0.7)
    np.testing.assert_array_equal(rls.state.m, ref.m)
    np.testing.assert_array_equal(rls.state.P, ref.P)
    mean2 = mean + 0.1
    rls.fit(pool, mean2, cov)  # second fit: carried over, then the pool again
    ref.wh, ref.norm = wh, norm
    Z2, y2, wh2, norm2 = rls.preprocessing.apply(pool, mean2, cov)
    ref.carry_to(wh2, norm2)
    ref.update(quadratic_features(Z2), y2, 1e-3, 0.7)
    np.testing.assert_array_equal(rls.state.m, ref.m)
    rls.reset()
    assert rls.state.empty


@pytest.mark.parametrize("drift", [0.0, 1e-3])
def test_the_deferred_kalman_update_is_the_sequential_one(drift):
    """From d = 27 (LARGE_BELIEF_DIM) the full map's belief takes the rows with the
    downdates deferred (P_n = P_0 + n q I - U^T U); it is Algorithm 1 row by row to rounding,
    on a belief a carry left (not the prior's identity) and 30 rows of a d = 27 pool."""
    from more.maps.full import LARGE_BELIEF_DIM

    d = LARGE_BELIEF_DIM
    rng = np.random.default_rng(7)
    D = n_features(d)
    G = rng.standard_normal((D, D))
    H = quadratic_features(rng.standard_normal((30, d)))
    y = rng.standard_normal(30)
    states = []
    for _ in range(2):
        state = KalmanState()
        state.start(FullMap(d), 1.0)
        state.P = G @ G.T / D + 0.1 * np.eye(D)
        state.m = rng.standard_normal(D) if not states else states[0][1].copy()
        states.append((state, state.m.copy()))
    (deferred, m0), (sequential, _) = states
    deferred.update(H, y, drift, 0.7)
    sequential._update_sequential(H, y, drift, 0.7)
    assert not np.array_equal(deferred.P, sequential.P)  # another rounding, another path
    scale = np.abs(sequential.P).max()
    np.testing.assert_allclose(deferred.P, sequential.P, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(deferred.m, sequential.m, rtol=0,
                               atol=1e-10 * np.abs(sequential.m - m0).max())
    assert np.array_equal(deferred.P, deferred.P.T)
