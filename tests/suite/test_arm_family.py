"""The arm family (issue 20): 5 to 20 links of one 5 m arm, 5 or 10 basis functions per joint.

The 5-link, 5-basis member is the published task bit for bit; every size has the forward
kinematics of the hand formula, tracks smooth movements, keeps the contact sensor's
meaning, has every instance and a collision-free hole demonstration, and passes the
dm_control conformance checks of the 5-link tasks.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from threadpoolctl import threadpool_info

import suite
from suite import kinematics, tasks
from suite.errors import ReachError
from suite.tasks import arm, instances, scene
from suite.tasks.demonstrations import hole_demonstration
from suite.tasks.reachability import waypoint_postures
from suite.tasks.spec import EPISODE_STEPS

DATA = Path(__file__).parent / "data"
SIZES = [(5, 5), (5, 10), (10, 5), (10, 10), (20, 5), (20, 10)]
RECORDED_KERNELS = "SkylakeX"  # as tests/suite/test_instances.py


def member(base: str, links: int, basis: int = 5) -> str:
    return base if (links, basis) == (5, 5) else f"{base}-{links}x{basis}"


def hand_tip(q: np.ndarray, length: float) -> np.ndarray:
    """sum_k l (cos phi_k, sin phi_k), phi_k = q_1 + ... + q_k, written out as a loop."""
    x = y = phi = 0.0
    for angle in q:
        phi += angle
        x += length * math.cos(phi)
        y += length * math.sin(phi)
    return np.array([x, y])


# -- the published member ------------------------------------------------------------------
def test_the_5_link_arm_generated_from_the_template_is_the_file_itself():
    by_file = mujoco.MjModel.from_xml_path(str(arm.TEMPLATE))
    generated = mujoco.MjModel.from_xml_string(arm.arm_xml(5))
    compared = 0
    for name in dir(by_file):
        value = getattr(by_file, name, None)
        if name.startswith("_") or not isinstance(value, np.ndarray):
            continue
        assert np.array_equal(value, getattr(generated, name), equal_nan=True), name
        compared += 1
    assert compared > 100


def test_published_tasks_are_the_5x5_members_and_return_what_they_returned_before():
    """Fixed weight vectors (float.hex) and their returns recorded on the code before the
    arm family (commit 744ec16): viapoint and hole at instances 1-3, viapoint-noisy seed 5."""
    recorded = json.loads((DATA / "published_returns.json").read_text())
    exact = all(i.get("architecture") == RECORDED_KERNELS for i in threadpool_info()
                if i.get("user_api") == "blas")
    for key, rec in recorded.items():
        name, instance = key.split("/")
        spec = tasks.get_spec(name, int(instance))
        assert (spec.links, spec.basis) == (5, 5)
        obj = suite.objective(name, seed=5, instance=int(instance), nthread=1)
        thetas = np.array([[float.fromhex(v) for v in row] for row in rec["thetas"]])
        got = obj(thetas)
        if exact:
            assert [float(v).hex() for v in got] == rec["returns"], key
        else:
            np.testing.assert_allclose(got, [float.fromhex(v) for v in rec["returns"]],
                                       rtol=1e-10)
        obj.close()


def test_names_dimensions_and_the_start_of_the_search():
    assert "viapoint-5x5" not in tasks.TASKS  # the published name is the 5 x 5 member
    for base in ("viapoint", "viapoint-noisy", "hole"):
        for links, basis in SIZES:
            spec = tasks.TASKS[member(base, links, basis)]
            assert (spec.links, spec.basis) == (links, basis)
            assert spec.start_posture == (math.pi / 2,) + (0.0,) * (links - 1)
    for links, basis in SIZES:
        obj = suite.objective(member("viapoint", links, basis), nthread=1)
        assert obj.dim == links * basis
        assert obj.initial_sigma == arm.search_scale(links)
        goal = suite.objective(member("viapoint", links, basis), nthread=1, learn_goal=True)
        assert goal.dim == links * (basis + 1)
    assert arm.search_scale(5) == 1.0
    assert arm.search_scale(10) == pytest.approx(math.sqrt(55 / (0.25 * 385)))
    with pytest.raises(ValueError, match="did you mean 'viapoint-10x5'"):
        suite.objective("viapoint-10x6")


def test_search_scale_keeps_the_first_order_spread_of_the_tip():
    """sigma * |J| at the stretched start (J: the tip's Jacobian) equals the 5-link arm's."""
    def spread(links: int) -> float:
        q0 = np.array(arm.start_posture(links))
        eps = 1e-7
        jac = np.stack([(kinematics.tip_position(q0 + eps * e) - kinematics.tip_position(q0))
                        / eps for e in np.eye(links)], axis=1)
        return arm.search_scale(links) * np.linalg.norm(jac)

    for links in (10, 20):
        assert spread(links) == pytest.approx(spread(5), rel=1e-5)


# -- geometry and kinematics ---------------------------------------------------------------
@pytest.mark.parametrize("links", arm.LINKS)
def test_forward_kinematics_of_every_size_is_the_hand_formula_and_mujocos(links):
    model = scene.build_model(tasks.TASKS[member("hole", links)])
    data = mujoco.MjData(model)
    length = 5.0 / links
    rng = np.random.default_rng(links)
    for q in rng.uniform(-np.pi, np.pi, size=(30, links)):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        expected = hand_tip(q, length)
        np.testing.assert_allclose(data.site("tip").xpos[:2], expected, atol=1e-9)
        np.testing.assert_allclose(kinematics.tip_position(q), expected, atol=1e-12)
        joints = [data.body(f"link{i}").xpos[:2] for i in range(1, links + 1)]
        inner = [hand_tip(q[:i], length) for i in range(links)]
        np.testing.assert_allclose(joints, inner, atol=1e-9)
        np.testing.assert_allclose(kinematics.joint_positions(q)[:links], inner, atol=1e-12)


@pytest.mark.parametrize("links", arm.LINKS)
def test_geometry_and_servo_scale_with_the_link_length(links):
    model = scene.build_model(tasks.TASKS[member("viapoint", links)])
    length = 5.0 / links
    assert model.nq == model.nu == links
    geoms = [model.geom(f"link{i}_geom") for i in range(1, links + 1)]
    np.testing.assert_allclose([g.size[0] for g in geoms], 0.05)  # the arm's thickness
    np.testing.assert_allclose([g.size[1] for g in geoms], length / 2)  # half length
    np.testing.assert_allclose(model.body_mass[1:], length)  # 1 kg per metre: 5 kg in all
    np.testing.assert_allclose(model.dof_armature, length**3)  # m l^2
    # stiffness per unit length: kp l, damping l, force limit l are the 1 m links' values
    np.testing.assert_allclose(model.actuator_gainprm[:, 0] * length, 1e4)
    np.testing.assert_allclose(model.dof_damping * length, 200.0)
    np.testing.assert_allclose(model.actuator_forcerange * length, [[-8000, 8000]] * links)
    np.testing.assert_allclose(model.dof_damping / model.actuator_gainprm[:, 0], 0.02)
    np.testing.assert_allclose(model.actuator_ctrlrange, [[-np.pi, np.pi]] * links, rtol=1e-8)
    np.testing.assert_allclose(model.key("start").qpos, arm.start_posture(links))


def test_resampled_postures_are_the_same_curve():
    rng = np.random.default_rng(3)
    for q in rng.uniform(-1.5, 1.5, size=(10, 5)):
        for links in (10, 20):
            r = kinematics.resample_posture(q, links)
            points = kinematics.joint_positions(r)
            np.testing.assert_allclose(points[:: links // 5], kinematics.joint_positions(q),
                                       atol=1e-12)


@pytest.mark.parametrize("links", arm.LINKS)
def test_start_posture_has_no_contact_and_the_tip_at_0_5(links):
    for base in ("viapoint", "hole"):
        env = suite.load(member(base, links))
        ts = env.reset()
        np.testing.assert_allclose(ts.observation["tip"], [0.0, 5.0], atol=1e-12)
        for sensor in env.task.spec.contact_sensors:
            assert env.physics.named.data.sensordata[sensor][0] == 0
        assert env.physics.data.ncon == 0  # (link1 on its mount is excluded from contacts)
        assert ts.observation["joint_angles"].shape == (links,)


@pytest.mark.parametrize("links", arm.LINKS)
def test_self_contact_sensor_means_two_non_adjacent_links_touch(links):
    """On random postures the sensor fires exactly when MuJoCo has a contact between two
    links that are not parent and child; folding one joint back does fire it."""
    model = scene.build_model(tasks.TASKS[member("viapoint", links)])
    data = mujoco.MjData(model)
    adr = model.sensor_adr[model.sensor("self_contact").id]
    link_of = {model.geom(f"link{i}_geom").id: i for i in range(1, links + 1)}
    rng = np.random.default_rng(links)
    fired = 0
    for q in rng.uniform(-2.0, 2.0, size=(300, links)) * (5 / links) ** 0.5:
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        pairs = [(link_of[c.geom1], link_of[c.geom2]) for c in data.contact[: data.ncon]]
        assert all(abs(a - b) >= 2 for a, b in pairs)  # adjacent links never in contact
        assert (data.sensordata[adr] > 0) == bool(pairs)
        fired += bool(pairs)
    assert 0 < fired < 300
    # one joint folded by 178 degrees lays the links after it back onto those before it
    q = np.array(arm.start_posture(links))
    q[links // 2] = np.radians(178)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    assert data.sensordata[adr] > 0


# -- dynamics --------------------------------------------------------------------------------
@pytest.mark.parametrize("links", arm.LINKS)
def test_tracking_of_a_smooth_movement_at_every_size(links):
    """The 5-link test's 2 s minimum-jerk movements (tests/suite/test_tasks.py), resampled
    onto the n links (each 5-link joint's movement on the first of its links) and spread
    over all of them (each of the n/5 links bends by 5/n of it), followed within 0.03 rad
    at every step and settled to 1e-3 rad 0.3 s later. Measured, largest error: 0.0144,
    0.0150, 0.0144 rad at 5, 10, 20 links."""
    spec = tasks.TASKS[member("viapoint", links)]
    model = scene.build_model(spec)
    data = mujoco.MjData(model)
    start = np.array(spec.start_posture)
    s = np.arange(1, EPISODE_STEPS + 1) / EPISODE_STEPS
    profile = 10 * s**3 - 15 * s**4 + 6 * s**5
    k = links // 5
    for delta5 in ([-1, 0.5, -0.5, 0.5, -0.5], [-1.5, 1, 1, -1, 1]):
        d5 = np.asarray(delta5, dtype=np.float64)
        spread = np.repeat(d5, k) / k
        spread[0] += d5[0] * (k - 1) / k  # link 1's heading is the 5-link arm's
        for delta in (kinematics.resample_posture(d5, links), spread):
            scene.start_state(model, data, spec.start_posture)
            desired = start + profile[:, None] * delta
            errors = []
            for target in desired:
                data.ctrl[:] = target
                mujoco.mj_step(model, data)
                errors.append(np.abs(data.qpos - target).max())
            assert max(errors) < 0.03
            for _ in range(30):
                mujoco.mj_step(model, data)
            assert np.abs(data.qpos - desired[-1]).max() < 1e-3


@pytest.mark.parametrize("links", [10, 20])
def test_the_same_movement_moves_the_tip_as_the_5_link_arm(links):
    """The arms are one arm cut into more links: the 5-link hole imitation resampled onto n
    links (what ``hole-10x5`` and ``hole-20x5`` start from) ends with the tip within 2 mm
    of the 5-link arm's and strays at most 15 cm during the 1.2 s swing, where the tip
    moves at up to 6 m/s (measured: 1.5 and 0.8 mm at the end, 10.2 and 14.3 cm at step
    70). With the 5-link gains on every joint the 20-link arm hit the hole's wall."""
    five = suite.objective("hole", nthread=1)
    many = suite.objective(member("hole", links), nthread=1)
    gap = np.linalg.norm(five.episode(five.initial_mean).tip
                         - many.episode(many.initial_mean).tip, axis=1)
    assert gap[-1] < 0.002 and gap.max() < 0.15


# -- instances -------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("links", [10, 20])
def test_every_size_has_the_instances_of_the_5_link_task_and_reaches_them(links):
    """Same targets per instance number; a collision-free posture of the n-link arm at each
    waypoint, checked in the instance's own dm_control environment."""
    for base in ("viapoint", "hole"):
        for k in range(1, 16):
            five = tasks.get_spec(base, k)
            name = member(base, links)
            spec = tasks.get_spec(name, k)
            assert spec.waypoints == five.waypoints and spec.scene_edits == five.scene_edits
            assert spec.instance == k and tasks.get_spec(member(base, links, 10), k).waypoints \
                == five.waypoints
            postures = waypoint_postures(spec)
            assert postures is not None, (name, k)
            physics = tasks.load(name, instance=k).physics
            for q, wp in zip(postures, spec.waypoints, strict=True):
                assert q.shape == (links,)
                with physics.reset_context():
                    physics.data.qpos[:] = q
                np.testing.assert_allclose(physics.named.data.site_xpos["tip"][:2], wp.target,
                                           atol=1e-6)
                for sensor in spec.contact_sensors:
                    assert physics.named.data.sensordata[sensor][0] == 0, (name, k, sensor)


@pytest.mark.slow
@pytest.mark.parametrize("links, basis", [(10, 5), (10, 10), (20, 5), (20, 10)])
def test_hole_imitation_starts_collision_free_on_instances_1_to_5(links, basis):
    for k in range(1, 6):
        obj = suite.objective(member("hole", links, basis), instance=k, nthread=1)
        demo = hole_demonstration(obj.spec)
        assert demo.shape == (EPISODE_STEPS, links)
        episode = obj.episode(obj.initial_mean)
        assert episode.collision_step is None and not episode.unstable, (links, basis, k)
        assert 0.2 < episode.waypoint_errors[0] < 0.35  # short of the target, as 5 links
        obj.close()


# -- dm_control conformance ------------------------------------------------------------------
@pytest.mark.parametrize("links", [10, 20])
def test_action_spec_observation_and_reward_terms_at_every_size(links):
    env = suite.load(member("viapoint", links), seed=1)
    spec = env.action_spec()
    assert spec.shape == (links,)
    assert spec.name.split("\t") == [f"act{i}" for i in range(1, links + 1)]
    np.testing.assert_allclose(spec.minimum, -np.pi, rtol=1e-8)
    np.testing.assert_allclose(spec.maximum, np.pi, rtol=1e-8)
    obs_spec = env.observation_spec()
    assert obs_spec["joint_angles"].shape == obs_spec["joint_velocities"].shape == (links,)
    ts = env.reset()
    rng = np.random.default_rng(1)
    action = np.array(env.task.spec.start_posture)
    steps = 0
    while not ts.last():
        action = action + rng.normal(0, 0.01, links)
        ts = env.step(action)
        steps += 1
        assert ts.reward == pytest.approx(sum(env.task.last_terms.values()), abs=1e-12)
        assert set(env.task.last_terms) == {"distance", "acceleration", "collision"}
        assert ts.observation["joint_angles"].shape == (links,)
    assert steps == EPISODE_STEPS
    with pytest.raises(ValueError, match=rf"action: expected shape \({links},\)"):
        env.reset()
        env.step(np.zeros(5))


@pytest.mark.parametrize("links", [10, 20])
def test_held_start_posture_returns_the_hand_computed_value(links):
    """The tip stays at (0, 5): -1e4 (17 + 50) for the via-point task at every size."""
    env = suite.load(member("viapoint", links))
    ts = env.reset()
    total = 0.0
    while not ts.last():
        ts = env.step(np.array(env.task.spec.start_posture))
        total += ts.reward
    assert total == pytest.approx(-1e4 * (17 + 50), rel=1e-12)
    obj = suite.objective(member("viapoint", links, 10), nthread=1)
    assert obj(np.zeros((1, obj.dim)))[0] == pytest.approx(-1e4 * (17 + 50), rel=1e-12)


def test_bad_sizes_are_refused_naming_the_argument():
    with pytest.raises(ReachError, match="links"):
        arm.arm_xml(1)
    with pytest.raises(ReachError, match="basis"):
        arm.sized(tasks.get_spec("viapoint"), 10, 0)
    assert instances.FAMILY["hole-20x10"] == ("hole", 20, 10)


# -- the scaling preset ----------------------------------------------------------------------
@pytest.mark.slow
def test_scaling_preset_covers_the_family_on_held_out_instances():
    from suite.runner.presets import SCALING_MORE, SCALING_STRUCTURED, preset
    from suite.runner.sweep import check_runs

    runs = preset("scaling").runs()
    dims = {s.task: tasks.TASKS[s.task].links * tasks.TASKS[s.task].basis for s in runs}
    assert sorted(set(dims.values())) == [25, 50, 100, 200]
    assert {tasks.TASKS[t].name.split("-")[0] for t in dims} == {"viapoint", "hole"}
    assert all(s.instance >= 11 for s in runs)  # docs/instances.md: 11-30 are held out
    for d in (25, 50, 100, 200):
        names = {s.optimizer for s in runs if dims[s.task] == d}
        assert {"cmaes", "bobyqa"} | set(SCALING_STRUCTURED) <= names
        assert (set(SCALING_MORE) <= names) == (d <= 50)  # MORE's surrogate: d <= 50 only
        assert ("lq-cmaes" in names) == (d <= 50)
    check_runs(runs)
