"""Feature map, affine re-expression, whitening and reward normalisation."""

import numpy as np
import pytest

from more.features import (
    Quadratic,
    affine_feature_map,
    apply_affine_feature_map,
    beta_to_quadratic,
    n_features,
    quadratic_features,
    quadratic_to_beta,
)
from more.maps.full import LARGE_BELIEF_DIM, FullMap
from more.pool import SamplePool
from more.preprocessing import Preprocessing
from more.rewards import RewardNormalizer, soft_clip, soft_clip_inverse
from more.transform_rules import AUTO_MEMORY, AUTO_SWITCH, AutoRule
from more.whitening import Whitening


def random_quadratic(rng, d):
    A = rng.standard_normal((d, d))
    return Quadratic(0.5 * (A + A.T), rng.standard_normal(d), float(rng.standard_normal()))


def random_cov(rng, d):
    A = rng.standard_normal((d, d))
    return A @ A.T + 0.1 * np.eye(d)


@pytest.mark.parametrize("d", [1, 2, 5])
def test_features_evaluate_the_quadratic(d):
    rng = np.random.default_rng(d)
    model = random_quadratic(rng, d)
    X = rng.standard_normal((7, d))
    H = quadratic_features(X)
    assert H.shape == (7, n_features(d)) == (7, 1 + d + d * (d + 1) // 2)
    np.testing.assert_allclose(H @ quadratic_to_beta(model), model(X), rtol=1e-12, atol=1e-12)
    back = beta_to_quadratic(quadratic_to_beta(model), d)
    np.testing.assert_allclose(back.R, model.R, atol=1e-14)


def test_affine_feature_map_is_exact():
    rng = np.random.default_rng(0)
    d = 4
    A, b = rng.standard_normal((d, d)), rng.standard_normal(d)
    beta = rng.standard_normal(n_features(d))
    Z = rng.standard_normal((9, d))
    M = affine_feature_map(A, b)
    np.testing.assert_allclose(
        quadratic_features(Z @ A.T + b) @ beta, quadratic_features(Z) @ (M @ beta), rtol=1e-10
    )


@pytest.mark.parametrize("d", [1, 2, 7, 30])
def test_the_substitution_is_the_dense_feature_map(d):
    """apply_affine_feature_map(A, b, X) == affine_feature_map(A, b) @ X: by the function
    values (phi(A z + b) . beta == phi(z) . beta') and against the dense matrix."""
    rng = np.random.default_rng(d)
    A, b = rng.standard_normal((d, d)), rng.standard_normal(d)
    X = rng.standard_normal((n_features(d), 5))
    mapped = apply_affine_feature_map(A, b, X)
    Z = rng.standard_normal((9, d))
    np.testing.assert_allclose(
        quadratic_features(Z) @ mapped, quadratic_features(Z @ A.T + b) @ X, rtol=1e-10
    )
    np.testing.assert_allclose(mapped, affine_feature_map(A, b) @ X, rtol=1e-12, atol=1e-12)


def test_the_substitution_in_chunks_of_columns_is_the_same(monkeypatch):
    """With temporaries for two columns at a time (the chunks of a d = 100 belief, made
    small), the columns map as in one chunk, and the last, narrower chunk too."""
    import more.features as features

    rng = np.random.default_rng(3)
    d = 6
    A, b = rng.standard_normal((d, d)), rng.standard_normal(d)
    X = rng.standard_normal((n_features(d), 7))
    whole = apply_affine_feature_map(A, b, X)
    monkeypatch.setattr(features, "CHUNK_BYTES", 2 * 8 * d * d)
    work: dict[str, np.ndarray] = {}
    chunked = apply_affine_feature_map(A, b, X, work=work)
    assert work["Q"].size == 2 * d * d
    np.testing.assert_allclose(chunked, whole, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(chunked, affine_feature_map(A, b) @ X, rtol=1e-12, atol=1e-12)


def test_the_full_maps_carry_is_the_dense_product_at_every_d():
    """FullMap.carry below LARGE_BELIEF_DIM is the dense T P T^T bit for bit; from it on
    the substitution, equal to the dense product to rounding, and the same bits whether its
    map's kept temporaries are fresh or left by an earlier carry."""
    rng = np.random.default_rng(5)
    for d in (LARGE_BELIEF_DIM - 1, LARGE_BELIEF_DIM, 40):
        fmap = FullMap(d)
        D = fmap.n_features
        A = np.tril(rng.standard_normal((d, d))) / np.sqrt(d) + np.eye(d)
        b, m = rng.standard_normal(d), rng.standard_normal(D)
        G = rng.standard_normal((D, D))
        P = G @ G.T / D
        m2, P2, added = fmap.carry(fmap, m.copy(), P, A, b, 0.8, 0.3)
        T = 0.8 * affine_feature_map(A, b)
        dense_P = T @ P @ T.T
        dense_P = 0.5 * (dense_P + dense_P.T)
        dense_m = T @ m
        dense_m[0] += 0.3
        assert added is None
        if d < LARGE_BELIEF_DIM:
            assert np.array_equal(P2, dense_P) and np.array_equal(m2, dense_m)
        else:
            np.testing.assert_allclose(P2, dense_P, rtol=0, atol=1e-12 * np.abs(dense_P).max())
            np.testing.assert_allclose(m2, dense_m, rtol=0, atol=1e-12 * np.abs(dense_m).max())
            assert np.array_equal(P2, P2.T)
            fmap.carry(fmap, m.copy(), dense_P, A.T, b, 1.1, 0.0)  # other values in the buffers
            m3, P3, _ = fmap.carry(fmap, m.copy(), P, A, b, 0.8, 0.3)
            m4, P4, _ = FullMap(d).carry(fmap, m.copy(), P, A, b, 0.8, 0.3)
            assert np.array_equal(P3, P2) and np.array_equal(P4, P2) and np.array_equal(m3, m2)


def test_whitening_round_trips_and_whitens():
    rng = np.random.default_rng(1)
    d = 5
    mu, cov = rng.standard_normal(d), random_cov(rng, d)
    wh = Whitening.from_distribution(mu, cov)
    assert wh.method == "cholesky"
    X = rng.standard_normal((6, d))
    np.testing.assert_allclose(wh.inverse(wh.transform(X)), X, atol=1e-12)
    np.testing.assert_allclose(wh.W @ cov @ wh.W.T, np.eye(d), atol=1e-10)
    np.testing.assert_allclose(wh.W.T @ wh.W, np.linalg.inv(cov), rtol=1e-8, atol=1e-10)
    model = random_quadratic(rng, d)
    np.testing.assert_allclose(wh.model_to_original(wh.model_to_whitened(model))(X), model(X))
    np.testing.assert_allclose(wh.model_to_whitened(model)(wh.transform(X)), model(X))


def test_whitening_falls_back_to_standardisation():
    cov = np.array([[4.0, 0.0], [0.0, -1.0]])  # not positive definite
    wh = Whitening.from_distribution(np.zeros(2), cov)
    assert wh.method == "standardise"
    X = np.array([[1.0, 2.0], [3.0, -1.0]])
    np.testing.assert_allclose(wh.inverse(wh.transform(X)), X)


def test_reward_normalisation_round_trips():
    rng = np.random.default_rng(2)
    y = 100 + 30 * rng.standard_normal(50)
    norm = RewardNormalizer.fit(y, "standardize")
    yn = norm.transform(y)
    assert abs(yn.mean()) < 1e-12 and abs(yn.std() - 1) < 1e-12
    np.testing.assert_allclose(norm.inverse(yn), y)
    model = random_quadratic(rng, 3)
    X = rng.standard_normal((4, 3))
    np.testing.assert_allclose(norm.model_to_original(model)(X), norm.inverse(model(X)))
    assert RewardNormalizer.fit(np.ones(5), "standardize").scale == 1.0


@pytest.mark.parametrize("method", ["standardize", "robust", "rank"])
def test_reward_transforms_are_monotone_invertible_and_standardised(method):
    rng = np.random.default_rng(3)
    # a smooth bulk plus collision-like penalties far below it, and a tie
    y = np.r_[-rng.exponential(3.0, 40) - 1.0, -1e4, -2e4, -7e5, -2.0, -2.0]
    norm = RewardNormalizer.fit(y, method)
    yn = norm.transform(y)
    assert abs(yn.mean()) < 1e-9 and abs(yn.std() - 1.0) < 1e-9
    order = np.argsort(y, kind="stable")
    assert np.all(np.diff(yn[order]) >= 0)  # monotone (ties map to one value)
    assert np.all(np.diff(yn[order])[np.diff(y[order]) > 0] > 0)  # strictly on distinct y
    np.testing.assert_allclose(norm.inverse(yn), y, rtol=1e-9)
    grid = np.linspace(-1e6, 10.0, 2001)  # also between and beyond the pool's rewards
    g = norm.transform(grid)
    assert np.all(np.diff(g) > 0)
    np.testing.assert_allclose(norm.inverse(g), grid, rtol=1e-8, atol=1e-6)


def test_robust_transform_compresses_only_the_bad_tail():
    rng = np.random.default_rng(4)
    bulk = rng.standard_normal(60)
    y = np.r_[bulk, -1e4]
    norm = RewardNormalizer.fit(y, "robust", clip=3.0)
    # above median - clip * spread the warp is the identity: affine in y
    w = norm.warp(y)
    keep = y >= norm.center - 3.0 * norm.spread
    np.testing.assert_allclose(w[keep], y[keep])
    # the penalty counts like clip + log(1 + excess) robust deviations, not 1e4
    assert norm.center - w[-1] < norm.spread * (3.0 + np.log(1e4 / norm.spread) + 1)
    # plain standardisation lets the penalty squash the bulk to ~0 spread
    plain = RewardNormalizer.fit(y, "standardize")
    assert np.std(plain.transform(bulk)) < 0.02 < 0.3 < np.std(norm.transform(bulk))


def test_rank_transform_by_hand():
    # ranks 1, 2, 3.5, 3.5, 5 (a tie shares its mean rank): scores Phi^-1((r - 1/2) / 5)
    y = np.array([-7e5, -1e4, -3.0, -3.0, -1.0])
    norm = RewardNormalizer.fit(y, "rank")
    s = np.array([-1.2815515655446004, -0.5244005127080409, 0.2533471031357997,
                  0.2533471031357997, 1.2815515655446004])  # Phi^-1 of 0.1, 0.3, 0.6, 0.6, 0.9
    np.testing.assert_allclose(norm.warp(y), s, rtol=1e-12)
    np.testing.assert_allclose(norm.transform(y), (s - s.mean()) / s.std(), rtol=1e-12)
    # linear between the pool's rewards: halfway between -3 and -1 lies halfway between the scores
    assert norm.warp(np.array([-2.0]))[0] == pytest.approx((s[2] + s[4]) / 2)
    # beyond the pool, the outermost slopes: 1e6 below the worst costs 1e6 / 6.9e5 first gaps
    below = norm.warp(np.array([-1.7e6]))[0]
    assert below == pytest.approx(s[0] - 1e6 * (s[1] - s[0]) / (7e5 - 1e4))
    # only the order matters: any increasing map of the rewards gives the same transform
    np.testing.assert_allclose(RewardNormalizer.fit(np.cbrt(y) * 3 + 8, "rank").transform(
        np.cbrt(y) * 3 + 8), norm.transform(y), rtol=1e-12)
    # one distinct reward: every score 0 and the scale 1
    flat = RewardNormalizer.fit(np.full(4, -2.0), "rank")
    assert flat.scale == 1.0 and np.all(flat.transform(np.full(4, -2.0)) == 0.0)


def test_soft_clip_is_smooth_and_inverted():
    u = np.linspace(-1e3, 10.0, 10001)
    v = soft_clip(u, 2.0)
    assert np.all(np.diff(v) > 0)
    np.testing.assert_allclose(soft_clip_inverse(v, 2.0), u, rtol=1e-10, atol=1e-9)
    h = 1e-6  # slope 1 on both sides of the kink at -c
    assert abs((soft_clip(-2.0, 2.0) - soft_clip(-2.0 - h, 2.0)) / h - 1.0) < 1e-5


def test_unknown_reward_transform_is_refused():
    with pytest.raises(ValueError, match="reward_transform"):
        RewardNormalizer.fit(np.arange(5.0), "quantile")
    with pytest.raises(ValueError, match="reward_transform"):
        Preprocessing(reward_transform="log")
    with pytest.raises(ValueError, match="reward_transform"):
        RewardNormalizer.fit(np.arange(5.0), "log")  # measured and removed (issue 31)


def test_auto_transform_leaves_the_rank_scores_once_the_models_rank_the_new_batches():
    """The "auto" rule by hand: rank scores until the running Spearman correlation of the last
    model's predictions of the new batch reaches AUTO_SWITCH, then robust for good."""
    rng = np.random.default_rng(5)
    d = 3
    truth = Quadratic(-np.eye(d), np.zeros(d), 0.0)  # the model the surrogate hands back
    pre, pool = Preprocessing(), SamplePool(d, 40)
    rule = pre.rule
    assert isinstance(rule, AutoRule) and rule.name == pre.reward_transform == "auto"
    X = rng.standard_normal((8, d))
    pool.add(X, truth(X))
    assert rule.candidates(pool) == ("rank",)  # no model yet: the rank scores
    pre.done(truth, pool)  # the fit's model, kept to judge the next batch
    assert rule.candidates(pool) == ("rank",) and rule.agreement is None  # not its own batch
    pool.mark_used()
    # a batch the model ranks backwards: correlation -1, still rank
    X = rng.standard_normal((8, d))
    pool.add(X, -truth(X))
    assert rule.candidates(pool) == ("rank",) and rule.agreement == pytest.approx(-1.0)
    assert rule.candidates(pool) == ("rank",)  # the same batch is judged once
    assert rule.agreement == pytest.approx(-1.0)
    # batches ranked exactly: the running mean climbs by AUTO_MEMORY * (1 - mean)
    agreement, steps = -1.0, 0
    while agreement < AUTO_SWITCH:
        pool.mark_used()
        X = rng.standard_normal((8, d))
        pool.add(X, truth(X))
        assert pre.current_transform == "rank"
        rule.candidates(pool)
        agreement = (1 - AUTO_MEMORY) * agreement + AUTO_MEMORY
        steps += 1
        assert rule.agreement == pytest.approx(agreement)
    assert pre.current_transform == "robust" and steps == 6  # 1 - 2 (0.7)^6 = 0.76 >= 0.7
    pool.mark_used()
    X = rng.standard_normal((8, d))
    pool.add(X, -truth(X))  # settled: a bad batch no longer turns it back
    assert rule.candidates(pool) == ("robust",)
    _, y, _, norm = pre.apply(pool, np.zeros(d), np.eye(d))
    assert norm.center == pytest.approx(np.median(pool.y)) and norm.clip == 5.0  # robust
