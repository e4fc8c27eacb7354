"""The dual never silently skips: when nlopt raises, the profile-dual solver takes over."""

import math

import nlopt
import numpy as np
import pytest
from test_dual_update import FixedModel, random_problem

from more.core import MORE
from more.features import Quadratic
from more.gaussian import gaussian_entropy, gaussian_kl
from more.updates.dual import Dual, solve_dual, solve_profile_dual
from more.updates.joint import JointUpdate
from more.updates.schedules import RelativeSchedule


class FailingOpt(nlopt.opt):
    """nlopt's optimiser whose ``optimize`` always raises, as it does on round-off."""

    def optimize(self, x0):
        raise nlopt.RoundoffLimited("forced by the test")


@pytest.fixture
def failing_nlopt(monkeypatch):
    monkeypatch.setattr(nlopt, "opt", FailingOpt)


def kl_active_problem(rng, d):
    """A steep linear term: the optimum of the model is far outside the trust region."""
    lam = -np.abs(rng.standard_normal(d)) - 0.05
    rho = 50.0 * rng.standard_normal(d)
    return lam, rho


def entropy_active_problem(rng, d):
    """Strong curvature, no slope: the model wants to collapse the distribution."""
    return -(10.0 ** rng.uniform(1, 3, d)), 1e-3 * rng.standard_normal(d)


@pytest.mark.parametrize("trial", range(8))
def test_profile_dual_matches_lbfgs(trial):
    rng = np.random.default_rng(trial)
    d = int(rng.integers(1, 10))
    lam, rho = (kl_active_problem if trial % 2 else entropy_active_problem)(rng, d)
    beta = -0.5 * d * float(rng.uniform(0.0, 1.0))  # entropy of N(0, I) minus a loss
    beta += 0.5 * d * math.log(2 * math.pi * math.e)
    ref = solve_dual(lam, rho, 0.3, beta)
    eta, omega, ok, kl, h = solve_profile_dual(Dual(lam, rho, 0.3, beta))
    assert ref.feasible and ok and not ref.fallback
    mean, var = Dual(lam, rho, 0.3, beta).distribution(eta, omega)
    np.testing.assert_allclose(mean, ref.mean, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(var, ref.var, rtol=1e-4)


@pytest.mark.parametrize("trial", range(6))
def test_fallback_solution_is_tight_when_nlopt_raises(trial, failing_nlopt):
    rng = np.random.default_rng(10 + trial)
    d = int(rng.integers(1, 10))
    eps = 0.3
    h_q = 0.5 * d * math.log(2 * math.pi * math.e)  # H(N(0, I)), whitened coordinates
    # KL bound active (steep slope, generous entropy bound)
    lam, rho = kl_active_problem(rng, d)
    sol = solve_dual(lam, rho, eps, h_q - 5.0, eta0=1e3, omega0=1e3)
    assert sol.fallback and sol.feasible and "profile dual" in sol.message
    assert sol.kl <= eps * (1 + 1e-4)
    assert math.isclose(sol.kl, eps, rel_tol=1e-6)  # the trust region is used in full
    assert sol.entropy >= h_q - 5.0 - 1e-8
    # entropy bound active (strong curvature): H(pi) = beta, KL within the bound
    lam, rho = entropy_active_problem(rng, d)
    beta = h_q - 0.05 * d
    sol = solve_dual(lam, rho, eps, beta, eta0=1.0, omega0=1.0)
    assert sol.fallback and sol.feasible
    assert sol.kl <= eps * (1 + 1e-4)
    assert math.isclose(sol.entropy, beta, abs_tol=1e-7)
    assert sol.omega > 0


def test_fallback_without_entropy_bound(failing_nlopt):
    lam = -np.array([1.0, 2.0, 0.5])
    sol = solve_dual(lam, np.array([3.0, -1.0, 0.5]), 0.2, None)
    assert sol.fallback and sol.feasible and sol.omega == 0.0
    assert math.isclose(sol.kl, 0.2, rel_tol=1e-6)


def test_fallback_reports_infeasible_entropy_bound(failing_nlopt):
    """``beta`` above ``H(q)``: no ``eta`` is feasible; say so, do not pretend."""
    d = 3
    beta = 0.5 * d * math.log(2 * math.pi * math.e) + 10.0
    sol = solve_dual(-np.ones(d), np.ones(d), 0.1, beta)
    assert sol.fallback and not sol.feasible and "infeasible" in sol.message


@pytest.mark.parametrize("trial", range(6))
def test_more_counts_fallbacks_and_keeps_bounds(trial, failing_nlopt):
    rng = np.random.default_rng(40 + trial)
    d = int(rng.integers(2, 8))
    eps, gamma = 0.3, 0.9
    model = random_problem(rng, d, definite=trial % 2 == 0)
    opt = MORE(
        d, rng.standard_normal(d), 1.0, seed=trial, surrogate=FixedModel(model),
        epsilon=eps, update=JointUpdate(RelativeSchedule(gamma=gamma)), samples=2,
    )  # fmt: skip
    for k in range(1, 4):
        old_mean, old_cov = opt.mean, opt.cov
        X = opt.ask()
        opt.tell(X, np.zeros(len(X)))
        info = opt.last_update_info
        assert info["updated"] and info["dual_fallback"], info
        assert opt.dual_fallbacks == k
        kl = gaussian_kl(opt.mean, opt.cov, old_mean, old_cov)
        assert kl <= eps * (1 + 1e-3)
        assert gaussian_entropy(opt.cov) >= info["beta"] - 1e-6
        # either bound is active at the optimum of the dual (a concave model never
        # leaves both slack): KL tight or entropy tight
        tight_kl = math.isclose(kl, eps, rel_tol=1e-4)
        tight_h = math.isclose(gaussian_entropy(opt.cov), info["beta"], abs_tol=1e-6)
        assert tight_kl or tight_h


def test_no_fallback_when_nlopt_works():
    d = 3
    model = Quadratic(-np.eye(d), np.ones(d), 0.0)
    opt = MORE(d, None, 1.0, seed=0, update=JointUpdate(), surrogate=FixedModel(model), samples=2)
    opt.tell(opt.ask(), np.zeros(2))
    assert opt.dual_fallbacks == 0 and opt.last_update_info["dual_fallback"] is False
