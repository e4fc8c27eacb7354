"""CAS-MORE's split update (more.updates.split) and its model (more.maps.block.Growing)."""

import math

import numpy as np
import pytest
from test_variant_bounds import random_quadratic

from more import make_optimizer
from more.core import MORE
from more.maps.block import Growing
from more.updates.split import SplitUpdate, cov_step, default_epsilon_cov, default_path_c
from more.updates.trust_region import mean_step


def test_mean_step_by_hand():
    # f(z) = -z^2 + 4 z: optimum z = 2 (KL 2) outside the bound 0.5 -> |m| = 1, eta = 4/1 - 2(-1)
    m, eta = mean_step(np.array([-1.0]), np.array([4.0]), 0.5)
    assert m[0] == pytest.approx(1.0) and eta == pytest.approx(2.0)
    # the optimum z = 0.5 (KL 0.125) inside the bound: taken, eta = 0
    m, eta = mean_step(np.array([-4.0]), np.array([4.0]), 0.5)
    assert m[0] == pytest.approx(0.5) and eta == 0.0
    # positive curvature z^2 + z: no optimum, the bound holds: m = 1, eta = 1/1 + 2
    m, eta = mean_step(np.array([1.0]), np.array([1.0]), 0.5)
    assert m[0] == pytest.approx(1.0) and eta == pytest.approx(3.0)


def test_mean_step_is_the_best_point_on_the_trust_region():
    rng = np.random.default_rng(0)
    lam, rho = rng.normal(size=6), rng.normal(size=6)
    m, _ = mean_step(lam, rho, 0.5)
    assert 0.5 * m @ m == pytest.approx(0.5, rel=1e-8)

    def f(z):
        return z @ (lam * z) + rho @ z

    for _ in range(200):  # no point of the same KL does better
        u = rng.normal(size=6)
        assert f(u / np.linalg.norm(u)) <= f(m) + 1e-12


def test_cov_step_by_hand_and_optimal():
    # 1-D, lam = -1: s = nu / (nu + 2) with 1/2 (s - 1 - log s) = eps
    eps = 0.01
    s, nu = cov_step(np.array([-1.0]), eps)
    assert s[0] == pytest.approx(nu / (nu + 2.0))
    assert 0.5 * (s[0] - 1 - math.log(s[0])) == pytest.approx(eps, rel=1e-8)
    assert s[0] < 1.0  # negative curvature shrinks the variance
    # several directions: E[f] = sum lam_i s_i is the largest among covariances of that KL
    rng = np.random.default_rng(1)
    lam = rng.normal(size=5)
    s, _ = cov_step(lam, eps)
    kl = 0.5 * np.sum(s - 1 - np.log(s))
    assert kl == pytest.approx(eps, rel=1e-8)
    assert np.all((s > 1) == (lam > 0))
    for _ in range(200):
        t = s * np.exp(0.05 * rng.normal(size=5))  # a nearby covariance, scaled onto the KL
        lo, hi = 0.0, 4.0
        for _ in range(60):  # bisection on a power towards the identity
            mid = 0.5 * (lo + hi)
            if 0.5 * np.sum(t**mid - 1 - mid * np.log(t)) > eps:
                hi = mid
            else:
                lo = mid
        t = t**lo
        assert lam @ t <= lam @ s + 1e-10
    # a linear model leaves the shape alone
    s, _ = cov_step(np.zeros(3), eps)
    np.testing.assert_array_equal(s, np.ones(3))


def test_path_first_step_at_the_bound_keeps_the_entropy():
    split = SplitUpdate()
    split.reset(4, 1.0)
    step = split.step(np.array([-1.0, -1, -1, -1]), np.array([10.0, 0, 0, 0]), np.eye(4), 0.5)
    # |p_1| = sqrt(c(2-c)) |m| / sqrt(2 eps) = sqrt(c(2-c)) = L_1: beta = 0
    assert step.beta == pytest.approx(0.0, abs=1e-12)
    assert split.expected_length == 0.0  # not accepted yet
    split.accept(step)
    assert split.expected_length == pytest.approx(math.sqrt(split.c * (2 - split.c)))


@pytest.mark.parametrize("sign,grows", [(1.0, True), (-1.0, False)])
def test_path_grows_on_a_straight_course_and_shrinks_when_steps_alternate(sign, grows):
    d = 10
    split = SplitUpdate()
    split.reset(d, 1.0)
    lam, e = -np.ones(d), np.eye(d)[0]
    betas = []
    for k in range(30):
        step = split.step(lam, 100.0 * sign**k * e, np.eye(d), 0.5)
        split.accept(step)
        betas.append(step.beta)
    assert (betas[-1] < 0) == grows and abs(betas[-1]) > 0.1
    assert all(abs(b) <= split.max_change for b in betas)


def test_defaults_and_bad_options():
    assert default_epsilon_cov(25) == pytest.approx(1.5 / 135.0)
    assert default_path_c(1) == pytest.approx(1 / 3)
    for kw, name in (({"epsilon_cov": -1}, "epsilon_cov"), ({"path_c": 0.0}, "path_c"),
                     ({"path_c": 1.5}, "path_c")):  # fmt: skip
        with pytest.raises(ValueError, match=name):
            SplitUpdate(**kw)


def test_growing_model_by_count():
    # d = 4: D = 5 (linear), 9 (diagonal), 15 (full); a model once n >= 1.1 D
    g = Growing()
    assert g.min_samples(4) == 6
    blocks = {n: (st.block if st else None) for n in (5, 6, 9, 10, 16, 17)
              for st in [g.structure(4, n)]}  # fmt: skip
    assert blocks == {5: None, 6: 0, 9: 0, 10: 1, 16: 1, 17: 4}


def test_split_step_scales_the_shape_step_by_beta():
    split = SplitUpdate()
    split.reset(3, 1.0)
    lam, rho = np.array([-2.0, -0.5, 0.3]), np.array([1.0, -2.0, 0.5])
    for _ in range(5):
        step = split.step(lam, rho, np.eye(3), 0.5)
        s, _ = cov_step(lam, split.epsilon_cov)
        # H' - H = 1/2 sum log var = 1/2 sum log s - beta (the path's entropy change)
        np.testing.assert_allclose(step.var, s * math.exp(-2 * step.beta / 3), rtol=1e-12)
        assert 0.5 * np.sum(np.log(step.var)) == pytest.approx(0.5 * np.sum(np.log(s)) - step.beta)
        split.accept(step)


@pytest.mark.parametrize("trial", range(4))
def test_cas_more_updates_keep_their_bounds(trial):
    rng = np.random.default_rng(2000 + trial)
    d = int(rng.integers(2, 6))
    f = random_quadratic(rng, d)
    opt = make_optimizer("cas-more", dim=d, mean=rng.standard_normal(d),
                         sigma=float(10.0 ** rng.uniform(-1, 1)), seed=trial)  # fmt: skip
    assert isinstance(opt.search, MORE)
    updates = 0
    for _ in range(40):
        old_mean, old_cov = opt.mean, opt.cov
        X = opt.ask()
        opt.tell(X, f(X))
        info = opt.last_update_info
        if not info["updated"]:
            np.testing.assert_array_equal(opt.mean, old_mean)
            continue
        updates += 1
        dm = np.linalg.solve(np.linalg.cholesky(old_cov), opt.mean - old_mean)
        assert 0.5 * dm @ dm == pytest.approx(info["kl_mean"], rel=1e-6, abs=1e-12)
        assert info["kl_mean"] <= opt.epsilon * (1 + 1e-8)
        assert info["kl_cov"] <= opt.update.epsilon_cov * (1 + 1e-8)
        # the entropy moves by the covariance step's log-det change minus beta, at most 1 nat
        assert abs(info["beta"]) <= opt.update.max_change
        assert np.all(np.linalg.eigvalsh(opt.cov) > 0)
    assert updates >= 10, updates


def test_cas_more_is_deterministic_and_solves_a_sphere():
    def run(seed):
        opt = make_optimizer("cas-more", dim=6, mean=np.full(6, 2.0), sigma=1.0, seed=seed)
        for _ in range(60):
            X = opt.ask()
            opt.tell(X, -np.sum(X**2, axis=1))
        return opt.mean

    a, b = run(3), run(3)
    np.testing.assert_array_equal(a, b)
    assert np.linalg.norm(a) < 1e-2
