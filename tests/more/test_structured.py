"""Structured surrogates (issue 22): feature maps, exact recovery, the exact carry-over, the
closed-form leave-one-out error against refits, the auto ladder, determinism."""

import numpy as np
import pytest

from more import SamplePool, make_optimizer
from more.estimators.auto import LSAuto
from more.estimators.kf import KF
from more.estimators.ls import LS
from more.estimators.ridge import RidgePath, ridge_fit
from more.estimators.rls import RLS
from more.features import Quadratic, affine_feature_map, quadratic_features
from more.maps.block import Block, BlockMap, Diagonal, block_size_for, block_whitening
from more.preprocessing import Preprocessing
from more.rewards import RewardNormalizer

STANDARDIZE = Preprocessing(reward_transform="standardize")
NEW_VARIANTS = ["more-ls-block", "more-ls-auto", "more-rls-auto"]


def block_problem(seed, d, block, n, full_cov=True):
    """A concave quadratic whose ``R`` is zero outside blocks of ``block`` (1: diagonal),
    sampled from a distribution with a full (or block-diagonal) covariance."""
    rng = np.random.default_rng(seed)
    R = np.zeros((d, d))
    for s in range(0, d, block):
        A = rng.standard_normal((block, block))
        R[s : s + block, s : s + block] = -(A @ A.T) - 0.5 * np.eye(block)
    true = Quadratic(R, rng.standard_normal(d), 3.0)
    mean = rng.standard_normal(d)
    B = rng.standard_normal((d, d))
    cov = 0.3 * (B @ B.T) + 0.2 * np.eye(d)
    if not full_cov:
        cov = np.where(BlockMap(d, block).to_quadratic(np.ones(1 + d + len(
            BlockMap(d, block).I))).R != 0, cov, 0.0)  # fmt: skip
    X = rng.multivariate_normal(mean, cov, size=n)
    pool = SamplePool(d, n)
    pool.add(X, true(X))
    return true, pool, mean, cov, rng


def assert_same_model(model, true, rng, d):
    X = rng.standard_normal((20, d))
    np.testing.assert_allclose(model.R, true.R, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(model.r, true.r, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(model(X), true(X), rtol=1e-6, atol=1e-6)


def test_feature_counts_and_full_structure_is_the_full_quadratic():
    assert BlockMap(25, 1).n_features == 1 + 2 * 25
    assert BlockMap(25, 5).n_features == 1 + 25 + 5 * 15
    assert BlockMap(25, 0).n_features == 26
    Z = np.random.default_rng(0).standard_normal((7, 6))
    np.testing.assert_array_equal(BlockMap(6, 6).features(Z), quadratic_features(Z))
    st = BlockMap(6, 3)
    beta = np.random.default_rng(1).standard_normal(st.n_features)
    model = st.to_quadratic(beta)
    np.testing.assert_allclose(st.features(Z) @ beta, model(Z), rtol=1e-12)
    np.testing.assert_allclose(st.to_beta(model), beta, rtol=1e-12)


def test_block_size_is_validated_against_the_dimension():
    assert block_size_for(5, 25) == 5 and block_size_for(5, 3) == 3
    with pytest.raises(ValueError, match="block_size.*divisor of dim=7"):
        block_size_for(5, 7)
    with pytest.raises(ValueError, match="block_size"):
        make_optimizer("more-ls-block", dim=12, block_size=5)
    with pytest.raises(ValueError, match="block_size"):
        make_optimizer("more-ls-auto", dim=12, block_size=0)


def test_block_whitening_is_block_diagonal_and_whitens_each_block():
    d, b = 6, 3
    _, _, mean, cov, _ = block_problem(0, d, b, 5)
    wh = block_whitening(mean, cov, b)
    mask = BlockMap(d, b).to_quadratic(np.ones(1 + d + 12)).R != 0
    assert np.all(wh.W[~mask] == 0)
    Cz = wh.W @ cov @ wh.W.T
    np.testing.assert_allclose(Cz[mask], np.eye(d)[mask], atol=1e-12)


@pytest.mark.parametrize("maps,block", [(Diagonal(), 1), (Block(block_size=3), 3)])
@pytest.mark.parametrize("full_cov", [True, False])
def test_ls_structured_recovers_a_structured_quadratic(maps, block, full_cov):
    d = 6
    n = 3 * BlockMap(d, block).n_features
    true, pool, mean, cov, rng = block_problem(2, d, block, n, full_cov)
    sur = LS(STANDARDIZE, maps, ridge=0.0)
    assert sur.min_samples(d) == BlockMap(d, block).n_features
    assert_same_model(sur.fit(pool, mean, cov), true, rng, d)


@pytest.mark.parametrize("block", [1, 3])
def test_rls_structured_recovers_a_structured_quadratic(block):
    d = 6
    true, pool, mean, cov, rng = block_problem(3, d, block, 60)
    sur = RLS(STANDARDIZE, Block(block_size=block), drift=0.0, noise_var=1e-12)
    assert_same_model(sur.fit(pool, mean, cov), true, rng, d)
    # carried over to a new distribution and fitted again: still the same function
    assert_same_model(sur.fit(pool, mean + 0.3, 0.5 * cov), true, rng, d)


@pytest.mark.parametrize("maps,block", [(Diagonal(), 1), (Block(block_size=3), 3)])
def test_kf_on_a_block_map_recovers_a_structured_quadratic(maps, block):
    """KF is RLS with a prediction step on any map: on a block map it recovers the
    structured quadratic from each sample once, and keeps it through the prediction step."""
    d = 6
    true, pool, mean, cov, rng = block_problem(4, d, block, 60)
    kf = KF(STANDARDIZE, maps, drift=0.0, kl_noise=0.0, noise_var=1e-12)
    assert kf.name == f"kf-{maps.name}" and kf.min_samples(d) == 1
    assert_same_model(kf.fit(pool, mean, cov), true, rng, d)
    assert kf.state.P.shape == (BlockMap(d, block).n_features,) * 2
    pool.mark_used()  # the next fit takes only the new batch
    X = rng.multivariate_normal(mean + 0.3, 0.5 * cov, size=5)
    pool.add(X, true(X))
    assert_same_model(kf.fit(pool, mean + 0.3, 0.5 * cov), true, rng, d)


@pytest.mark.parametrize("block", [1, 2, 3])
def test_structured_affine_map_is_exact_for_block_diagonal_maps(block):
    d = 6
    rng = np.random.default_rng(block)
    st = BlockMap(d, block)
    A = np.zeros((d, d))
    for s in range(0, d, block):
        A[s : s + block, s : s + block] = rng.standard_normal((block, block))
    c = rng.standard_normal(d)
    beta = rng.standard_normal(st.n_features)
    Z = rng.standard_normal((9, d))
    M = st.affine_map(A, c)
    np.testing.assert_allclose(st.features(Z) @ (M @ beta), st.features(Z @ A.T + c) @ beta,
                               rtol=1e-10, atol=1e-10)  # fmt: skip
    full = BlockMap(d, d)
    np.testing.assert_allclose(full.affine_map(A, c), affine_feature_map(A, c), atol=1e-14)


def test_rls_structured_carry_over_keeps_the_predictions():
    d = 6
    true, pool, mean, cov, rng = block_problem(5, d, 3, 12)
    sur = RLS(STANDARDIZE, Block(block_size=3), drift=0.0, noise_var=0.5)
    sur.fit(pool, mean, cov)
    st, X = sur.state, rng.standard_normal((10, d))
    f = st.map.features
    before = st.norm.inverse(f(st.wh.transform(X)) @ st.m)
    wh = block_whitening(mean + 1.0, 0.3 * cov + 0.1 * np.eye(d), 3)
    norm = RewardNormalizer(5.0, 7.0)
    st.carry_to(wh, norm)
    after = norm.inverse(f(wh.transform(X)) @ st.m)
    np.testing.assert_allclose(after, before, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("n,p", [(30, 8), (12, 20), (9, 0)])
def test_leave_one_out_formula_equals_refits(n, p):
    rng = np.random.default_rng(n + p)
    H = np.hstack([np.ones((n, 1)), rng.standard_normal((n, p))])
    y = rng.standard_normal(n)
    path = RidgePath(H, y)
    for lam in (1e-3, 0.7, 20.0):
        mse, e = path.loo(lam)
        np.testing.assert_allclose(path.coefficients(lam), ridge_fit(H, y, lam), rtol=1e-8,
                                   atol=1e-10)  # fmt: skip
        refit = []
        for i in range(n):
            keep = np.arange(n) != i
            beta = ridge_fit(H[keep], y[keep], lam)
            refit.append(y[i] - H[i] @ beta)
        np.testing.assert_allclose(e, refit, rtol=1e-7, atol=1e-9)
        assert mse == pytest.approx(np.mean(np.square(refit)))


def test_auto_ladder_grows_with_the_evidence():
    """Few samples: a simple model; many noise-free samples of a full quadratic: the full one."""
    d = 4
    true, pool, mean, cov, rng = block_problem(7, d, 4, 200)  # block 4 = full at d = 4
    auto = LSAuto(STANDARDIZE, block_size=2)
    few = SamplePool(d, 200)
    few.add(pool.X[:6], pool.y[:6])
    auto.fit(few, mean, cov)
    assert auto.last_choice[0] in ("linear", "diagonal")
    model = auto.fit(pool, mean, cov)
    assert auto.last_choice[0] == "full" and auto.last_choice[1] == 1e-6
    np.testing.assert_allclose(model(pool.X[:5]), true(pool.X[:5]), rtol=1e-4, atol=1e-4)
    # a diagonal truth is found as diagonal, not overfitted by the full model
    true, pool, mean, cov, rng = block_problem(8, d, 1, 40)
    auto.fit(pool, mean, cov)
    assert auto.last_choice[0] == "diagonal"
    assert auto.choices["full"] == 1 and sum(auto.choices.values()) == 3


def test_auto_leaves_out_models_the_pool_cannot_hold():
    auto = LSAuto(block_size=5)
    names = [s.name for s in auto.ladder(50, 1000)]
    assert names == ["linear", "diagonal", "block5"]  # the full quadratic has 1,326 features
    assert [s.name for s in auto.ladder(4, 1000)] == ["linear", "diagonal", "full"]
    with pytest.raises(ValueError, match="models"):
        LSAuto(models="linear,cubic")


@pytest.mark.parametrize("name", NEW_VARIANTS)
def test_new_variants_move_and_are_deterministic(name):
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


def test_auto_moves_from_its_first_batch():
    d = 25
    opt = make_optimizer("more-ls-auto", dim=d, seed=0)
    X = opt.ask()
    opt.tell(X, -np.sum((X - 1.0) ** 2, axis=1))
    assert opt.last_update_info["updated"]
    assert np.linalg.norm(opt.mean) > 0.1
