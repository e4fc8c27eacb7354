"""What defines a reaching task: targets, weights, penalty, scene, and the reward formula.

Every task is an MJCF scene (``models/<task>.xml``, which includes the arm) plus one
:class:`ReachingSpec` holding all of its constants. The reward of one control step is
computed by :func:`step_terms`, written with numpy broadcasting so that the dm_control
task (one step at a time) and the batched objective (all episodes and steps at once)
evaluate the same formula.

Reward of control step t (t = 1..T, after the physics has advanced t steps):

* ``distance``: for each waypoint k with ``step_k == t``: ``-w_k * ||tip_t - target_k||^2``.
* ``acceleration``: ``-w_acc * sum_j ((qvel_t,j - qvel_t-1,j) / dt)^2`` with qvel_0 = 0
  (the arm starts at rest), a small smoothness cost paid every step.
* ``collision``: at the first step whose state has a penalised contact, the episode ends
  and pays ``-(penalty + sum_{k: step_k > t} w_k ||tip_t - target_k||^2)``: the fixed
  penalty plus the distance costs of the waypoints it will never reach, measured from
  the posture where it stopped. Without that second part a collision early in the episode
  could cost less than a movement that misses a late waypoint by a lot.

The three terms sum to the step's reward; the return is the sum over the executed steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
CONTROL_TIMESTEP = 0.01  # seconds per control step (issue 2)
EPISODE_STEPS = 200  # control steps per episode: 2 s
START_POSTURE = (np.pi / 2, 0.0, 0.0, 0.0, 0.0)  # q0: stretched arm along +y, tip (0, 5)
MAX_JOINT_SPEED = 1e3  # rad/s beyond which an episode counts as diverged (tracking stays < 100)
UNSTABLE_RETURN = -1e8  # return of an episode whose physics diverged (worse than any collision)


@dataclass(frozen=True)
class Waypoint:
    """The tip should be at ``target`` (x, y) after ``step`` control steps."""

    step: int
    target: tuple[float, float]
    weight: float


@dataclass(frozen=True)
class ReachingSpec:
    """All constants of one reaching task."""

    name: str
    description: str
    scene: str  # file name in models/
    waypoints: tuple[Waypoint, ...]
    acceleration_weight: float
    collision_penalty: float
    contact_sensors: tuple[str, ...]  # names of the "found" contact sensors that end an episode
    action_noise_std: float = 0.0  # std (rad) of Gaussian noise added to every control
    success_tolerance: float = 0.01  # metres: tip within this of every waypoint = solved
    control_timestep: float = CONTROL_TIMESTEP  # seconds per control step = physics step
    episode_steps: int = EPISODE_STEPS  # control steps per episode
    start_posture: tuple[float, ...] = START_POSTURE  # joint angles at rest at step 0
    scene_edits: dict = field(default_factory=dict)  # element name -> attributes to set
    instance: int = 1  # the instance number (suite.tasks.instances); 1 = the task as published
    links: int = 5  # links of the arm (suite.tasks.arm: 5 m in all); len(start_posture)
    basis: int = 5  # DMP basis functions per joint: the policy has links * basis weights

    @property
    def scene_path(self) -> Path:
        return MODELS_DIR / self.scene


def step_terms(
    spec: ReachingSpec,
    step: np.ndarray | int,
    tip: np.ndarray,
    acceleration: np.ndarray,
    contact: np.ndarray | bool,
) -> dict[str, np.ndarray]:
    """Reward terms of control step(s) ``step`` (1-based), broadcast over leading axes.

    Args:
        spec: the task.
        step: control step index t, an int or an integer array broadcastable to ``tip[..., 0]``.
        tip: tip position after the step, shape ``(..., 2)``.
        acceleration: joint accelerations ``(qvel_t - qvel_t-1) / dt``, shape ``(..., n)``.
        contact: whether the state after the step has a penalised contact, shape ``(...)``.
            It counts as the collision of the episode only where it is the first one:
            callers pass ``False`` for steps after the first contact (they are not executed).

    Returns:
        ``{"distance", "acceleration", "collision"}`` arrays of shape ``(...)``.
    """
    step = np.asarray(step)
    tip = np.asarray(tip, dtype=np.float64)
    contact = np.asarray(contact, dtype=bool)
    distance = np.zeros(tip.shape[:-1])
    remaining = np.zeros(tip.shape[:-1])
    for wp in spec.waypoints:
        offset = tip - np.asarray(wp.target)
        cost = wp.weight * np.einsum("...i,...i->...", offset, offset)
        distance = distance - np.where(step == wp.step, cost, 0.0)
        remaining = remaining + np.where(step < wp.step, cost, 0.0)
    acceleration = np.asarray(acceleration, dtype=np.float64)
    accel = -spec.acceleration_weight * np.einsum("...i,...i->...", acceleration, acceleration)
    collision = -np.where(contact, spec.collision_penalty + remaining, 0.0)
    return {"distance": distance, "acceleration": accel, "collision": collision}


def waypoint_errors(spec: ReachingSpec, tips: np.ndarray, end_step: np.ndarray) -> np.ndarray:
    """Tip distance (metres) to each waypoint at its step; inf where the episode ended first.

    Args:
        tips: tip positions after steps 1..T, shape ``(B, T, 2)``.
        end_step: the last executed step of each episode (T, or the collision step), ``(B,)``.

    Returns:
        ``(B, n_waypoints)``; a task counts as solved where all are within
        ``spec.success_tolerance`` and the episode did not collide.
    """
    end_step = np.asarray(end_step)
    errors = []
    for wp in spec.waypoints:
        error = np.linalg.norm(tips[:, wp.step - 1] - np.asarray(wp.target), axis=-1)
        errors.append(np.where(wp.step <= end_step, error, np.inf))
    return np.stack(errors, axis=-1)
