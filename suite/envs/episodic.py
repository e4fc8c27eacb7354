"""``reach/<Task>-DMP-v0``: one whole DMP episode per ``step(theta)`` (black-box episodic).

The habit of fancy_gym's movement-primitive environments: the action is the policy's
parameter vector (the DMP weights, ``suite.objective(task).dim`` numbers), one ``step``
runs the whole 200-step episode through the batched objective (``obj(thetas)``, on
``mujoco.rollout``) and returns the episode's return as the reward, with
``terminated=True``; stepping again runs another episode (no reset needed).  The
observation is the task's context: the start posture's joint angles and tip position,
the same for every episode.

Noisy tasks: ``reset(seed=s)`` starts the objective's noise stream from ``s``, so the
returns of the following steps equal ``suite.objective(task, seed=s)`` called on the same
parameters in the same order, exactly.  ``env.unwrapped.objective`` is that objective, for
batches.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

import suite
from suite.errors import as_finite_array, seed_value


class DMPEpisodeEnv(gymnasium.Env):
    """A reaching task as a one-step episodic Gymnasium environment over DMP weights.

    Args:
        task: ``viapoint``, ``hole`` or ``viapoint-noisy``.
        seed: seeds the noise of noisy tasks until a ``reset(seed=...)``.
        objective_options: ``nthread``, ``learn_goal``, ``start`` of
            :class:`suite.objectives.reaching.ReachingObjective`.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, task: str, seed: int | None = None, **objective_options: Any) -> None:
        self.task = task
        self._options = objective_options
        self.objective = suite.objective(task, seed=seed, **objective_options)
        dim = int(self.objective.dim)
        self.action_space = spaces.Box(-np.inf, np.inf, (dim,), np.float64)
        start = suite.load(task).reset().observation
        self._context = np.concatenate([start["joint_angles"], start["tip"]]).astype(np.float64)
        self.observation_space = spaces.Box(-np.inf, np.inf, self._context.shape, np.float64)

    @property
    def initial_mean(self) -> np.ndarray:
        """Where the suite starts its searches (the objective's ``initial_mean``)."""
        return self.objective.initial_mean

    @property
    def initial_sigma(self) -> float:
        return self.objective.initial_sigma

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seed = seed_value(seed)
        super().reset(seed=seed)
        if seed is not None and self.objective.noisy:
            self.objective.close()
            self.objective = suite.objective(self.task, seed=seed, **self._options)
        return self._context.copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        theta = as_finite_array(action, "action", (self.objective.dim,))
        episode_return = float(self.objective(theta[None])[0])
        return self._context.copy(), episode_return, True, False, {}

    def close(self) -> None:
        self.objective.close()
