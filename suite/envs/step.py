"""``reach/<Task>-v0``: one control step of the dm_control task per ``step``.

The conversion is shimmy's ``DmControlCompatibilityV0`` (observation and action spaces
from the task's ``observation_spec``/``action_spec``: a ``Dict`` of ``joint_angles``,
``joint_velocities``, ``tip`` and ``time``; the five desired joint positions in the
actuators' ``ctrlrange``; ``terminated`` at a collision, ``truncated`` after 200 steps).
This class adds the step's reward terms (``ReachingTask.last_terms`` of
:class:`suite.tasks.task.ReachingTask`; they sum to the reward) to ``info["terms"]`` and
builds the environment from a task name.
``reset(seed=...)`` reseeds the task's random state, which draws the actuation noise of
``viapoint-noisy``.

Checked here, as the rest of the suite checks its input (issue 23): the action must be
five finite real numbers (a complex one lost its imaginary part with a ComplexWarning),
and a ``step`` after the episode ended (collision or the 200th step) is refused with
:class:`EpisodeEnded` until ``reset()``: dm_env would start a new episode silently,
returning reward 0 and the start observation, under gymnasium's ``TimeLimit`` that keeps
reporting ``truncated=True``.
"""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium
import numpy as np
from gymnasium.utils import EzPickle

import suite
from suite.errors import ReachError, as_finite_array, seed_value

with warnings.catch_warnings():
    # shimmy imports gymnasium's on-screen MuJoCo viewer, whose glfw warns without a display
    warnings.filterwarnings("ignore", message=r".*DISPLAY", module="glfw")
    from shimmy.dm_control_compatibility import DmControlCompatibilityV0


class EpisodeEnded(ReachError, gymnasium.error.ResetNeeded):
    """``step`` after the episode ended; a ValueError (the suite's bad input) and gymnasium's
    ``ResetNeeded`` (what its order check raises for a step before the first reset)."""


class ReachingEnv(DmControlCompatibilityV0):
    """A reaching task as a Gymnasium environment, one control step per ``step``.

    Args:
        task: ``viapoint``, ``hole`` or ``viapoint-noisy``.
        seed: seeds the task's random state (the noise of noisy tasks) until a
            ``reset(seed=...)``.
        render_mode: ``rgb_array`` (off-screen through EGL), ``depth_array`` or None.
        render_kwargs: ``width``, ``height``, ``camera_id`` for dm_control's ``render``.
    """

    def __init__(
        self,
        task: str,
        seed: int | None = None,
        render_mode: str | None = None,
        render_kwargs: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(suite.load(task, seed=seed_value(seed)), render_mode, render_kwargs)
        EzPickle.__init__(self, task, seed, render_mode, render_kwargs)
        self.task = task
        self._closed = False
        self._ended: str | None = None  # why the episode ended, until the next reset
        self._steps = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, info = super().reset(seed=seed_value(seed), options=options)
        self._ended, self._steps = None, 0
        return obs, {**info, "terms": {}}

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if self._ended is not None:
            raise EpisodeEnded(f"step: the episode ended ({self._ended}); call reset() "
                               "before the next step")
        action = as_finite_array(action, "action", self.action_space.shape)
        obs, reward, terminated, truncated, info = super().step(action)
        self._steps += 1
        if terminated or truncated:
            self._ended = (f"terminated at step {self._steps}: a collision" if terminated
                           else f"truncated after step {self._steps}")
        terms = dict(self._env.task.last_terms)
        return obs, float(reward), terminated, truncated, {**info, "terms": terms}

    def close(self) -> None:
        if not self._closed:  # shimmy frees the physics: only once
            self._closed = True
            super().close()
