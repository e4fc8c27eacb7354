"""The dm_control task for every reaching scene (``base.Task`` + ``control.Environment``).

The action is the desired joint positions of the control step (one per link) (the position
actuators' set-points), bounded by the actuators' ``ctrlrange``; the action spec is named
after the actuators, tab-separated, as in dm_control's composer. An action of the wrong
shape or with NaN/inf is refused with a ``ValueError``. The task reports the reward terms
of the last step in :attr:`ReachingTask.last_terms` (they sum to the step's reward) and
ends the episode, with discount 0, at the first penalised contact.

Unstable physics is treated as the batched objective treats it
(:mod:`suite.objectives.reaching`): a step after which the state is non-finite, a joint
is faster than :data:`MAX_JOINT_SPEED`, or MuJoCo flagged a divergence (and reset the
state) ends the episode with discount 0, and that step's reward (the term ``unstable``)
makes the episode's return :data:`UNSTABLE_RETURN`. dm_control's ``PhysicsError`` is not
raised for these: a learning loop sees a very bad, finished episode instead of a crash.
"""

from __future__ import annotations

import collections
import contextlib
from collections.abc import Iterator

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from suite.errors import ReachError
from suite.tasks import scene
from suite.tasks.spec import (
    MAX_JOINT_SPEED,
    UNSTABLE_RETURN,
    ReachingSpec,
    step_terms,
)

# the same numbers as suite.objectives.reaching (a test holds them equal)

_DIVERGENCE_WARNINGS = tuple(
    int(w) for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
                     mujoco.mjtWarning.mjWARN_BADQPOS)
)


class ArmPhysics(dm_mujoco.Physics):
    """dm_control physics of an arm scene with named accessors.

    MuJoCo's divergence warnings set :attr:`diverged` instead of raising dm_control's
    ``PhysicsError``; the task turns them into an unstable episode.
    """

    diverged = False

    def _divergence_count(self) -> int:
        return sum(int(self.data.warning[w].number) for w in _DIVERGENCE_WARNINGS)

    @contextlib.contextmanager
    def check_invalid_state(self) -> Iterator[None]:
        """Record (in :attr:`diverged`) whether MuJoCo flagged a divergence meanwhile."""
        before = self._divergence_count()
        yield
        if self._divergence_count() > before:
            self.diverged = True

    def unstable(self) -> bool:
        """Whether the physics diverged: MuJoCo's warning, a non-finite or too fast state."""
        qpos, qvel = self.data.qpos, self.data.qvel
        return bool(
            self.diverged
            or not (np.all(np.isfinite(qpos)) and np.all(np.isfinite(qvel)))
            or np.any(np.abs(qvel) > MAX_JOINT_SPEED)
        )

    def _joints(self) -> list[str]:
        return list(scene.arm_joints(self.model.nu))  # one position actuator per joint

    def joint_angles(self) -> np.ndarray:
        return self.named.data.qpos[self._joints()].copy()

    def joint_velocities(self) -> np.ndarray:
        return self.named.data.qvel[self._joints()].copy()

    def tip_position(self) -> np.ndarray:
        """Tip (x, y) from MuJoCo's site frame."""
        return self.named.data.site_xpos[scene.TIP_SITE][:2].copy()


class ReachingTask(base.Task):
    """One reaching task defined by a :class:`ReachingSpec`."""

    def __init__(self, spec: ReachingSpec, random=None):
        super().__init__(random=random)
        self.spec = spec
        self.last_terms: dict[str, float] = {}
        self._step = 0
        self._n = spec.links
        self._prev_qvel = np.zeros(self._n)
        self._collided = False
        self._noise = np.zeros((spec.episode_steps, self._n))
        self._contact_adr: list[int] | None = None
        self._return = 0.0  # sum of this episode's rewards so far
        self._unstable = False
        self._stepping = False  # set by before_step: base.Task also calls after_step at reset

    @property
    def unstable(self) -> bool:
        """Whether this episode ended because its physics diverged."""
        return self._unstable

    # -- episode -------------------------------------------------------------------------
    def initialize_episode(self, physics: ArmPhysics) -> None:
        scene.start_state(physics.model.ptr, physics.data.ptr, self.spec.start_posture)
        self._contact_adr = scene.contact_sensor_slices(
            physics.model.ptr, self.spec.contact_sensors
        )
        self._step = 0
        self._prev_qvel = np.zeros(self._n)
        self._collided = False
        self._return = 0.0
        self._unstable = False
        physics.diverged = False
        self.last_terms = {}
        if self.spec.action_noise_std > 0:
            shape = (self.spec.episode_steps, self._n)
            self._noise = self.random.normal(0.0, self.spec.action_noise_std, shape)
        super().initialize_episode(physics)

    def action_spec(self, physics: ArmPhysics) -> specs.BoundedArray:
        """The actuators' ctrlrange, named after the actuators (tab-separated)."""
        spec = dm_mujoco.action_spec(physics)
        model = physics.model
        names = [model.id2name(i, "actuator") or str(i) for i in range(model.nu)]
        return specs.BoundedArray(shape=spec.shape, dtype=spec.dtype, minimum=spec.minimum,
                                  maximum=spec.maximum, name="\t".join(names))

    def before_step(self, action, physics: ArmPhysics) -> None:
        try:
            action = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ReachError(f"action: expected {self._n} numbers, got {action!r}") from exc
        if action.shape != (self._n,):
            raise ReachError(
                f"action: expected shape ({self._n},) (desired joint positions), got "
                f"{action.shape}"
            )
        if not np.all(np.isfinite(action)):
            raise ReachError(f"action: expected finite joint positions, got {action.tolist()}")
        physics.set_control(action + self._noise[min(self._step, self.spec.episode_steps - 1)])
        self._stepping = True

    def after_step(self, physics: ArmPhysics) -> None:
        super().after_step(physics)
        if not self._stepping:
            return
        self._stepping = False
        self._step += 1
        qvel = physics.joint_velocities()
        acceleration = (qvel - self._prev_qvel) / self.spec.control_timestep
        self._prev_qvel = qvel
        if physics.unstable():
            self._end_unstable()
            return
        contact = any(physics.data.sensordata[a] > 0 for a in self._contact_adr)
        terms = step_terms(self.spec, self._step, physics.tip_position(), acceleration, contact)
        self.last_terms = {k: float(v) for k, v in terms.items()}
        self._return += sum(self.last_terms.values())
        self._collided = contact

    def _end_unstable(self) -> None:
        """End the episode with the return :data:`UNSTABLE_RETURN`, as the objective does."""
        self.last_terms = {"distance": 0.0, "acceleration": 0.0, "collision": 0.0,
                           "unstable": UNSTABLE_RETURN - self._return}
        self._return = UNSTABLE_RETURN
        self._unstable = True

    # -- what the agent sees -------------------------------------------------------------
    def get_observation(self, physics: ArmPhysics) -> collections.OrderedDict:
        return collections.OrderedDict(
            joint_angles=physics.joint_angles(),
            joint_velocities=physics.joint_velocities(),
            tip=physics.tip_position(),
            time=np.array([physics.data.time]),
        )

    def get_reward(self, physics: ArmPhysics) -> float:
        return float(sum(self.last_terms.values()))

    def get_termination(self, physics: ArmPhysics) -> float | None:
        return 0.0 if self._collided or self._unstable else None


def make_environment(spec: ReachingSpec, seed: int | None = None) -> control.Environment:
    """A ``control.Environment`` of 200 control steps of 0.01 s for ``spec``."""
    physics = ArmPhysics.from_model(wrapper.MjModel(scene.build_model(spec)))
    task = ReachingTask(spec, random=seed)
    return control.Environment(
        physics,
        task,
        time_limit=spec.episode_steps * spec.control_timestep,
        control_timestep=spec.control_timestep,
    )
