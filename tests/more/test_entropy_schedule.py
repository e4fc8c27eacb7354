"""The entropy schedules (more.updates.schedules): the path schedule (CSA's evolution path as an
entropy target) and the thesis's relative bound, through MORE's updates."""

import math

import numpy as np
import pytest
from test_dual_update import FixedModel, random_problem

from more.core import MORE
from more.features import Quadratic
from more.gaussian import gaussian_entropy, gaussian_kl
from more.updates.joint import JointUpdate
from more.updates.schedules import PathSchedule, RelativeSchedule, default_gamma


@pytest.mark.parametrize("trial", range(12))
def test_path_schedule_keeps_kl_and_entropy_bounds(trial):
    rng = np.random.default_rng(300 + trial)
    d = int(rng.integers(1, 8))
    eps = float(10.0 ** rng.uniform(-2, 0.3))
    model = random_problem(rng, d, definite=trial % 3 != 0)
    opt = MORE(
        d,
        rng.standard_normal(d),
        1.0,
        seed=trial,
        surrogate=FixedModel(model),
        epsilon=eps,
        samples=2,
        update=JointUpdate(PathSchedule(gamma=0.9, path_damp=1 + 4.0 / (d + 7.0))),
    )
    for _ in range(6):
        old_mean, old_cov = opt.mean, opt.cov
        h = gaussian_entropy(old_cov)
        expected = h - 0.1 * (h - opt.update.schedule.floor) + opt.update.schedule.correction
        X = opt.ask()
        opt.tell(X, np.zeros(len(X)))
        info = opt.last_update_info
        assert info["updated"], info
        if not info.get("beta_clipped"):
            assert np.isclose(info["beta"], expected)
        else:
            assert expected > h and np.isclose(info["beta"], h)
        assert gaussian_kl(opt.mean, opt.cov, old_mean, old_cov) <= eps * (1 + 1e-3)
        assert gaussian_entropy(opt.cov) >= info["beta"] - 1e-6


def test_path_by_hand_linear_model_grows_entropy():
    """A linear model (constant gradient): every mean step points the same way.

    d = 1, c = 0.5, damp = 1.5, epsilon = 0.5 (r = 1).  The first update starts from
    p = 0, so beta = H - (1 - gamma)(H - H0) - d c / (2 damp) = H - loss - 1/6.  The
    path then is p1 = sqrt(c (2 - c)) z1 = sqrt(0.75) z1 with z1 the first whitened
    step; with the steps aligned ``|p|`` keeps growing, and once ``|p|^2 >= 2`` the
    correction is + d c / (2 damp) = +1/6 nats: the bound forces the entropy up.
    """
    model = Quadratic(np.zeros((1, 1)), np.array([10.0]), 0.0)  # f = 10 x: push to +inf
    opt = MORE(
        1,
        np.zeros(1),
        1.0,
        seed=0,
        surrogate=FixedModel(model),
        epsilon=0.5,
        samples=2,
        update=JointUpdate(PathSchedule(gamma=0.99, min_std=1e-3, path_c=0.5, path_damp=1.5)),
    )
    h0 = gaussian_entropy(opt.cov)
    X = opt.ask()
    opt.tell(X, np.zeros(2))
    info = opt.last_update_info
    loss = 0.01 * (h0 - opt.update.schedule.floor)
    assert math.isclose(info["beta"], h0 - loss - 1.0 / 6.0, rel_tol=1e-12)
    z1 = opt.mean[0] / 1.0  # whitened step from N(0, 1)
    assert z1 > 0
    assert math.isclose(opt.update.schedule.path[0], math.sqrt(0.75) * z1, rel_tol=1e-12)
    for _ in range(10):
        X = opt.ask()
        opt.tell(X, np.zeros(2))
    assert float(opt.update.schedule.path @ opt.update.schedule.path) >= 2.0
    assert math.isclose(opt.update.schedule.correction, 1.0 / 6.0, rel_tol=1e-12)
    h = gaussian_entropy(opt.cov)
    X = opt.ask()
    opt.tell(X, np.zeros(2))
    info = opt.last_update_info
    assert info["updated"] and not info.get("beta_clipped")
    assert info["beta"] > h  # the lower bound is above the old entropy
    assert gaussian_entropy(opt.cov) >= info["beta"] - 1e-6 > h


def test_path_shrinks_faster_when_the_mean_stands_still():
    """At the model's optimum the steps vanish, |p| -> 0: beta = H - loss - d c / (2 damp)."""
    d = 3
    model = Quadratic(-np.eye(d), np.zeros(d), 0.0)  # optimum at the initial mean
    opt = MORE(
        d,
        np.zeros(d),
        1.0,
        seed=1,
        surrogate=FixedModel(model),
        samples=2,
        update=JointUpdate(PathSchedule(gamma=0.99, path_damp=1 + 4.0 / (d + 7.0))),
    )
    for _ in range(30):
        h = gaussian_entropy(opt.cov)
        X = opt.ask()
        opt.tell(X, np.zeros(2))
    c = 4.0 / (d + 7.0)
    loss = 0.01 * (h - opt.update.schedule.floor)
    assert float(opt.update.schedule.path @ opt.update.schedule.path) < 1e-12
    assert math.isclose(
        opt.last_update_info["beta"], h - loss - d * c / (2 * (1 + c)), rel_tol=1e-9
    )


def test_default_schedule_is_the_path_schedule_of_the_registry():
    """One default per option: MORE's default schedule is what every MORE variant uses."""
    for d in (2, 8, 25):
        opt = MORE(d, update=JointUpdate(), surrogate=FixedModel(None), sigma=0.5)
        sched = opt.update.schedule
        assert isinstance(sched, PathSchedule)
        assert sched.gamma == default_gamma(d) == 1.0 - 0.015 / d
        assert sched.damp == 4.0 and sched.c == 4.0 / (d + 7.0)
        assert sched.min_std == 1e-10 * 0.5
        assert sched.floor == 0.5 * d * math.log(2 * math.pi * math.e * (0.5e-10) ** 2)


@pytest.mark.parametrize("trial", range(6))
def test_relative_schedule_is_the_thesis_bound(trial):
    """RelativeSchedule: beta = gamma (H(q) - H0) + H0 (thesis 2.4.1), and the update keeps it."""
    rng = np.random.default_rng(500 + trial)
    d = int(rng.integers(1, 6))
    opt = MORE(d, rng.standard_normal(d), 1.0, seed=trial,
               surrogate=FixedModel(random_problem(rng, d, definite=True)), samples=2,
               update=JointUpdate(RelativeSchedule(gamma=0.9, min_std=1e-4)))
    floor = 0.5 * d * math.log(2 * math.pi * math.e * 1e-8)
    for _ in range(5):
        h = gaussian_entropy(opt.cov)
        X = opt.ask()
        opt.tell(X, np.zeros(len(X)))
        info = opt.last_update_info
        assert info["updated"]
        assert math.isclose(info["beta"], 0.9 * (h - floor) + floor, rel_tol=1e-12,
                            abs_tol=1e-12)
        assert gaussian_entropy(opt.cov) >= info["beta"] - 1e-6


def test_restart_starts_the_schedule_again():
    """The restarted search's schedule has an empty path (more.core.MORE.restarted)."""
    d = 2
    opt = MORE(d, update=JointUpdate(),
               surrogate=FixedModel(Quadratic(np.zeros((d, d)), np.full(d, 10.0), 0.0)),
               samples=2)
    for _ in range(5):
        X = opt.ask()
        opt.tell(X, np.zeros(2))
    assert float(opt.update.schedule.path @ opt.update.schedule.path) > 0
    nxt = opt.restarted(1.5)
    assert nxt.update is opt.update and np.array_equal(nxt.update.schedule.path, np.zeros(d))
    assert (nxt.samples, nxt.pool_size) == (3, 3)


@pytest.mark.parametrize("bad, message", [
    ({"gamma": 1.5}, r"gamma: expected a number in \[0, 1\], got 1.5"),
    ({"path_c": -0.1}, r"path_c: expected a number in \[0, 1\], got -0.1"),
    ({"path_damp": 0.0}, r"path_damp: expected a positive finite number, got 0.0"),
    ({"min_std": float("nan")}, r"min_std: expected a positive finite number, got nan"),
])
def test_bad_schedule_options(bad, message):
    with pytest.raises(ValueError, match=message):
        PathSchedule(**bad)
