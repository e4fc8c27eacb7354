"""Gymnasium environments of the reaching tasks (optional extra ``reach-bench[gym]``).

Two kinds, registered under the ``reach`` namespace for every task:

==============================  =================  =====================================
id                              task               one ``step``
==============================  =================  =====================================
``reach/ViaPoint-v0``           ``viapoint``       one control step (0.01 s) of the
``reach/Hole-v0``               ``hole``           dm_control task (:mod:`suite.envs.step`)
``reach/ViaPoint-Noisy-v0``     ``viapoint-noisy``
``reach/ViaPoint-DMP-v0``       ``viapoint``       one whole DMP episode of the batched
``reach/Hole-DMP-v0``           ``hole``           objective, ``step(theta)`` returns its
``reach/ViaPoint-Noisy-DMP-v0`` ``viapoint-noisy`` return (:mod:`suite.envs.episodic`)
==============================  =================  =====================================

Gymnasium 1.x registers third-party environments when their module is imported (it no
longer reads a ``gymnasium.envs`` entry-point group), so either of::

    import gymnasium as gym
    import suite.envs                      # registers (suite.envs.register() again is a no-op)
    env = gym.make("reach/ViaPoint-v0")

    env = gym.make("suite.envs:reach/ViaPoint-DMP-v0")   # gymnasium imports the module
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # one line instead of a traceback deep in an import chain
    raise ImportError(
        "suite.envs needs gymnasium, which is not installed (pip install reach-bench[gym])"
    ) from exc

from suite.tasks.spec import EPISODE_STEPS

NAMESPACE = "reach"

TASK_IDS: dict[str, str] = {
    "viapoint": "ViaPoint",
    "hole": "Hole",
    "viapoint-noisy": "ViaPoint-Noisy",
}
"""Task name -> the name part of its environment ids."""


def step_env_id(task: str) -> str:
    """``reach/<Name>-v0``: the control-step environment of ``task``."""
    return f"{NAMESPACE}/{TASK_IDS[task]}-v0"


def dmp_env_id(task: str) -> str:
    """``reach/<Name>-DMP-v0``: the episodic (one DMP episode per step) environment."""
    return f"{NAMESPACE}/{TASK_IDS[task]}-DMP-v0"


ENV_IDS: tuple[str, ...] = tuple(
    [step_env_id(t) for t in TASK_IDS] + [dmp_env_id(t) for t in TASK_IDS]
)


def register() -> None:
    """Register every environment with gymnasium (idempotent)."""
    for task in TASK_IDS:
        if step_env_id(task) not in gymnasium.registry:
            gymnasium.register(
                step_env_id(task),
                entry_point="suite.envs.step:ReachingEnv",
                kwargs={"task": task},
                max_episode_steps=EPISODE_STEPS,
            )
        if dmp_env_id(task) not in gymnasium.registry:
            gymnasium.register(
                dmp_env_id(task),
                entry_point="suite.envs.episodic:DMPEpisodeEnv",
                kwargs={"task": task},
            )


register()

__all__ = ["ENV_IDS", "NAMESPACE", "TASK_IDS", "dmp_env_id", "register", "step_env_id"]
