"""Every registered MORE variant keeps KL <= epsilon and H >= beta on random quadratics."""

import numpy as np
import pytest

from more import OPTIMIZERS, make_optimizer
from more.core import MORE
from more.gaussian import gaussian_entropy, gaussian_kl

MORE_VARIANTS = sorted(n for n in OPTIMIZERS if n.startswith("more-"))


def random_quadratic(rng, d):
    """``f(x) = x^T R x + r^T x`` with ``R`` concave, indefinite or flat at random."""
    A = rng.standard_normal((d, d))
    kind = rng.integers(3)
    R = [-(A @ A.T) - 0.1 * np.eye(d), 0.5 * (A + A.T), -1e-6 * np.eye(d)][kind]
    scale = 10.0 ** rng.uniform(-3, 3)
    r = 3.0 * rng.standard_normal(d)
    return lambda X: scale * (np.einsum("ni,ij,nj->n", X, R, X) + X @ r)


@pytest.mark.parametrize("trial", range(4))
@pytest.mark.parametrize("name", MORE_VARIANTS)
def test_every_update_respects_the_bounds(name, trial):
    rng = np.random.default_rng(1000 + trial)
    d = int(rng.integers(2, 6))
    f = random_quadratic(rng, d)
    opt = make_optimizer(
        name, dim=d, mean=rng.standard_normal(d), sigma=float(10.0 ** rng.uniform(-1, 1)),
        seed=trial,
    )  # fmt: skip
    assert isinstance(opt.search, MORE)
    updates = 0
    for _ in range(25):
        old_mean, old_cov = opt.mean, opt.cov
        beta = opt.update.schedule.bound(gaussian_entropy(old_cov))  # what this update must keep
        X = opt.ask()
        opt.tell(X, f(X))
        info = opt.last_update_info
        if not info["updated"]:
            np.testing.assert_array_equal(opt.mean, old_mean)
            continue
        updates += 1
        kl = gaussian_kl(opt.mean, opt.cov, old_mean, old_cov)
        assert kl <= opt.epsilon * (1 + 1e-3), (name, kl, info)
        assert info["beta"] == pytest.approx(beta)
        assert gaussian_entropy(opt.cov) >= beta - 1e-6, (name, info)
        assert np.all(np.isfinite(opt.mean)) and np.all(np.linalg.eigvalsh(opt.cov) > 0)
    assert updates >= 10, (name, updates)
