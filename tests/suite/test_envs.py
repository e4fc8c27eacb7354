"""Gymnasium environments: env_checker on every one, returns equal to the objective's."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="gymnasium is an optional extra (reach-bench[gym])")
pytest.importorskip("shimmy", reason="shimmy is part of the optional extra reach-bench[gym]")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import suite  # noqa: E402
import suite.envs  # noqa: E402


# joint velocities, tip positions and DMP weights have no bounds: env_checker only warns
@pytest.mark.filterwarnings("ignore:.*Box (observation|action) space (minimum|maximum)")
@pytest.mark.filterwarnings("ignore:.*we recommend using a symmetric and normalized space")
@pytest.mark.parametrize("env_id", suite.envs.ENV_IDS)
def test_env_checker_passes(env_id):
    env = gym.make(env_id)
    try:
        check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


def test_ids_and_registration_is_idempotent():
    assert set(suite.envs.ENV_IDS) == {
        "reach/ViaPoint-v0", "reach/Hole-v0", "reach/ViaPoint-Noisy-v0",
        "reach/ViaPoint-DMP-v0", "reach/Hole-DMP-v0", "reach/ViaPoint-Noisy-DMP-v0",
    }  # fmt: skip
    suite.envs.register()
    env = gym.make("suite.envs:reach/Hole-DMP-v0")  # gymnasium's module-prefix form
    assert env.unwrapped.task == "hole"
    env.close()


def thetas(dim, n=4, seed=0):
    return 0.5 * np.random.default_rng(seed).standard_normal((n, dim))


@pytest.mark.parametrize("task", ["viapoint", "hole"])
def test_dmp_env_returns_equal_the_objective_exactly(task):
    env = gym.make(suite.envs.dmp_env_id(task))
    obj = suite.objective(task)
    X = obj.initial_mean + obj.initial_sigma * thetas(obj.dim)
    env.reset(seed=0)
    rewards = []
    for x in X:
        obs, reward, terminated, truncated, _ = env.step(x)
        assert terminated and not truncated and env.observation_space.contains(obs)
        rewards.append(reward)
    assert np.array_equal(np.array(rewards), obj(X))
    assert np.array_equal(env.unwrapped.initial_mean, obj.initial_mean)
    env.close()


def test_noisy_dmp_env_equals_the_objective_with_the_same_seed():
    env = gym.make("reach/ViaPoint-Noisy-DMP-v0")
    X = thetas(env.action_space.shape[0], seed=1)
    env.reset(seed=7)
    rewards = [env.step(x)[1] for x in X]
    obj = suite.objective("viapoint-noisy", seed=7)
    assert rewards == [float(obj(x[None])[0]) for x in X]
    env.reset(seed=7)
    assert [env.step(x)[1] for x in X] == rewards  # the same seed again: the same returns
    env.reset(seed=8)
    assert [env.step(x)[1] for x in X] != rewards
    env.close()


@pytest.mark.parametrize("task", ["viapoint", "hole"])
def test_step_env_gives_the_objective_return_and_its_terms(task):
    """The DMP's set-points stepped one by one: the objective's return (1e-9, as dm_control)."""
    env = gym.make(suite.envs.step_env_id(task))
    obj = suite.objective(task)
    X = obj.initial_mean + obj.initial_sigma * thetas(obj.dim, n=2, seed=2)
    for x, expected in zip(X, obj(X), strict=True):
        obs, info = env.reset(seed=0)
        assert info["terms"] == {}
        total, steps = 0.0, 0
        for action in obj.controls(x[None])[0]:
            obs, reward, terminated, truncated, info = env.step(action)
            assert set(info["terms"]) == {"distance", "acceleration", "collision"}
            assert sum(info["terms"].values()) == pytest.approx(reward, rel=1e-12, abs=1e-12)
            total += reward
            steps += 1
            if terminated or truncated:
                break
        assert truncated or terminated
        assert total == pytest.approx(float(expected), rel=1e-9)
    env.close()


def test_noisy_step_env_is_reproducible_from_the_seed():
    env = gym.make("reach/ViaPoint-Noisy-v0")

    def episode(seed):
        env.reset(seed=seed)
        return [env.step(np.full(5, 0.3))[1] for _ in range(20)]

    assert episode(3) == episode(3)
    assert episode(3) != episode(4)
    env.close()


def test_bad_action_is_one_clear_error():
    env = gym.make("reach/ViaPoint-DMP-v0")
    env.reset()
    with pytest.raises(ValueError, match=r"action: expected shape \(25,\), got \(3,\)"):
        env.unwrapped.step(np.zeros(3))
    env.close()
