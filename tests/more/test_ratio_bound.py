"""The KL bound that adapts by realised / predicted improvement (more.updates.ratio)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from more import make_optimizer
from more.core import MORE
from more.estimators.ls import LS
from more.maps.full import Full
from more.preprocessing import Preprocessing
from more.updates.joint import JointUpdate
from more.updates.ratio import GROWTH, SHRINK, RatioBound, return_scale
from more.updates.schedules import PathSchedule

D = 4
A = np.diag([1.0, 2.0, 4.0, 8.0])
OPTIMUM = np.array([1.0, -1.0, 0.5, 2.0])


def quadratic(X):
    Z = X - OPTIMUM
    return -np.einsum("ni,ij,nj->n", Z, A, Z)


def _more(seed=0, epsilon=0.05):
    rule = RatioBound(JointUpdate(PathSchedule()), epsilon_min=0.01, epsilon_max=1e3)
    search = MORE(D, np.zeros(D), 1.0, seed, epsilon=epsilon,
                  surrogate=LS(Preprocessing(reward_transform="standardize"), Full()),
                  update=rule, samples=30, pool_size=30)
    return search, rule


def test_return_scale_is_the_least_squares_slope():
    v = np.array([0.0, 1.0, 2.0, 3.0])
    assert return_scale(v, 5 * v + 7) == pytest.approx((5.0, 0.0), abs=1e-12)
    slope, noise = return_scale(v, 5 * v + np.array([1.0, -1.0, -1.0, 1.0]))
    assert slope == pytest.approx(5.0) and noise == pytest.approx(1.0)  # by hand: +-1 about it
    assert all(math.isnan(x) for x in return_scale(np.ones(4), v))


def test_on_an_exact_quadratic_the_bound_grows_until_the_step_is_the_newton_step():
    """Noise-free quadratic, a full quadratic fitted to an affine transform of it: every
    model is exact, every ratio 1. The bound grows (x4 per step while the step is limited)
    until the update's mean is the model's own optimum."""
    search, rule = _more()
    bounds, newton_steps = [], 0
    for _ in range(12):
        X = search.ask()
        search.tell(X, quadratic(X))
        info = search.last_update_info
        bounds.append(rule.bound)
        if "step_ratio" in info:
            assert info["step_ratio"] == pytest.approx(1.0, abs=1e-6)
        if info.get("kl", math.inf) < 0.5 * rule.bound:  # the bound no longer limits it
            newton_steps += 1
    assert bounds[0] == pytest.approx(0.05)
    assert max(bounds) >= 0.05 * GROWTH ** 2  # it grew
    assert newton_steps >= 1
    # a step inside the bound is the model's optimum: the mean lands on the true optimum
    assert np.allclose(search.mean, OPTIMUM, atol=1e-6)


def test_on_pure_noise_the_bound_falls_to_its_lower_limit():
    rng = np.random.default_rng(1)
    search, rule = _more(seed=2, epsilon=0.5)
    bounds = []
    for _ in range(80):
        X = search.ask()
        search.tell(X, rng.standard_normal(len(X)))
        bounds.append(rule.bound)
    late = bounds[-40:]
    # a gain of 2 sigma happens by chance now and then (one step up, then down again)
    assert sum(b == pytest.approx(rule.epsilon_min) for b in late) >= 0.75 * len(late)
    assert max(late) <= rule.epsilon_min * GROWTH * (1 + 1e-12)


def test_the_bound_moves_by_cgt_factors_within_its_limits():
    rule = RatioBound(JointUpdate(), epsilon_min=0.1, epsilon_max=1.0)
    rule.bound = 0.4
    rule._pending = (1.0, 0.0, True, 0.0)
    rule._judge({"mean_return": 0.9})  # very successful, limited by the bound
    assert rule.bound == 1.0  # 0.4 x 4, capped
    rule._pending = (1.0, 0.0, False, 0.0)
    rule._judge({"mean_return": 0.9})  # very successful inside the bound: kept
    assert rule.bound == 1.0
    rule._pending = (1.0, 0.0, True, 0.0)
    rule._judge({"mean_return": -0.5})  # worse than before: shrinks
    assert rule.bound == pytest.approx(1.0 * SHRINK)
    rule._pending = (1.0, 0.0, True, 0.5)
    rule._judge({"mean_return": 0.9})  # a gain within the noise: kept
    assert rule.bound == pytest.approx(0.25)
    rule._pending = (0.0, 0.0, True, 0.0)
    rule._judge({"mean_return": -5.0})  # no gain predicted: not judged
    assert rule.bound == pytest.approx(0.25)
    with pytest.raises(ValueError, match="epsilon_min, epsilon_max"):
        RatioBound(JointUpdate(), epsilon_min=1.0, epsilon_max=0.5)


def test_the_registered_variant_runs_and_repeats_from_a_seed():
    def run():
        opt = make_optimizer("more-rls-tr", dim=D, seed=3)
        for _ in range(30):
            X = opt.ask()
            opt.tell(X, quadratic(X))
        return opt.mean

    assert np.array_equal(run(), run())
