"""The dm_control step path under any in-spec actions, and unstable episodes (issue 11).

Every registered task is stepped with random set-points inside ``action_spec()`` (uniform
per step, bang-bang at the limits, and random targets held for several steps) without a
``PhysicsError`` and with bounded joint speeds. An episode whose physics does diverge (a
deliberately broken model) ends with the batched objective's ``UNSTABLE_RETURN`` on both
paths.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest

import suite
from suite import objectives
from suite.objectives.reaching import ReachingObjective
from suite.tasks import TASKS, task


def _actions(kind: str, rng: np.random.Generator, lo, hi, steps: int) -> np.ndarray:
    if kind == "uniform":
        return rng.uniform(lo, hi, (steps, len(lo)))
    if kind == "bang-bang":
        return np.where(rng.random((steps, len(lo))) < 0.5, lo, hi)
    hold = int(rng.integers(2, 30))  # "held": random targets held for `hold` steps
    targets = rng.uniform(lo, hi, (steps // hold + 1, len(lo)))
    return np.repeat(targets, hold, axis=0)[:steps]


def _episode(env, actions) -> tuple[float, float, bool]:
    """(return, largest joint speed, whether the task called it unstable)."""
    ts = env.reset()
    total, top = 0.0, 0.0
    for action in actions:
        ts = env.step(action)
        total += ts.reward
        top = max(top, float(np.abs(ts.observation["joint_velocities"]).max()))
        if ts.last():
            break
    return total, top, env.task.unstable


@pytest.mark.parametrize("name", sorted(TASKS))
@pytest.mark.parametrize("kind", ["uniform", "bang-bang", "held"])
def test_random_in_spec_actions_never_destabilise_the_arm(name, kind):
    env = suite.load(name, seed=0)
    spec = env.action_spec()
    # a seed of its own per case, the same in every process (hash() of a str is salted per
    # process: the cases were drawn anew on every run)
    rng = np.random.default_rng(zlib.crc32(f"{name}/{kind}".encode()))
    for _ in range(15):
        actions = _actions(kind, rng, spec.minimum, spec.maximum, 200)
        total, top, unstable = _episode(env, actions)
        assert not unstable and np.isfinite(total)
        assert top < 0.2 * task.MAX_JOINT_SPEED


def test_action_spec_is_named_after_the_actuators():
    env = suite.load("viapoint")
    spec = env.action_spec()
    model = env.physics.model
    assert spec.name.split("\t") == [model.id2name(i, "actuator") for i in range(model.nu)]
    assert spec.name.split("\t") == [f"act{i}" for i in range(1, 6)]
    np.testing.assert_allclose(spec.minimum, -np.pi, rtol=1e-8)


def test_unstable_constants_are_the_objectives():
    assert task.UNSTABLE_RETURN == objectives.UNSTABLE_RETURN
    from suite.objectives import reaching

    assert task.MAX_JOINT_SPEED == reaching.MAX_JOINT_SPEED


def _break(model) -> None:
    """Position gains far too stiff for the integrator, without the force limit."""
    model.actuator_gainprm[:, 0] = 1e9
    model.actuator_biasprm[:, 1] = -1e9
    model.actuator_forcelimited[:] = 0


def test_a_diverging_episode_ends_with_the_objectives_unstable_return():
    with ReachingObjective("viapoint", nthread=1) as obj:
        _break(obj.model)
        thetas = np.zeros((2, obj.dim))
        thetas[1] = 1.0  # moves, and diverges; theta 0 holds still
        batched = obj(thetas)
        controls = obj.controls(thetas)
    assert batched[1] == objectives.UNSTABLE_RETURN
    env = suite.load("viapoint")
    _break(env.physics.model)
    still, _, unstable0 = _episode(env, controls[0])
    assert not unstable0 and still == pytest.approx(batched[0], rel=1e-12)
    ts = env.reset()
    total, steps = 0.0, 0
    while not ts.last():
        ts = env.step(controls[1][steps])
        total += ts.reward
        steps += 1
        assert ts.reward == pytest.approx(sum(env.task.last_terms.values()), rel=1e-12)
    assert env.task.unstable and ts.discount == 0.0 and steps < 200
    assert total == pytest.approx(objectives.UNSTABLE_RETURN, rel=1e-12)
    assert env.task.last_terms["unstable"] < 0
