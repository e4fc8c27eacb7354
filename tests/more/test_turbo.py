"""TuRBO-1 (more.baselines.turbo): the trust region, its success/failure rule, restarts
and its GP against scikit-learn called directly."""

import math

import numpy as np
import pytest

pytest.importorskip("sklearn")

from sklearn.gaussian_process import GaussianProcessRegressor  # noqa: E402
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel  # noqa: E402

from more import make_optimizer  # noqa: E402
from more.baselines.turbo import LENGTH_INIT, TuRBO, trust_region  # noqa: E402


def test_trust_region_derived_by_hand():
    """Length scales (1, 4) -> weights (0.4, 1.6) / 0.8 = (0.5, 2): sides 0.4 and 1.6 at
    L = 0.8, the second clipped to the cube."""
    lo, hi = trust_region(np.array([0.5, 0.5]), np.array([1.0, 4.0]), 0.8)
    np.testing.assert_allclose(lo, [0.3, 0.0])
    np.testing.assert_allclose(hi, [0.7, 1.0])


def test_length_doubles_after_three_successes_halves_after_failures_and_converges():
    """d = 2, batch 2: failure_tolerance = ceil(max(4/2, 2/2)) = 2."""
    opt = TuRBO(2, np.zeros(2), 1.0, seed=0, n_init=2, samples=2)
    assert opt.failure_tolerance == 2
    design = opt.ask()
    assert design.shape == (2, 2)
    assert np.all(np.abs(design) <= 3.0)  # the box mean +- 3 sigma
    opt.tell(design, np.array([0.0, -1.0]))
    x = np.zeros((2, 2))
    for k in range(1, 4):  # three new bests
        opt.tell(x, np.array([float(k), -5.0]))
    assert opt.length == pytest.approx(min(2 * LENGTH_INIT, 1.6))
    halvings = 0
    while opt.converged() is None:
        opt.tell(x, np.array([0.0, 0.0]))
        opt.tell(x, np.array([0.0, 0.0]))
        halvings += 1
    assert halvings == math.ceil(math.log2(1.6 / 0.5**7)) and "length_min" in opt.converged()
    nxt = opt.restarted(2.0)
    assert nxt.length == LENGTH_INIT and len(nxt._f) == 0 and nxt.rng is opt.rng


def test_gp_is_scikit_learns_and_the_batch_lies_in_the_trust_region():
    d = 3
    opt = TuRBO(d, np.zeros(d), 1.0, seed=1, n_init=6, samples=4)  # 300 candidates
    X = opt.ask()
    opt.tell(X, -np.sum((X - 0.5) ** 2, axis=1))
    batch = opt.ask()
    f = opt._f
    y = (f - np.median(f)) / f.std()
    kernel = (ConstantKernel(1.0, (0.05, 20.0)) * Matern(np.full(d, 0.5), (0.005, 2.0), nu=2.5)
              + WhiteKernel(1e-3, (5e-4, 0.2)))
    direct = GaussianProcessRegressor(kernel, alpha=1e-8, n_restarts_optimizer=0).fit(opt._U, y)
    np.testing.assert_allclose(opt._lengthscales, direct.kernel_.k1.k2.length_scale)
    lo, hi = trust_region(opt._U[np.argmin(f)], opt._lengthscales, opt.length)
    U = (batch - opt._lower) / opt._span
    assert batch.shape == (4, d) and np.all(U >= lo - 1e-12) and np.all(U <= hi + 1e-12)
    assert len({tuple(u) for u in U}) == 4  # no point twice


def test_finds_the_sphere_minimum_region():
    """A real run: the best of 60 evaluations on a 2-d sphere is far below the design's."""
    opt = make_optimizer("turbo", dim=2, mean=np.zeros(2), sigma=1.0, seed=0, samples=4)
    design = None
    while opt.evaluations < 60:
        X = opt.ask()
        r = -np.sum((X - 0.7) ** 2, axis=1)
        design = r.max() if design is None else design
        opt.tell(X, r)
    assert opt.best_return > -1e-3 > design


@pytest.mark.parametrize(("options", "message"), [
    ({"n_init": 1}, "n_init: expected an integer >= 2"),
    ({"samples": 0}, "samples: expected an integer >= 1"),
])
def test_bad_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        TuRBO(3, **options)
