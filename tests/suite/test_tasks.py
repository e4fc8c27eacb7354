"""The arm model and the dm_control reaching tasks (issue 2)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import suite
from suite import kinematics, tasks
from suite.tasks import scene
from suite.tasks.spec import EPISODE_STEPS, START_POSTURE, step_terms

START = np.array(START_POSTURE)


def run_constant(env, action):
    """Hold ``action`` for a whole episode; return (return, steps, per-step terms, last ts)."""
    ts = env.reset()
    total, terms, steps = 0.0, [], 0
    while not ts.last():
        ts = env.step(action)
        total += ts.reward
        terms.append(dict(env.task.last_terms))
        steps += 1
    return total, steps, terms, ts


@pytest.mark.parametrize("name", sorted(tasks.TASKS))
def test_mujoco_tip_equals_forward_kinematics(name):
    model = scene.build_model(tasks.get_spec(name))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    n = tasks.get_spec(name).links  # the arm family: tests/suite/test_arm_family.py
    for q in rng.uniform(-np.pi, np.pi, size=(50, n)):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        tip = data.site("tip").xpos[:2]
        np.testing.assert_allclose(tip, kinematics.tip_position(q), atol=1e-9)
        joints = [data.body(f"link{i}").xpos[:2] for i in range(1, n + 1)]
        np.testing.assert_allclose(joints, kinematics.joint_positions(q)[:n], atol=1e-9)


def test_start_tip_is_0_5():
    env = suite.load("viapoint", seed=0)
    ts = env.reset()
    np.testing.assert_allclose(ts.observation["tip"], [0.0, 5.0], atol=1e-12)
    np.testing.assert_allclose(ts.observation["joint_angles"], START)
    np.testing.assert_allclose(kinematics.tip_position(START), [0.0, 5.0], atol=1e-12)


def test_keyframe_matches_start_posture():
    model = scene.build_model(tasks.get_spec("viapoint"))
    np.testing.assert_allclose(model.key("start").qpos, START, atol=1e-9)


@pytest.mark.parametrize(
    "name, expected",
    [
        # -1e4 * (|(0,5)-(1,1)|^2 + |(0,5)-(5,0)|^2) = -1e4 * (17 + 50)
        ("viapoint", -1e4 * (1.0**2 + 4.0**2 + 5.0**2 + 5.0**2)),
        # -1e4 * |(0,5)-(2,-0.9)|^2 = -1e4 * (4 + 5.9^2)
        ("hole", -1e4 * (2.0**2 + 5.9**2)),
    ],
)
def test_return_at_start_posture_is_the_hand_computed_value(name, expected):
    total, steps, terms, _ = run_constant(suite.load(name), START)
    assert steps == EPISODE_STEPS
    # the arm does not move: no acceleration cost, no collision
    assert all(t["acceleration"] == 0.0 and t["collision"] == 0.0 for t in terms)
    assert total == pytest.approx(expected, rel=1e-12)


def test_folding_onto_itself_pays_the_penalty_and_ends_the_episode():
    spec = tasks.get_spec("viapoint")
    folded = np.array([np.pi / 2, 2.9, 2.9, 0.0, 0.0])  # link 3 swings back onto link 1
    total, steps, terms, ts = run_constant(suite.load("viapoint"), folded)
    assert steps < EPISODE_STEPS
    assert ts.last() and ts.discount == 0.0
    assert terms[-1]["collision"] <= -spec.collision_penalty
    assert all(t["collision"] == 0.0 for t in terms[:-1])
    # it did not pay less than the start posture's distance costs minus the penalty
    assert total < -spec.collision_penalty


def test_hole_floor_contact_ends_the_episode():
    spec = tasks.get_spec("hole")
    # swing the stretched arm down onto the floor (y < 0 on the right of the base)
    total, steps, terms, ts = run_constant(suite.load("hole"), np.array([-0.3, 0, 0, 0, 0]))
    assert steps < EPISODE_STEPS and ts.discount == 0.0
    assert terms[-1]["collision"] <= -spec.collision_penalty


def test_reward_terms_sum_to_the_reward():
    env = suite.load("viapoint", seed=1)
    ts = env.reset()
    rng = np.random.default_rng(1)
    action = START.copy()
    while not ts.last():
        action = action + rng.normal(0, 0.01, 5)
        ts = env.step(action)
        assert ts.reward == pytest.approx(sum(env.task.last_terms.values()), abs=1e-12)
        assert set(env.task.last_terms) == {"distance", "acceleration", "collision"}


def test_same_seed_same_trajectory_with_noise():
    def trajectory(seed):
        env = suite.load("viapoint-noisy", seed=seed)
        ts, qs = env.reset(), []
        while not ts.last():
            ts = env.step(START + 0.3)
            qs.append(ts.observation["joint_angles"])
        return np.array(qs)

    np.testing.assert_array_equal(trajectory(3), trajectory(3))
    assert not np.array_equal(trajectory(3), trajectory(4))


def test_step_terms_broadcast_matches_scalar_calls():
    spec = tasks.get_spec("viapoint")
    rng = np.random.default_rng(2)
    tips, acc = rng.normal(size=(3, 200, 2)), rng.normal(size=(3, 200, 5))
    contact = rng.random((3, 200)) < 0.01
    steps = np.arange(1, 201)
    batched = step_terms(spec, steps, tips, acc, contact)
    for b, t in [(0, 99), (1, 199), (2, 5)]:
        one = step_terms(spec, t + 1, tips[b, t], acc[b, t], contact[b, t])
        for k in one:
            assert batched[k][b, t] == one[k]


def test_tracking_of_a_smooth_movement():
    """The PD actuators follow a 2 s minimum-jerk movement closely (see models/arm.xml)."""
    model = scene.build_model(tasks.get_spec("viapoint"))
    data = mujoco.MjData(model)
    s = np.arange(1, EPISODE_STEPS + 1) / EPISODE_STEPS
    profile = 10 * s**3 - 15 * s**4 + 6 * s**5
    for delta in ([-1, 0.5, -0.5, 0.5, -0.5], [-1.5, 1, 1, -1, 1]):
        scene.start_state(model, data, tasks.get_spec("viapoint").start_posture)
        desired = START + profile[:, None] * np.asarray(delta)
        errors = []
        for target in desired:
            data.ctrl[:] = target
            mujoco.mj_step(model, data)
            errors.append(np.abs(data.qpos - target).max())
        assert max(errors) < 0.03
        for _ in range(30):
            mujoco.mj_step(model, data)
        assert np.abs(data.qpos - desired[-1]).max() < 1e-3


@pytest.mark.parametrize("name", sorted(tasks.TASKS))
def test_touched_elements_are_named_and_two_cameras(name):
    model = scene.build_model(tasks.get_spec(name))
    for i in range(1, tasks.get_spec(name).links + 1):
        for kind, element in (
            ("body", f"link{i}"),
            ("joint", f"joint{i}"),
            ("geom", f"link{i}_geom"),
            ("actuator", f"act{i}"),
        ):
            assert (
                mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), element)
                >= 0
            ), (kind, element)
    assert model.site("tip").id >= 0
    for k in range(1, len(tasks.get_spec(name).waypoints) + 1):
        site = model.site(f"target{k}")
        assert model.site_size[site.id][0] > 0
    for sensor in tasks.get_spec(name).contact_sensors:
        assert model.sensor(sensor).id >= 0
    names = [model.camera(i).name for i in range(model.ncam)]
    assert model.ncam >= 2 and "top" in names and all(names)
    # every geom has a name; sites never collide by construction
    assert all(model.geom(i).name for i in range(model.ngeom))


def test_top_camera_frames_the_whole_workspace():
    model = scene.build_model(tasks.get_spec("viapoint"))
    cam = model.camera("top")
    half_extent = cam.pos[2] * np.tan(np.deg2rad(model.cam_fovy[cam.id] / 2))
    assert half_extent > 5.2  # the arm reaches 5 m; capsule radius 0.05


def test_unknown_task_names_the_close_match():
    with pytest.raises(ValueError, match="did you mean 'viapoint'"):
        suite.load("viapont")


@pytest.mark.parametrize(
    "action, message",
    [(np.zeros(4), r"action: expected shape \(5,\)"), ([0, 0, np.nan, 0, 0], "finite")],
)
def test_bad_actions_are_refused(action, message):
    env = suite.load("viapoint")
    env.reset()
    with pytest.raises(ValueError, match=message):
        env.step(action)
