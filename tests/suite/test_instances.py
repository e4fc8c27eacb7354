"""Task instances (issue 19): instance 1 is the published task, the others are drawn,
reproducible and reachable."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from threadpoolctl import threadpool_info

import suite
from suite import kinematics, tasks
from suite.errors import ReachError
from suite.tasks import hole, instances, scene, viapoint
from suite.tasks.reachability import waypoint_postures

OFFERED = range(1, 16)  # the instances the docs measure and the main job draws from

# returns of a fixed batch (rng 7, objective seed 3) on the code before instances existed
# (commit 7e84ec1), as float.hex, recorded with OpenBLAS's SkylakeX kernels: instance 1 must
# give them bit for bit there. Elsewhere the hole's start (a least-squares imitation, LAPACK)
# may differ in its last bits (3.0e-10 relative on Haswell kernels), as every number does
# across CPUs (docs/results/main-job.md,
# "What repeats").
RECORDED_KERNELS = "SkylakeX"
BEFORE_INSTANCES = {
    "viapoint": ["-0x1.2b0c4bb88375dp+18", "-0x1.3436744d473b9p+19", "-0x1.3078c5f13e687p+19",
                 "-0x1.71f04924fc054p+19"],
    "viapoint-noisy": ["-0x1.2e5fbdaf9cc1cp+18", "-0x1.348bd800a34f1p+19",
                       "-0x1.30bc44b626966p+19", "-0x1.730e3833ef9dep+19"],
    "hole": ["-0x1.2696dbfa4e627p+14", "-0x1.249cc20c2fe94p+14", "-0x1.5dffd7d4e6838p+13",
             "-0x1.d9eb8a19c85bdp+13"],
}


@pytest.mark.parametrize("name", sorted(BEFORE_INSTANCES))
def test_instance_1_gives_the_returns_of_the_task_before_instances_bit_for_bit(name):
    rng = np.random.default_rng(7)
    obj = suite.objective(name, seed=3, instance=1)
    X = obj.initial_mean + obj.initial_sigma * rng.standard_normal((4, obj.dim))
    got = obj(X)
    if all(i.get("architecture") == RECORDED_KERNELS for i in threadpool_info()
           if i.get("user_api") == "blas"):
        assert [float(v).hex() for v in got] == BEFORE_INSTANCES[name]
    else:
        # measured on OpenBLAS's Haswell kernels (AMD EPYC): hole within 3.0e-10
        np.testing.assert_allclose(got, [float.fromhex(v) for v in BEFORE_INSTANCES[name]],
                                   rtol=1e-9)


def test_instance_1_holds_the_published_constants():
    via = tasks.get_spec("viapoint", 1)
    assert [(w.step, w.target) for w in via.waypoints] == [(100, (1.0, 1.0)), (200, (5.0, 0.0))]
    hole = tasks.get_spec("hole", 1)
    assert hole.waypoints[0].target == (2.0, -0.9)
    assert hole.scene_edits["hole_bottom"] == {"pos": [2.0, -1.75, 0.0],
                                               "size": [0.125, 0.75, 0.1]}


@pytest.mark.parametrize("name", ["viapoint", "hole"])
def test_instances_are_reproducible_distinct_and_inside_their_ranges(name):
    specs = [tasks.get_spec(name, k) for k in OFFERED]
    assert [s.instance for s in specs] == list(OFFERED)
    targets = [tuple(w.target for w in s.waypoints) for s in specs]
    assert len(set(targets)) == len(targets)  # every instance is another problem
    instances._drawn.cache_clear()  # drawn afresh from the instance number alone
    assert tasks.get_spec(name, 7) == specs[6]
    for s in specs[1:]:
        if name == "viapoint":
            for wp, (radius, angle) in zip(s.waypoints, [
                    (viapoint.VIA_RADIUS, viapoint.VIA_ANGLE),
                    (viapoint.GOAL_RADIUS, viapoint.GOAL_ANGLE)], strict=True):
                r = math.hypot(*wp.target)
                a = math.degrees(math.atan2(wp.target[1], wp.target[0]))
                assert radius[0] - 1e-3 <= r <= radius[1] + 1e-3
                assert angle[0] - 0.1 <= a <= angle[1] + 0.1
        else:
            x, y = s.waypoints[0].target
            width = 2 * s.scene_edits["hole_bottom"]["size"][0]
            assert hole.DRAWN_X[0] <= x <= hole.DRAWN_X[1]
            assert hole.DRAWN_WIDTH[0] <= width <= hole.DRAWN_WIDTH[1] + 1e-9
            assert hole.DRAWN_DEPTH[0] <= -(y - 0.1) <= hole.DRAWN_DEPTH[1] + 1e-9


@pytest.mark.parametrize("name", ["viapoint", "hole"])
def test_every_offered_instance_has_a_collision_free_posture_at_each_target(name):
    """Checked in the dm_control environment of the instance, independently of the IK
    module's own contact test: the tip site sits on each target and no contact sensor fires."""
    for k in OFFERED:
        spec = tasks.get_spec(name, k)
        postures = waypoint_postures(spec)
        assert postures is not None, f"instance {k}"
        env = tasks.load(name, instance=k)
        physics = env.physics
        for q, wp in zip(postures, spec.waypoints, strict=True):
            np.testing.assert_allclose(kinematics.tip_position(q), wp.target, atol=1e-6)
            with physics.reset_context():
                physics.data.qpos[:] = q
            np.testing.assert_allclose(physics.named.data.site_xpos["tip"][:2], wp.target,
                                       atol=1e-6)
            for sensor in spec.contact_sensors:
                assert physics.named.data.sensordata[sensor][0] == 0, (k, sensor)
            # the target site of the scene shows this instance's target
        model = scene.build_model(spec)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        for i, wp in enumerate(spec.waypoints, start=1):
            np.testing.assert_allclose(data.site(f"target{i}").xpos[:2], wp.target)


def test_every_offered_hole_instance_starts_from_a_collision_free_demonstration():
    for k in OFFERED:
        obj = suite.objective("hole", instance=k, nthread=1)
        ev = obj.evaluate(obj.initial_mean[None])
        assert np.isfinite(ev.errors[0]), f"instance {k}: the imitation collides"
        assert 0.2 < ev.errors[0] < 0.35  # 30 cm short of the target, as instance 1
        obj.close()


def test_noisy_viapoint_shares_the_instances_of_viapoint():
    for k in (1, 2, 9):
        plain, noisy = tasks.get_spec("viapoint", k), tasks.get_spec("viapoint-noisy", k)
        assert plain.waypoints == noisy.waypoints
        assert noisy.action_noise_std > 0 == plain.action_noise_std


@pytest.mark.parametrize("bad", [0, -1, 1.5, "2", True, instances.MAX_INSTANCE + 1])
def test_bad_instances_are_refused_naming_the_argument(bad):
    with pytest.raises(ReachError, match="instance"):
        suite.objective("viapoint", instance=bad)
    with pytest.raises(ReachError, match="instance"):
        suite.objective("sphere-3", instance=bad)


def test_test_function_instances_move_the_optimum():
    base = suite.objective("rosenbrock-6")
    assert np.all(base.shift == 0)
    for k in (2, 3):
        obj = suite.objective("rosenbrock-6", instance=k)
        assert obj.f((obj.shift + 1.0)[None])[0] == 0.0  # Rosenbrock's optimum is at ones
        assert base.f((obj.shift + 1.0)[None])[0] > 0.0
        assert np.all(np.abs(obj.shift) <= 1.0)
    assert not np.array_equal(suite.objective("sphere-4", instance=2).shift,
                              suite.objective("sphere-4", instance=3).shift)
