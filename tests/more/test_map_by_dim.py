"""more-rls's model by the dimension (issue 37, :mod:`more.maps.by_dim`): the thesis's full
quadratic up to d = 50, more-rls-lowrank's model above, as the same optimiser bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from more import make_optimizer
from more.features import n_features
from more.maps.by_dim import FULL_MAX_DIM, FullOrLowRank


def _map_of(name: str, dim: int):
    opt = make_optimizer(name, dim=dim, sigma=0.5, seed=0)
    surrogate = opt.search.surrogate
    return surrogate.maps.at(dim)


def test_the_full_quadratic_up_to_d_50_and_the_low_rank_one_above():
    assert FULL_MAX_DIM == 50
    assert _map_of("more-rls", 50).n_features == n_features(50) == 1 + 50 + 50 * 51 // 2
    # diagonal plus rank 15: 1 + 2d + 15 * 16 / 2 coefficients
    assert _map_of("more-rls", 51).n_features == 1 + 2 * 51 + 120
    assert _map_of("more-rls", 100).n_features == 1 + 200 + 120 == 321


def test_the_rank_is_an_option_and_is_checked():
    assert _map_of("more-rls", 60).n_features == 1 + 120 + 120
    opt = make_optimizer("more-rls", dim=60, sigma=0.5, seed=0, rank=5)
    assert opt.search.surrogate.maps.at(60).n_features == 1 + 120 + 15
    with pytest.raises(ValueError, match="rank"):
        FullOrLowRank(rank=-1)


def _trace(name: str, dim: int, iterations: int) -> list[np.ndarray]:
    """Every batch asked and every mean after a tell, on a rotated ellipsoid (maximised)."""
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.standard_normal((dim, dim)))
    scales = np.logspace(0, 2, dim)

    def f(X):
        Y = (X - 0.3) @ Q
        return -np.sum(scales * Y * Y, axis=1)

    opt = make_optimizer(name, dim=dim, sigma=0.5, seed=3)
    out = []
    for _ in range(iterations):
        X = opt.ask()
        opt.tell(X, f(X))
        out += [X, opt.mean.copy()]
    return out


@pytest.mark.slow
def test_above_d_50_more_rls_is_more_rls_lowrank_bit_for_bit():
    # 12 iterations of 30 samples: RLS updates from its prior from the first batch on, so
    # the low-rank basis, its carry-over between fits and the dual all act 12 times
    a, b = _trace("more-rls", 60, 12), _trace("more-rls-lowrank", 60, 12)
    assert len(a) == len(b) == 24
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)
    assert not np.array_equal(a[1], a[-1])  # the mean moved


@pytest.mark.slow
def test_a_hole_20x5_run_of_more_rls_is_more_rls_lowranks_run():
    """What lets the archive's more-rls rows at d = 100 be more-rls-lowrank's, relabelled
    (``scripts/alias_archive_rows.py``): a run of the protocol's kind (instance 11, seed 0)
    records the same iterations, episodes, returns and hits under either name."""
    from suite.runner.execute import execute_run
    from suite.runner.spec import RunSpec

    def run(name: str):
        result = execute_run(RunSpec("hole-20x5", name, seed=0, budget=400, instance=11))
        assert result.summary.status == "finished", result.summary.error
        return result

    a, b = run("more-rls"), run("more-rls-lowrank")
    assert len(a.records) == len(b.records) >= 5
    for x, y in zip(a.records, b.records, strict=True):
        assert (x.episodes, x.best_return, x.mean_return, x.mean_norm, x.sigma) == (
            y.episodes, y.best_return, y.mean_return, y.mean_norm, y.sigma)
    assert (a.summary.best_return, a.summary.hits) == (b.summary.best_return, b.summary.hits)
