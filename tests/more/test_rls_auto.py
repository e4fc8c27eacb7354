"""more-rls-auto (issue 22): the recursive ladder chosen by the filters' innovations. The score
against hand computations, the ladder on diagonal and coupled truths, every level equal to
its single-level surrogate, the first batch, determinism."""

import numpy as np
import pytest

from more import SamplePool, make_optimizer
from more.estimators.auto import RLSAuto, squared_innovations
from more.estimators.rls import RLS
from more.features import Quadratic
from more.maps.block import Block, Linear
from more.preprocessing import Preprocessing
from more.rewards import RewardNormalizer

STANDARDIZE = Preprocessing(reward_transform="standardize")


def test_first_batch_score_is_the_squared_innovations_under_the_prior():
    """d = 2, one batch of 3, N(0, I): ``z = x`` and the prior mean ``m0`` (R = -I); each
    level's score is ``|y - H m0|^2`` (by hand), ``y`` standardised."""
    X = np.array([[0.5, -1.0], [2.0, 0.3], [-0.7, 0.8]])
    y = np.array([1.0, -2.0, 0.5])
    pool = SamplePool(2, 10)
    pool.add(X, y)
    auto = RLSAuto(STANDARDIZE, models="linear,diagonal,full", block_size=1)
    auto.fit(pool, np.zeros(2), np.eye(2))
    yn = (y - y.mean()) / y.std()
    sq = np.sum(X**2, axis=1)  # -H m0 for the quadratic levels: z1^2 + z2^2
    want = {"linear": np.sum(yn**2), "diagonal": np.sum((yn + sq) ** 2),
            "full": np.sum((yn + sq) ** 2)}  # fmt: skip
    assert list(auto.last_scores) == ["linear", "diagonal", "full"]
    for name, value in want.items():
        assert auto.last_scores[name] == pytest.approx(value, rel=1e-12)
    assert auto.last_choice == "linear" and auto.choices == {"linear": 1}


def test_scores_forget_and_count_only_new_samples():
    """A second fit on the same pool scores nothing new (counts > 0): the score only decays
    by ``forgetting``; a new batch adds its squared innovations under the carried mean."""
    rng = np.random.default_rng(2)
    pool = SamplePool(3, 20)
    X = rng.standard_normal((5, 3))
    pool.add(X, -np.sum(X**2, axis=1))
    auto = RLSAuto(STANDARDIZE, block_size=1, forgetting=0.5)
    auto.fit(pool, np.zeros(3), np.eye(3))
    pool.mark_used()
    first = dict(auto.last_scores)
    auto.fit(pool, np.zeros(3), np.eye(3))
    for name in first:
        assert auto.last_scores[name] == pytest.approx(0.5 * first[name], rel=1e-12)
    pool.mark_used()
    level = auto.levels[0]
    m = level.state.m.copy()
    X2 = rng.standard_normal((4, 3))
    pool.add(X2, -np.sum(X2**2, axis=1))
    before = level.score
    auto.fit(pool, np.zeros(3), np.eye(3))
    norm = RewardNormalizer.fit(pool.y, "standardize")
    old = RewardNormalizer.fit(pool.y[:5], "standardize")  # W = I both times: carry by hand
    carried = (old.scale / norm.scale) * m
    carried[0] += (old.offset - norm.offset) / norm.scale
    H2 = level.map.features(X2)
    y2 = norm.transform(pool.y[5:])
    want = 0.5 * before + squared_innovations(H2, y2, carried)
    assert level.score == pytest.approx(want, rel=1e-10)


def _ladder_run(R, seed, fits, batch=8, pool_batches=5):
    """Fits of ``RLSAuto`` (d = 4, blocks of 2) on noise-free samples of ``x^T R x``
    from N(0.3, 0.5 I); the pool holds five batches and is marked used after every fit."""
    d = len(R)
    rng = np.random.default_rng(seed)
    truth = Quadratic(R, np.linspace(-1, 1, d), 2.0)
    auto = RLSAuto(STANDARDIZE, models="linear,diagonal,block,full", block_size=2)
    pool = SamplePool(d, pool_batches * batch)
    mean, cov = np.full(d, 0.3), 0.5 * np.eye(d)
    for _ in range(fits):
        X = rng.multivariate_normal(mean, cov, size=batch)
        pool.add(X, truth(X))
        auto.fit(pool, mean, cov)
        pool.mark_used()
    return auto


def test_diagonal_truth_ends_beyond_linear():
    auto = _ladder_run(-np.diag([1.0, 2.0, 0.5, 3.0]), 0, 30)
    assert auto.last_choice in ("diagonal", "block2", "full")
    assert auto.last_scores["linear"] > auto.last_scores["diagonal"]
    assert sum(auto.choices.values()) == 30


def test_coupled_truth_ends_on_full():
    A = np.random.default_rng(1).standard_normal((4, 4))
    auto = _ladder_run(-(A @ A.T) - 0.5 * np.eye(4), 1, 40)
    assert auto.last_choice == "full"
    assert auto.last_scores["full"] < min(v for k, v in auto.last_scores.items() if k != "full")


def test_every_level_equals_its_single_level_surrogate():
    """Fast path = slow path: the same pools and distributions (full covariances, a moving
    mean, a pool that drops old samples) give each level the model of its own surrogate."""
    d, rng = 4, np.random.default_rng(5)
    # the rank scores fixed: "auto" decides from the models of its own surrogate (one per single)
    rank = lambda: Preprocessing(reward_transform="rank")  # noqa: E731
    auto = RLSAuto(rank(), models="linear,diagonal,block,full", block_size=2)
    singles = {"linear": RLS(rank(), Linear()), "diagonal": RLS(rank(), Block(block_size=1)),
               "block2": RLS(rank(), Block(block_size=2)), "full": RLS(rank())}  # fmt: skip
    pool = SamplePool(d, 15)
    for k in range(6):
        mean = rng.standard_normal(d)
        B = rng.standard_normal((d, d))
        cov = 0.3 * B @ B.T + 0.2 * np.eye(d)
        X = rng.multivariate_normal(mean, cov, size=6)
        pool.add(X, -np.sum((X - 1.0) ** 2, axis=1) + X[:, 0] * X[:, 3] - 10.0 * (k == 2))
        chosen = auto.fit(pool, mean, cov)
        pool.mark_used()
        for level in auto.levels:
            want = singles[level.name].fit(pool, mean, cov)
            for got, ref in zip(level.model, want, strict=True):
                np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9)
        assert chosen is next(lv.model for lv in auto.levels if lv.name == auto.last_choice)
    assert [lv.name for lv in auto.levels] == ["linear", "diagonal", "block2", "full"]


def test_moves_from_its_first_batch():
    d = 25
    opt = make_optimizer("more-rls-auto", dim=d, mean=np.full(d, 2.0), sigma=0.5, seed=0)
    X = opt.ask()
    opt.tell(X, -np.sum(X**2, axis=1))
    assert opt.last_update_info["updated"]
    assert np.linalg.norm(opt.mean - 2.0) > 0.1
    assert sum(opt.search.surrogate.choices.values()) == 1


def test_deterministic_from_a_seed():
    def run():
        d = 10
        opt = make_optimizer("more-rls-auto", dim=d, mean=np.ones(d), sigma=0.3, seed=7)
        scale = np.logspace(0, 2, d)
        for _ in range(25):
            X = opt.ask()
            opt.tell(X, -np.sum(scale * X**2, axis=1))
        return opt.mean, opt.search.surrogate.choices, opt.best_return

    (m1, c1, b1), (m2, c2, b2) = run(), run()
    np.testing.assert_array_equal(m1, m2)
    assert c1 == c2 and b1 == b2
    assert b1 > -np.sum(np.logspace(0, 2, 10))  # improved on the start's return


def test_the_full_level_is_left_out_above_max_full_features():
    """Default cap 400: the full quadratic (D = 1 + d + d(d+1)/2) up to d = 26 (378), not at
    d = 28 (435); the block level stays (d = 100: D = 401); it is dropped where it is the
    full one."""
    assert [s.name for s in RLSAuto(block_size=2).ladder(26)] == [
        "diagonal", "block2", "full"]  # fmt: skip
    assert [s.name for s in RLSAuto(block_size=2).ladder(28)] == ["diagonal", "block2"]
    assert [s.name for s in RLSAuto().ladder(25)] == ["diagonal", "block5", "full"]
    assert [s.name for s in RLSAuto(models="full,linear").ladder(5)] == ["linear", "full"]
    assert [s.name for s in RLSAuto().ladder(100)] == ["diagonal", "block5"]
    assert [s.name for s in RLSAuto(models="full", max_full_features=10).ladder(30)] == [
        "full"]  # fmt: skip


def test_reset_forgets_beliefs_and_scores():
    pool = SamplePool(2, 10)
    pool.add(np.eye(2), np.array([1.0, 2.0]))
    auto = RLSAuto(block_size=1)
    auto.fit(pool, np.zeros(2), np.eye(2))
    auto.reset()
    assert all(lv.state.empty and lv.score == 0.0 for lv in auto.levels)
    assert sum(auto.choices.values()) == 1  # the run's counts stay


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"forgetting": 0.0}, "forgetting"),
     ({"forgetting": 1.5}, "forgetting"), ({"models": "cubic"}, "models"),
     ({"max_full_features": 0}, "max_full_features"), ({"noise_var": 0.0}, "noise_var")],
)  # fmt: skip
def test_bad_options_name_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        RLSAuto(**kwargs)
