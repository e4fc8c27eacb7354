"""The MORE dual and update: constraints hold on random quadratic problems."""

import math

import numpy as np
import pytest

from more.core import MORE
from more.features import Quadratic
from more.gaussian import gaussian_entropy, gaussian_kl
from more.surrogate import Surrogate
from more.updates.dual import Dual, solve_dual
from more.updates.joint import JointUpdate
from more.updates.schedules import RelativeSchedule


class FixedModel(Surrogate):
    """A surrogate that returns a given quadratic whatever the pool holds."""

    name = "fixed"

    def __init__(self, model):
        super().__init__()
        self.model = model

    def min_samples(self, dim):
        return 1

    def fit(self, pool, mean, cov):
        return self.model


def random_problem(rng, d, definite):
    A = rng.standard_normal((d, d))
    if definite:
        R = -(A @ A.T) - 0.01 * np.eye(d)
    else:
        R = 0.5 * (A + A.T)  # indefinite: must be repaired
    scale = 10.0 ** rng.uniform(-2, 2)
    return Quadratic(scale * R, scale * 3 * rng.standard_normal(d), 0.0)


@pytest.mark.parametrize("trial", range(30))
def test_update_satisfies_kl_and_entropy_bounds(trial):
    rng = np.random.default_rng(trial)
    d = int(rng.integers(1, 8))
    eps = float(10.0 ** rng.uniform(-2, 0.3))
    gamma = float(rng.choice([0.5, 0.9, 0.99]))
    model = random_problem(rng, d, definite=trial % 3 != 0)
    mean = rng.standard_normal(d)
    opt = MORE(
        d,
        mean,
        float(10.0 ** rng.uniform(-1, 1)),
        seed=trial,
        surrogate=FixedModel(model),
        epsilon=eps,
        update=JointUpdate(RelativeSchedule(gamma=gamma)),
        samples=2,
    )
    floor = opt.update.schedule.floor
    for _ in range(3):
        old_mean, old_cov = opt.mean, opt.cov
        X = opt.ask()
        opt.tell(X, np.zeros(len(X)))
        info = opt.last_update_info
        assert info["updated"], info
        kl = gaussian_kl(opt.mean, opt.cov, old_mean, old_cov)
        assert kl <= eps * (1 + 1e-3)
        beta = gamma * (gaussian_entropy(old_cov) - floor) + floor
        assert gaussian_entropy(opt.cov) >= beta - 1e-6
        assert np.isclose(info["beta"], beta)
        assert np.all(np.isfinite(opt.mean)) and np.all(np.linalg.eigvalsh(opt.cov) > 0)


def test_kl_bound_is_active_on_a_steep_problem():
    """A strong linear model should use the whole trust region."""
    d = 3
    model = Quadratic(-0.01 * np.eye(d), 100.0 * np.ones(d), 0.0)
    opt = MORE(d, None, 1.0, seed=0, update=JointUpdate(), surrogate=FixedModel(model),
               epsilon=0.3, samples=2)
    X = opt.ask()
    opt.tell(X, np.zeros(2))
    assert math.isclose(opt.last_update_info["kl"], 0.3, rel_tol=1e-3)


def test_dual_gradient_matches_finite_differences():
    rng = np.random.default_rng(0)
    lam = -np.abs(rng.standard_normal(4)) - 0.1
    rho = rng.standard_normal(4)
    dual = Dual(lam, rho, 0.4, -3.0)
    for eta, omega in [(0.5, 0.2), (3.0, 1e-3), (20.0, 5.0)]:
        g, ge, go = dual.value_and_grad(eta, omega)
        h = 1e-6
        fe = (dual.value_and_grad(eta + h, omega)[0] - dual.value_and_grad(eta - h, omega)[0]) / (
            2 * h
        )
        fo = (dual.value_and_grad(eta, omega + h)[0] - dual.value_and_grad(eta, omega - h)[0]) / (
            2 * h
        )
        assert math.isclose(ge, fe, rel_tol=1e-5, abs_tol=1e-6)
        assert math.isclose(go, fo, rel_tol=1e-5, abs_tol=1e-6)


def closed_form_dual(eta, omega, eps, beta, mu, Sigma, R, r):
    """The corrected closed-form dual of appendix A.1, in the original coordinates."""
    Si = np.linalg.inv(Sigma)
    F = np.linalg.inv(eta * Si - 2 * R)
    f = eta * Si @ mu + r
    logdet = lambda M: np.linalg.slogdet(M)[1]  # noqa: E731
    return (
        eta * eps
        - omega * beta
        + 0.5
        * (
            f @ F @ f
            - eta * mu @ Si @ mu
            - eta * logdet(2 * np.pi * Sigma)
            + (eta + omega) * logdet(2 * np.pi * (eta + omega) * F)
        )
    )


def test_whitened_dual_equals_closed_form_up_to_a_constant():
    from more.whitening import Whitening

    rng = np.random.default_rng(3)
    d = 3
    model = random_problem(rng, d, definite=True)
    mu = rng.standard_normal(d)
    B = rng.standard_normal((d, d))
    Sigma = B @ B.T + 0.5 * np.eye(d)
    wh = Whitening.from_distribution(mu, Sigma)
    Rz, rz, _ = wh.model_to_whitened(model)
    lam, V = np.linalg.eigh(Rz)
    beta_x = 1.2
    dual = Dual(lam, V.T @ rz, 0.5, beta_x - wh.log_det_W_inv)
    diffs = [
        closed_form_dual(e, w, 0.5, beta_x, mu, Sigma, model.R, model.r)
        - dual.value_and_grad(e, w)[0]
        for e, w in [(0.3, 0.1), (2.0, 0.0), (10.0, 4.0)]
    ]
    np.testing.assert_allclose(diffs, diffs[0], atol=1e-8)
    # and the update in closed form (eq. 2.2, corrected) equals the eigenbasis one
    e, w = 2.0, 0.5
    F = np.linalg.inv(e * np.linalg.inv(Sigma) - 2 * model.R)
    m_z, var_z = dual.distribution(e, w)
    Bz = wh.W_inv @ V
    np.testing.assert_allclose(mu + Bz @ m_z, F @ (e * np.linalg.solve(Sigma, mu) + model.r))
    np.testing.assert_allclose((Bz * var_z) @ Bz.T, (e + w) * F, atol=1e-10)


def test_solve_dual_without_entropy_bound():
    lam = -np.array([1.0, 2.0, 0.5])
    sol = solve_dual(lam, np.array([3.0, -1.0, 0.5]), 0.2, None)
    assert sol.feasible and sol.omega == 0.0 and math.isclose(sol.kl, 0.2, rel_tol=1e-3)


def test_failed_update_keeps_distribution():
    d = 2
    bad = Quadratic(np.full((d, d), np.nan), np.zeros(d), 0.0)
    opt = MORE(d, np.ones(d), 1.0, seed=0, update=JointUpdate(), surrogate=FixedModel(bad),
               samples=2)
    X = opt.ask()
    opt.tell(X, np.zeros(2))
    assert not opt.last_update_info["updated"]
    assert "non-finite" in opt.last_update_info["reason"]
    np.testing.assert_array_equal(opt.mean, np.ones(d))
    np.testing.assert_array_equal(opt.cov, np.eye(d))


def test_solve_dual_is_invariant_to_the_model_scale():
    """Scaling the model by c scales eta, omega by c and leaves the update unchanged.

    Regression: with rewards of order 1e-7 the unscaled L-BFGS stopped at its warm start
    (gradient below nlopt's absolute tolerance) and the distribution froze.
    """
    rng = np.random.default_rng(5)
    lam = -np.abs(rng.standard_normal(6)) - 0.05
    rho = rng.standard_normal(6)
    ref = solve_dual(lam, rho, 0.3, -2.0)
    for c in (1e-9, 1e-4, 1e5):
        sol = solve_dual(c * lam, c * rho, 0.3, -2.0, eta0=c * ref.eta, omega0=c * ref.omega)
        assert sol.feasible
        np.testing.assert_allclose(sol.mean, ref.mean, rtol=1e-4, atol=1e-8)
        np.testing.assert_allclose(sol.var, ref.var, rtol=1e-4)
        assert math.isclose(sol.eta / c, ref.eta, rel_tol=1e-3, abs_tol=1e-8)
