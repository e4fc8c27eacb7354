"""The low-rank-plus-diagonal surrogates (issue 22): features, exact recovery with the basis
given, principal Hessian directions on a planted subspace, rank 0 = the diagonal model,
the recursive carry-over (exact with the subspace unchanged), validation, determinism."""

import numpy as np
import pytest

from more import SamplePool, make_optimizer
from more.estimators.ls import LS
from more.estimators.ridge import ridge_fit
from more.estimators.rls import RLS
from more.features import Quadratic
from more.maps.block import Block, BlockMap, Diagonal, block_whitening
from more.maps.lowrank import LowRank, LowRankMap, carry_map, phd_directions, rank_for
from more.preprocessing import Preprocessing
from more.rewards import RewardNormalizer

STANDARDIZE = Preprocessing(reward_transform="standardize")


def orthonormal(rng, d, k):
    return np.linalg.qr(rng.standard_normal((d, k)))[0]


def planted(rng, d, k, coupling=3.0):
    """``R = -diag(a) + U S U^T``, ``a`` in [0.5, 1.5], ``S`` symmetric of size ``coupling``."""
    U = orthonormal(rng, d, k)
    B = rng.standard_normal((k, k))
    S = coupling * 0.5 * (B + B.T)
    R = -np.diag(rng.uniform(0.5, 1.5, d)) + U @ S @ U.T
    return Quadratic(R, rng.standard_normal(d), 2.0), U


def pool_of(X, y):
    pool = SamplePool(X.shape[1], len(X))
    pool.add(X, y)
    return pool


def test_features_match_the_model_and_rank_zero_is_the_diagonal_structure():
    rng = np.random.default_rng(0)
    d, k = 7, 3
    st = LowRankMap(orthonormal(rng, d, k))
    assert st.n_features == 1 + 2 * d + k * (k + 1) // 2
    Z = rng.standard_normal((11, d))
    beta = rng.standard_normal(st.n_features)
    np.testing.assert_allclose(st.features(Z) @ beta, st.to_quadratic(beta)(Z), rtol=1e-12)
    np.testing.assert_array_equal(LowRankMap(np.zeros((d, 0))).features(Z),
                                  BlockMap(d, 1).features(Z))  # fmt: skip


def test_ridge_recovers_a_diagonal_plus_rank_k_quadratic_with_the_basis_given():
    rng = np.random.default_rng(1)
    d, k = 8, 2
    true, U = planted(rng, d, k)
    st = LowRankMap(U)
    Z = rng.standard_normal((3 * st.n_features, d))
    beta = ridge_fit(st.features(Z), true(Z), 0.0)
    model = st.to_quadratic(beta)
    np.testing.assert_allclose(model.R, true.R, atol=1e-8)
    np.testing.assert_allclose(model.r, true.r, atol=1e-8)
    assert model.r0 == pytest.approx(true.r0, abs=1e-8)


def test_principal_hessian_directions_find_a_planted_subspace():
    rng = np.random.default_rng(2)
    d, k = 20, 2
    U = orthonormal(rng, d, k)
    R = -np.diag(rng.uniform(0.5, 1.5, d)) + U @ np.diag([6.0, -4.0]) @ U.T
    true = Quadratic(R, rng.standard_normal(d), 0.0)
    Z = rng.standard_normal((20_000, d))
    V = phd_directions(Z, true(Z), np.eye(d), k)
    assert V.shape == (d, k)
    np.testing.assert_allclose(V.T @ V, np.eye(k), atol=1e-12)
    # the largest principal angle between span V and span U (the off-diagonal part of
    # U S U^T has slightly different eigenvectors: a few degrees at d = 20)
    sines = np.sqrt(np.clip(1 - np.linalg.svd(U.T @ V, compute_uv=False) ** 2, 0, None))
    assert sines.max() < 0.2, sines
    # random directions as a reference: far from the planted subspace
    W = orthonormal(rng, d, k)
    assert np.sqrt(1 - np.linalg.svd(U.T @ W, compute_uv=False).min() ** 2) > 0.5


def test_ls_lowrank_fits_a_planted_coupling_better_than_the_diagonal_model():
    rng = np.random.default_rng(3)
    d, k = 12, 2
    true, _ = planted(rng, d, k, coupling=4.0)
    mean, cov = rng.standard_normal(d), np.diag(rng.uniform(0.2, 2.0, d))
    X = rng.multivariate_normal(mean, cov, size=3000)
    pool = pool_of(X, true(X))
    Xt = rng.multivariate_normal(mean, cov, size=200)
    err = {}
    for sur in (LS(STANDARDIZE, LowRank(rank=k)), LS(STANDARDIZE, Diagonal())):
        err[sur.name] = np.sqrt(np.mean((sur.fit(pool, mean, cov)(Xt) - true(Xt)) ** 2))
    # pHd's sampling error leaves a residual (its directions ~5-8 degrees off at n = 3000)
    assert err["ls-lowrank"] < 0.25 * err["ls-diag"], err


def test_rank_zero_is_the_diagonal_surrogate():
    rng = np.random.default_rng(4)
    d = 6
    true, _ = planted(rng, d, 2)
    mean, cov = np.zeros(d), np.diag(rng.uniform(0.5, 2.0, d))
    X = rng.multivariate_normal(mean, cov, size=40)
    pool = pool_of(X, true(X) + rng.standard_normal(40))
    a = LS(None, LowRank(rank=0)).fit(pool, mean, cov)
    b = LS(None, Diagonal()).fit(pool, mean, cov)
    np.testing.assert_allclose(a.R, b.R, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(a.r, b.r, rtol=1e-10, atol=1e-12)
    rls, diag = RLS(None, LowRank(rank=0)), RLS(None, Block(block_size=1))
    for step in range(3):  # the carry-over too
        m, c = mean + 0.2 * step, cov * (1 + 0.3 * step)
        a, b = rls.fit(pool, m, c), diag.fit(pool, m, c)
        np.testing.assert_allclose(a.R, b.R, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(a.r, b.r, rtol=1e-9, atol=1e-10)
        assert a.r0 == pytest.approx(b.r0, rel=1e-9, abs=1e-9)


def test_rank_is_validated():
    assert rank_for(5, 3) == 3 and rank_for(0, 4) == 0
    for bad in (-1, 1.5, "2", True):
        with pytest.raises(ValueError, match="rank"):
            LowRank(rank=bad)
    with pytest.raises(ValueError, match="rank"):
        make_optimizer("more-rls-lowrank", dim=5, rank=-1)
    with pytest.raises(ValueError, match="rank"):
        make_optimizer("more-ls-lowrank", dim=5, rank=-2)


def _carried(seed, same_subspace):
    """A fitted RLS state carried to a new distribution; the old and new predictions."""
    rng = np.random.default_rng(seed)
    d, k = 6, 2
    true, _ = planted(rng, d, k)
    mean, cov = rng.standard_normal(d), np.diag(rng.uniform(0.5, 2.0, d))
    X = rng.multivariate_normal(mean, cov, size=30)
    sur = RLS(STANDARDIZE, LowRank(rank=k), drift=0.0, noise_var=0.5)
    sur.fit(pool_of(X, true(X)), mean, cov)
    st = sur.state
    old = st.map
    X_test = rng.standard_normal((10, d))
    before_model = st.norm.model_to_original(old.to_quadratic(st.m))
    before_model = st.wh.model_to_original(before_model)
    wh = block_whitening(mean + 1.0, np.diag(rng.uniform(0.3, 3.0, d)), 1)
    alpha = np.diag(st.wh.W @ wh.W_inv)
    U = np.linalg.qr(alpha[:, None] * old.U)[0] if same_subspace else orthonormal(rng, d, k)
    new = LowRankMap(U)
    norm = RewardNormalizer(5.0, 7.0)
    st.carry_to(wh, norm, new)
    after_model = wh.model_to_original(norm.model_to_original(new.to_quadratic(st.m)))
    return before_model, after_model, X_test, st, wh


def test_rls_carry_over_is_exact_with_the_subspace_unchanged():
    before, after, X, st, _ = _carried(5, same_subspace=True)
    np.testing.assert_allclose(after(X), before(X), rtol=1e-9, atol=1e-9)
    assert np.all(np.isfinite(st.P)) and np.all(np.linalg.eigvalsh(st.P) > -1e-12)


def test_rls_carry_over_keeps_constant_linear_and_diagonal_on_a_new_subspace():
    before, after, _, _, wh = _carried(6, same_subspace=False)
    # in the new whitened coordinates: the same value and gradient at the new mean and the
    # same diagonal curvature; the off-diagonal part projected onto the new subspace
    b, a = wh.model_to_whitened(before), wh.model_to_whitened(after)
    np.testing.assert_allclose(a.r, b.r, rtol=1e-9, atol=1e-9)
    assert a.r0 == pytest.approx(b.r0, rel=1e-9)
    np.testing.assert_allclose(np.diag(a.R), np.diag(b.R), rtol=1e-9, atol=1e-9)
    assert not np.allclose(a.R, b.R)


def test_carry_map_adds_prior_variance_only_for_new_directions():
    rng = np.random.default_rng(7)
    d, k = 6, 2
    old = LowRankMap(orthonormal(rng, d, k))
    alpha, b = rng.uniform(0.5, 2.0, d), rng.standard_normal(d)
    same = LowRankMap(np.linalg.qr(alpha[:, None] * old.U)[0])
    _, nu = carry_map(old, same, alpha, b)
    np.testing.assert_allclose(nu, 0.0, atol=1e-12)
    # a basis orthogonal to the old subspace: every coefficient new
    Q = np.linalg.qr(np.hstack([alpha[:, None] * old.U, rng.standard_normal((d, k))]))[0]
    _, nu = carry_map(old, LowRankMap(Q[:, k:]), alpha, b)
    np.testing.assert_allclose(nu, 1.0, atol=1e-12)


def test_rls_full_rank_recovers_a_full_quadratic_across_carry_overs():
    """With rank = d the subspace is everything: the carry-over is exact and RLS recovers
    any quadratic from noise-free samples, before and after a change of distribution."""
    rng = np.random.default_rng(8)
    d = 4
    B = rng.standard_normal((d, d))
    true = Quadratic(-(B @ B.T) - 0.5 * np.eye(d), rng.standard_normal(d), 1.0)
    mean, cov = rng.standard_normal(d), np.diag(rng.uniform(0.5, 2.0, d))
    X = rng.multivariate_normal(mean, cov, size=80)
    pool = pool_of(X, true(X))
    sur = RLS(STANDARDIZE, LowRank(rank=d), drift=0.0, noise_var=1e-12)
    Xt = rng.standard_normal((10, d))
    for m, c in ((mean, cov), (mean + 0.3, 0.5 * cov), (mean - 0.2, 2.0 * cov)):
        model = sur.fit(pool, m, c)
        np.testing.assert_allclose(model(Xt), true(Xt), rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("name", ["more-ls-lowrank", "more-rls-lowrank"])
def test_lowrank_variants_move_and_are_deterministic(name):
    d = 10

    def f(X):
        return -np.sum((X - 1.0) ** 2 * np.arange(1, d + 1), axis=1)

    runs = []
    for _ in range(2):
        opt = make_optimizer(name, dim=d, sigma=0.5, seed=3)
        for _ in range(40):
            X = opt.ask()
            opt.tell(X, f(X))
        runs.append(opt.mean)
    np.testing.assert_array_equal(runs[0], runs[1])
    assert f(runs[0][None])[0] > f(np.zeros((1, d)))[0] / 4, (name, runs[0])
