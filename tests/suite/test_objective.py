"""The batched episodic objective (issue 3)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from suite import tasks
from suite.objectives import UNSTABLE_RETURN
from suite.objectives.reaching import ReachingObjective
from suite.tasks.spec import EPISODE_STEPS


@pytest.fixture(scope="module")
def viapoint():
    with ReachingObjective("viapoint", nthread=2) as obj:
        yield obj


def dm_control_return(task: str, controls: np.ndarray, seed=None) -> tuple[float, int]:
    """The return of ``controls`` (T, 5) stepped through the dm_control Environment.

    The controls are sent as they are: for a noisy task they already carry the episode's
    noise, so the environment adds none (its own stream differs from the objective's).
    """
    spec = dataclasses.replace(tasks.get_spec(task), action_noise_std=0.0)
    env = tasks.make_environment(spec, seed=seed)
    ts = env.reset()
    total, steps = 0.0, 0
    for action in controls:
        ts = env.step(action)
        total += ts.reward
        steps += 1
        if ts.last():
            break
    return total, steps


@pytest.mark.parametrize("task", sorted(tasks.TASKS))
def test_batched_objective_equals_dm_control_step_path(task):
    with ReachingObjective(task, nthread=2) as obj:
        rng = np.random.default_rng(7)
        # small and large weights: some episodes collide, some do not (checked below)
        thetas = np.vstack([rng.normal(0.0, 0.5, (6, obj.dim)), rng.normal(0.0, 4.0, (6, obj.dim))])
        returns = obj(thetas)
        collisions = 0
        for b in range(len(thetas)):
            episode = obj.episode(thetas[b])  # noisy tasks: fresh noise, in episode.controls
            expected, steps = dm_control_return(task, episode.controls)
            assert episode.episode_return == pytest.approx(expected, rel=1e-9)
            if not obj.noisy:
                assert returns[b] == episode.episode_return
            assert episode.n_steps == steps
            collisions += episode.collision_step is not None
        assert 0 < collisions < len(thetas)


def test_zero_weights_hold_the_start_posture(viapoint):
    episode = viapoint.episode(np.zeros(viapoint.dim))
    np.testing.assert_allclose(episode.tip[-1], [0.0, 5.0], atol=1e-9)
    assert episode.episode_return == pytest.approx(-1e4 * (17 + 50), rel=1e-12)


def test_episode_terms_sum_to_the_return_and_paths_have_the_right_shape(viapoint):
    theta = np.random.default_rng(3).normal(size=viapoint.dim)
    episode = viapoint.episode(theta)
    assert episode.rewards.sum() == pytest.approx(episode.episode_return, rel=1e-12)
    n = episode.n_steps
    assert episode.qpos.shape == (n + 1, 5) and episode.tip.shape == (n + 1, 2)
    assert episode.episode_return == viapoint(theta[None])[0]


def test_same_theta_same_return_regardless_of_batch_and_threads(viapoint):
    thetas = np.random.default_rng(4).normal(size=(9, viapoint.dim))
    with ReachingObjective("viapoint", nthread=1) as single:
        one_thread = single(thetas)
    np.testing.assert_array_equal(viapoint(thetas), one_thread)
    np.testing.assert_array_equal(viapoint(thetas[3:4])[0], one_thread[3])


def test_noisy_variant_differs_between_seeds_and_repeats_within_one():
    thetas = np.random.default_rng(5).normal(size=(4, 25))

    def sequence(seed):
        with ReachingObjective("viapoint-noisy", seed=seed, nthread=1) as obj:
            return np.concatenate([obj(thetas), obj(thetas)])

    first, again, other = sequence(1), sequence(1), sequence(2)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)
    assert not np.array_equal(first[:4], first[4:])  # fresh noise per episode


def test_huge_weights_give_finite_returns_and_leave_the_batch_alone(viapoint):
    rng = np.random.default_rng(6)
    thetas = rng.normal(size=(4, viapoint.dim))
    reference = viapoint(thetas)
    thetas_bad = thetas.copy()
    thetas_bad[1] = np.finfo(float).max / 2  # set-points beyond any joint range
    thetas_bad[2] = -1e12
    returns = viapoint(thetas_bad)
    assert np.all(np.isfinite(returns)) and np.all(returns >= UNSTABLE_RETURN)
    np.testing.assert_array_equal(returns[[0, 3]], reference[[0, 3]])


def test_diverging_physics_gets_the_documented_penalty_only_where_it_diverges():
    with ReachingObjective("viapoint", nthread=1) as obj:
        # position gains far too stiff for the explicit part of the integrator
        obj.model.actuator_gainprm[:, 0] = 1e9
        obj.model.actuator_biasprm[:, 1] = -1e9
        obj.model.actuator_forcelimited[:] = 0  # the arm's force limit would keep it stable
        thetas = np.zeros((3, obj.dim))
        thetas[1] = 1.0  # only this episode moves, and diverges
        ev = obj.evaluate(thetas)
        returns = ev.returns
        assert returns[1] == UNSTABLE_RETURN and not ev.solved[1] and ev.errors[1] == np.inf
        np.testing.assert_allclose(returns[[0, 2]], -1e4 * (17 + 50), rtol=1e-12)
        assert obj.episode(thetas[1]).unstable


@pytest.mark.parametrize(
    "thetas, message",
    [
        (np.zeros((3, 24)), r"thetas: expected shape \(N, 25\), got \(3, 24\)"),
        (np.zeros(25), r"thetas: expected shape \(N, 25\), got \(25,\)"),
        (np.full((2, 25), np.nan), "thetas: expected finite values"),
        (np.full((2, 25), np.inf), "thetas: expected finite values"),
    ],
)
def test_bad_thetas_are_refused(viapoint, thetas, message):
    with pytest.raises(ValueError, match=message):
        viapoint(thetas)


def test_learn_goal_adds_five_parameters_and_moves_the_end_posture():
    with ReachingObjective("viapoint", nthread=1, learn_goal=True) as obj:
        assert obj.dim == 30
        theta = np.zeros(30)
        theta[25] = -np.pi / 2  # goal of joint 1 at 0: the arm stretched along +x
        episode = obj.episode(theta)
        # the DMP reaches its goal by T; the PD actuators lag a few mrad (x 5 m of arm)
        np.testing.assert_allclose(episode.tip[-1], [5.0, 0.0], atol=0.05)


def test_evaluate_flags_solved_episodes_from_the_waypoint_errors(viapoint):
    thetas = np.random.default_rng(8).normal(size=(5, viapoint.dim))
    ev = viapoint.evaluate(thetas)
    for b in range(5):
        episode = viapoint.episode(thetas[b])
        assert ev.solved[b] == episode.success
        assert ev.returns[b] == episode.episode_return
        # the target error: the largest waypoint error, inf once the episode collided
        want = np.inf if episode.collision_step else episode.waypoint_errors.max()
        assert ev.errors[b] == want
    assert EPISODE_STEPS == 200


def test_hole_starts_from_a_collision_free_imitation_of_its_demonstration():
    with ReachingObjective("hole", nthread=1) as obj:
        assert obj.initial_sigma == 0.1
        episode = obj.episode(obj.initial_mean)
        assert episode.collision_step is None
        # into the hole: the tip is below the floor, within the hole's width, at the end
        assert episode.tip[-1, 1] < -0.3 and abs(episode.tip[-1, 0] - 2.0) < 0.125
        # but not solved: the optimisers have work to do
        assert not episode.success
    with ReachingObjective("hole", nthread=1, start="rest") as obj:
        np.testing.assert_array_equal(obj.initial_mean, np.zeros(25))
        assert obj.initial_sigma == 1.0
