"""Tests of the discrete DMP library (dmp/): dynamics, imitation, batching, validation."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dmp
from dmp import DMP
from suite.tasks.spec import CONTROL_TIMESTEP, EPISODE_STEPS, START_POSTURE

T = EPISODE_STEPS
DT = CONTROL_TIMESTEP
ARM_START = np.asarray(START_POSTURE)


def arm_dmp(**kwargs) -> DMP:
    """The suite's DMP of the 5-link arm (start posture and timing of the tasks' spec)."""
    return dmp.arm_dmp(start=ARM_START, dt=DT, n_steps=T, **kwargs)


def min_jerk(start: np.ndarray, end: np.ndarray, n: int = T, duration: float = 2.0):
    """Minimum-jerk path at steps 1..n, from rest at ``start`` to rest at ``end``."""
    s = np.arange(1, n + 1) * (duration / n) / duration
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    return start + np.outer(shape, end - start)


# ----------------------------------------------------------------- defaults and shapes
def test_suite_defaults_and_layout() -> None:
    d = arm_dmp()
    assert (d.n_joints, d.n_basis, d.n_steps, d.n_params) == (5, 5, 200, 25)
    assert d.dt == DT and d.duration == 2.0 and d.tau == 2.0
    np.testing.assert_array_equal(d.start, ARM_START)
    np.testing.assert_array_equal(d.goal, ARM_START)
    assert d.beta_z == d.alpha_z / 4 == 6.25
    dg = arm_dmp(learn_goal=True)
    assert dg.n_params == 30
    # Joint-major layout: theta[j * N + i] is basis i of joint j.
    th = np.zeros(25)
    th[2 * 5 + 1] = 1.0
    w, goal = d.split(th)
    assert w.shape == (1, 5, 5) and w[0, 2, 1] == 1.0 and w.sum() == 1.0
    np.testing.assert_array_equal(goal[0], ARM_START)
    thg = np.zeros(30)
    thg[25 + 3] = 0.7
    _, goal = dg.split(thg)
    np.testing.assert_array_equal(goal[0], ARM_START + np.array([0, 0, 0, 0.7, 0]))


def test_trajectory_shapes_and_time_axis() -> None:
    d = arm_dmp()
    tr = d.rollout(np.zeros((3, 25)))
    assert tr.pos.shape == tr.vel.shape == tr.acc.shape == (3, T, 5)
    assert tr.pos_full.shape == (3, T + 1, 5)
    np.testing.assert_allclose(tr.time, DT * np.arange(1, T + 1), rtol=0, atol=1e-15)
    assert tr.time_full[0] == 0.0
    np.testing.assert_array_equal(tr.start, np.broadcast_to(ARM_START, (3, 5)))
    one = d.rollout(np.zeros(25))
    assert one.pos.shape == (T, 5) and one.goal.shape == (5,)


def test_phase_and_basis() -> None:
    d = arm_dmp()
    x = d.phase()
    assert x.shape == (T + 1,)
    assert x[0] == 1.0
    np.testing.assert_allclose(x[-1], np.exp(-d.alpha_x), rtol=1e-14)
    assert np.all(np.diff(x) < 0)
    psi = d.basis()
    assert psi.shape == (T + 1, 5)
    np.testing.assert_allclose(psi.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    # Centres evenly spaced in time (steps 0, 50, ..., 200); the normalised basis peaks
    # there up to a step or so (neighbours of unequal width pull the peak).
    np.testing.assert_allclose(d.centers, d.phase(np.linspace(0.0, 2.0, 5)), rtol=1e-15)
    assert np.all(np.abs(np.argmax(psi, axis=0) - [0, 50, 100, 150, 200]) <= 2)
    # Widths from neighbours: psi_i(c_{i+1}) = exp(-1).
    c, h = d.centers, d.widths
    np.testing.assert_allclose(np.exp(-h[:-1] * (c[1:] - c[:-1]) ** 2), np.exp(-1.0))


# --------------------------------------------------------------------------- dynamics
def test_zero_weights_converge_to_goal_without_overshoot() -> None:
    start = np.array([0.0, 1.0, -2.0])
    goal = np.array([1.0, -1.0, 0.5])
    d = DMP(n_joints=3, n_basis=4, start=start, goal=goal)
    tr = d.rollout(d.zeros())
    e = tr.pos_full - goal
    e0 = start - goal
    # No overshoot: the error keeps its sign and shrinks monotonically.
    assert np.all(e * e0 >= 0)
    assert np.all(np.diff(np.abs(e), axis=0) <= 0)
    # Exact discretisation: matches the critically damped solution (1 + wt) e^{-wt} e0.
    w = np.sqrt(d.alpha_z * d.beta_z) / d.tau
    t = tr.time_full[:, None]
    np.testing.assert_allclose(e, (1 + w * t) * np.exp(-w * t) * e0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.vel_full, -(w**2) * t * np.exp(-w * t) * e0, atol=1e-11)
    assert np.max(np.abs(tr.pos[-1] - goal)) < 1e-3 * np.max(np.abs(e0))


def test_zero_weights_at_goal_stay_exactly() -> None:
    d = arm_dmp()
    tr = d.rollout(np.zeros((2, 25)))
    assert np.array_equal(tr.pos_full, np.broadcast_to(ARM_START, tr.pos_full.shape))
    assert not tr.vel_full.any() and not tr.acc_full.any()


def test_acceleration_is_consistent_with_velocity() -> None:
    d = arm_dmp()
    th = np.random.default_rng(1).normal(size=25)
    tr = d.rollout(th)
    p, v, a = tr.pos_full, tr.vel_full, tr.acc_full
    # Trapezoid rule per step (error dt^3 / 12 * jerk): velocity integrates to position,
    # acceleration to velocity. Measured 2.2e-5 rad and 2.2e-4 rad/s (|a| up to 20).
    np.testing.assert_allclose(np.diff(p, axis=0), DT * (v[1:] + v[:-1]) / 2, atol=1e-4)
    np.testing.assert_allclose(np.diff(v, axis=0), DT * (a[1:] + a[:-1]) / 2, atol=1e-3)
    assert not v[0].any()  # starts at rest


def test_unit_weights_give_useful_deflections() -> None:
    d = arm_dmp()
    th = np.zeros(25)
    th[:5] = 1.0
    dev = d.rollout(th).pos[:, 0] - ARM_START[0]
    assert 0.5 < dev.max() < 1.5  # about a radian (0.76 with the defaults)
    for i in range(5):
        th = np.zeros(25)
        th[i] = 1.0
        peak = np.abs(d.rollout(th).pos[:, 0] - ARM_START[0]).max()
        assert 0.1 < peak < 0.6


def test_batch_equals_one_at_a_time_bitwise() -> None:
    rng = np.random.default_rng(0)
    for learn_goal in (False, True):
        d = arm_dmp(learn_goal=learn_goal)
        X = rng.normal(scale=3.0, size=(17, d.n_params))
        tr = d.rollout(X)
        for b in range(len(X)):
            one = d.rollout(X[b])
            assert np.array_equal(one.pos_full, tr.pos_full[b])
            assert np.array_equal(one.vel_full, tr.vel_full[b])
            assert np.array_equal(one.acc_full, tr.acc_full[b])
        # Deterministic: the same call gives the same bits.
        assert np.array_equal(d.rollout(X).pos_full, tr.pos_full)


def test_rollout_is_affine_in_theta() -> None:
    d = arm_dmp(learn_goal=True)
    p0, G = d.linear_map()
    th = np.random.default_rng(2).normal(size=30)
    np.testing.assert_allclose(d.rollout(th).pos, p0 + G @ th, rtol=0, atol=1e-12)


def test_learn_goal_moves_end_posture_to_learned_goal() -> None:
    d = arm_dmp(learn_goal=True)
    offsets = np.array([-np.pi / 2, 0.4, -0.3, 0.2, 0.1])
    th = np.concatenate([np.zeros(25), offsets])
    tr = d.rollout(th)
    np.testing.assert_allclose(tr.goal, ARM_START + offsets)
    np.testing.assert_allclose(tr.pos[-1], ARM_START + offsets, rtol=0, atol=1e-4)
    np.testing.assert_allclose(tr.vel[-1], 0.0, atol=1e-3)
    # Without learn_goal the same weights stay at the start posture.
    assert np.array_equal(arm_dmp().rollout(np.zeros(25)).pos[-1], ARM_START)


def test_huge_weights_finite_or_explicit_error() -> None:
    d = arm_dmp()
    for mag in (1e3, 1e6, 1e12, 1e100):
        tr = d.rollout(np.full(25, mag))
        assert np.all(np.isfinite(tr.pos_full)) and np.all(np.isfinite(tr.acc_full))
        # Linear in theta: the deflection scales with the weights.
        np.testing.assert_allclose((tr.pos[:, 0] - ARM_START[0]).max() / mag, 0.758, rtol=1e-2)
    with pytest.raises(ValueError, match=r"theta: .*overflowed"):
        d.rollout(np.full(25, 1e307))


# -------------------------------------------------------------------------- imitation
@pytest.mark.parametrize("method", ["forcing", "position"])
def test_imitation_reproduces_min_jerk_goal_fixed(method: str) -> None:
    # Ends at q = 0 (the via-point task's end posture) while g stays at the start.
    end = np.zeros(5)
    end[1:] = [0.5, -0.3, 0.2, 0.0]
    demo = min_jerk(ARM_START, end)
    d = arm_dmp()
    th = d.imitate(demo, method=method)
    err = np.abs(d.rollout(th).pos - demo).max()
    # 5 basis functions: 0.0081 rad measured for a pi/2 movement (0.5 %); limit 0.01 rad.
    assert err < 0.01
    # Weights this needs with g = q0 and alpha_x = 1 (about 4.4 measured).
    assert 3.0 < np.abs(th).max() < 6.0


@pytest.mark.parametrize("method", ["forcing", "position"])
def test_imitation_converges_with_more_basis(method: str) -> None:
    demo = min_jerk(ARM_START, np.array([0.0, 0.5, -0.3, 0.2, 0.0]))
    for learn_goal in (False, True):
        d = arm_dmp(n_basis=30, learn_goal=learn_goal)
        th = d.imitate(demo, method=method)
        err = np.abs(d.rollout(th).pos - demo).max()
        # Measured <= 9e-5 rad: the floor of the finite differences ("forcing") and of
        # the first-order hold; far below the 0.05 rad the physics tracks to.
        assert err < 2e-4
        if learn_goal:
            np.testing.assert_allclose(th[-5:], demo[-1] - ARM_START, atol=1e-15)


def test_imitation_round_trip_and_layouts() -> None:
    d = arm_dmp()
    th = np.random.default_rng(3).normal(size=25)
    tr = d.rollout(th)
    # The rollout is affine in theta, so fitting positions recovers the weights.
    np.testing.assert_allclose(d.imitate(tr.pos, method="position"), th, rtol=0, atol=1e-7)
    # (T, J) at steps 1..T and (T + 1, J) at steps 0..T give the same fit.
    np.testing.assert_array_equal(d.imitate(tr.pos), d.imitate(tr.pos_full))
    d_fixed = d
    # Ridge shrinks the weights.
    demo = min_jerk(ARM_START, np.zeros(5))
    assert np.abs(d_fixed.imitate(demo, ridge=10.0)).max() < np.abs(d_fixed.imitate(demo)).max()


# ------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("theta", "pattern"),
    [
        (np.zeros((3, 24)), r"theta: expected shape \(B, 25\) or \(25,\), got \(3, 24\)"),
        (np.zeros(26), r"theta: expected shape \(B, 25\) or \(25,\), got \(26,\)"),
        (np.zeros((2, 3, 25)), r"theta: expected shape .* got \(2, 3, 25\)"),
        (np.full(25, np.nan), r"theta: expected finite values, got nan at index \(0,\)"),
        (np.r_[np.zeros(24), np.inf], r"theta: expected finite values, got inf at index \(24,\)"),
        ("abc", r"theta: expected an array"),
    ],
)
def test_bad_theta_refused(theta: object, pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        arm_dmp().rollout(theta)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"n_joints": 0}, r"n_joints: expected an integer >= 1, got 0"),
        ({"n_basis": 2.5}, r"n_basis: expected an integer >= 1, got 2.5"),
        ({"duration": -1.0}, r"duration: expected a positive finite number, got -1.0"),
        ({"dt": float("nan")}, r"dt: expected a positive finite number"),
        ({"dt": 0.003}, r"duration/dt: expected a positive whole number of steps"),
        ({"start": [0.0, 0.0]}, r"start: expected shape \(5,\), got \(2,\)"),
        ({"goal": [0.0, 0.0, np.inf, 0.0, 0.0]}, r"goal: expected finite values, got inf"),
        ({"weight_scale": 0.0}, r"weight_scale: expected a positive finite number, got 0.0"),
        ({"learn_goal": "yes"}, r"learn_goal: expected a bool, got 'yes'"),
    ],
)
def test_bad_constructor_args_refused(kwargs: dict, pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        DMP(**kwargs)


def test_bad_demo_refused() -> None:
    d = arm_dmp()
    with pytest.raises(ValueError, match=r"demo_pos: expected shape \(200, 5\) .* got \(199, 5\)"):
        d.imitate(np.zeros((199, 5)))
    with pytest.raises(ValueError, match=r"demo_pos: expected finite values"):
        demo = min_jerk(ARM_START, np.zeros(5))
        demo[10, 2] = np.nan
        d.imitate(demo)
    with pytest.raises(ValueError, match=r"demo_pos: expected row 0 .* equal to start"):
        d.imitate(np.zeros((201, 5)))
    with pytest.raises(ValueError, match=r"ridge: expected a finite number >= 0, got -1.0"):
        d.imitate(min_jerk(ARM_START, np.zeros(5)), ridge=-1.0)
    with pytest.raises(ValueError, match=r"method: expected 'forcing' or 'position'"):
        d.imitate(min_jerk(ARM_START, np.zeros(5)), method="lsq")


# ------------------------------------------------------------------------ dependencies
def test_no_mujoco_or_suite_import() -> None:
    root = Path(dmp.__file__).resolve().parent.parent
    code = (
        "import sys, dmp; d = dmp.arm_dmp([1.5, 0, 0, 0, 0], 0.01, 200); d.rollout(d.zeros()); "
        "bad = [m for m in ('mujoco', 'dm_control', 'suite') if m in sys.modules]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=root)
