"""The batched episodic objective: DMP weights -> episode returns through ``mujoco.rollout``.

``obj(thetas)`` integrates the DMP for the whole batch (``dmp`` is linear in the weights:
the desired joint paths are one matrix product), runs every episode in
``mujoco.rollout`` on a persistent thread pool (no Python per step), and evaluates the
reward of all steps at once with :func:`suite.tasks.spec.step_terms`, the same formula the
dm_control task uses step by step. ``tests/suite/test_objective.py`` holds the two paths
together (returns within 1e-9 relative).

Timing of the readings. ``mujoco.rollout`` records ``sensordata`` computed at the start
of each ``mj_step`` (before integration), i.e. of the state *before* the step, while the
dm_control task reads the state *after* the step. The rollout therefore runs ``T + 1``
steps (the last control repeated) and uses sensor rows ``1..T``: those are the tip and
the contacts of the states after steps ``1..T``. States come from rollout's ``state``
output (after each step).

Unstable physics. An episode whose state becomes non-finite or whose joint speeds exceed
:data:`MAX_JOINT_SPEED` (no PD-tracked movement of this arm comes near it; MuJoCo's own
divergence handling resets the state, which shows up as such a jump) gets the return
:data:`UNSTABLE_RETURN`, finite and worse than any collision; the batch's other episodes
are unaffected. Parameter vectors whose desired paths overflow float64 get it too,
without being simulated.

Choices (documented defaults):

* ``initial_mean`` is zero weights (the DMP holds the start posture, goal = start) with
  ``initial_sigma`` 1.0: with the DMP's weight scale a unit weight shifts the joint's
  attractor by one radian gated by the phase (``dmp.core.DEFAULT_WEIGHT_SCALE``), so the
  first samples move joints by fractions of a radian to about a radian, the scale of the
  via-point task's solutions (CMA-ES from there reached 1 cm in about 4,500 episodes).
* tasks with a demonstration (:mod:`suite.tasks.demonstrations`: the hole task) start
  from its DMP imitation instead, with ``initial_sigma`` 0.1 (the hole leaves 7.5 cm of
  clearance on each side of the last link: wider samples nearly all collide);
  ``start="rest"`` forces the zero-weight start.
* with ``learn_goal=True`` one goal offset (radians) per joint follows the weights.
* the arm family (:mod:`suite.tasks.arm`): the DMP has ``spec.basis`` functions per joint
  of the ``spec.links``-link arm (d = links x basis), and the initial sigma is multiplied
  by :func:`~suite.tasks.arm.search_scale` (1 at 5 links, 0.756 at 10, 0.554 at 20), which
  keeps the spread of the first samples' tip at the 5-link arm's.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

import dmp
from suite.errors import ReachError, as_finite_array, boolean, bounded_int, seed_value
from suite.objectives.episode import Episode
from suite.objectives.evaluation import Evaluation
from suite.objectives.targets import TargetLadder, reaching_ladder
from suite.tasks import get_spec, scene
from suite.tasks.arm import search_scale
from suite.tasks.families import FAMILIES
from suite.tasks.ids import task_id
from suite.tasks.spec import MAX_JOINT_SPEED, UNSTABLE_RETURN, step_terms, waypoint_errors


@dataclass(frozen=True)
class Simulation:
    """Everything one batch of ``B`` episodes produced (steps 1..T; see the module doc).

    ``returns``, ``solved``, ``target_errors`` (largest waypoint error, inf on collision or
    divergence), ``end_step`` (1-based last executed step), ``collided`` and ``unstable``
    are ``(B,)``; ``waypoint_errors`` ``(B, n_waypoints)``; ``terms`` maps each reward term
    to ``(B, T)``; ``qpos``, ``qvel`` ``(B, T, nq)``; ``tip`` ``(B, T, 2)`` and ``tip0`` the
    tip at the start; ``controls`` ``(B, T, links)`` as sent (noise included).
    """

    returns: np.ndarray
    solved: np.ndarray
    waypoint_errors: np.ndarray
    target_errors: np.ndarray
    terms: dict[str, np.ndarray]
    end_step: np.ndarray
    collided: np.ndarray
    unstable: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    tip: np.ndarray
    tip0: np.ndarray
    controls: np.ndarray


def _state_slices(model: mujoco.MjModel) -> tuple[slice, slice]:
    """Where qpos and qvel sit in a FULLPHYSICS state vector (time, qpos, qvel, ...)."""
    size = mujoco.mj_stateSize
    t = size(model, mujoco.mjtState.mjSTATE_TIME)
    nq = size(model, mujoco.mjtState.mjSTATE_QPOS)
    nv = size(model, mujoco.mjtState.mjSTATE_QVEL)
    return slice(t, t + nq), slice(t + nq, t + nq + nv)


class ReachingObjective:
    """Black-box objective of a reaching task: ``(B, dim)`` DMP parameters -> ``(B,)`` returns.

    Args:
        task: a task name of :data:`suite.tasks.TASKS`.
        instance: the task's instance (:mod:`suite.tasks.instances`; 1: as published).
        seed: seeds the actuation noise of noisy tasks (one ``numpy`` Generator); every
            call draws fresh noise for each episode, so the same seed repeats the same
            sequence of returns. Ignored by noise-free tasks, which are deterministic.
        nthread: rollout threads; default all cores (``os.cpu_count()``).
        learn_goal: also learn the DMP goal (one more parameter per joint).
        start: ``"demonstration"`` (default: imitate the task's demonstration where it has
            one, else rest) or ``"rest"`` (zero weights, sigma 1).
    """

    def __init__(
        self,
        task: str,
        seed: int | None = None,
        instance: int = 1,
        nthread: int | None = None,
        learn_goal: bool = False,
        start: str = "demonstration",
    ) -> None:
        self.spec = get_spec(task, instance)
        self.name = task
        self.instance = self.spec.instance
        # checked, not converted: bool('no') is True, int(2.5) is 2 (issue 23)
        learn_goal = boolean(learn_goal, "learn_goal")
        seed = seed_value(seed)
        self.nthread = (bounded_int(nthread, "nthread", 1, 4096) if nthread is not None
                        else (os.cpu_count() or 1))
        self.dmp = dmp.arm_dmp(start=self.spec.start_posture, dt=self.spec.control_timestep,
                               n_steps=self.spec.episode_steps, learn_goal=bool(learn_goal),
                               n_basis=self.spec.basis)
        self._offset, self._gain = self.dmp.linear_map()  # pos = offset + gain @ theta
        self.model = scene.build_model(self.spec)
        self._data = [mujoco.MjData(self.model) for _ in range(self.nthread)]
        start_data = mujoco.MjData(self.model)
        scene.start_state(self.model, start_data, self.spec.start_posture)
        self._initial_state = np.empty(
            mujoco.mj_stateSize(self.model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        )
        mujoco.mj_getState(
            self.model, start_data, self._initial_state, mujoco.mjtState.mjSTATE_FULLPHYSICS
        )
        self._qpos, self._qvel = _state_slices(self.model)
        tip_adr = int(self.model.sensor_adr[self.model.sensor(scene.TIP_SENSOR).id])
        self._tip = slice(tip_adr, tip_adr + 2)
        self._contacts = scene.contact_sensor_slices(self.model, self.spec.contact_sensors)
        self._rng = np.random.default_rng(seed)
        self._roller: rollout.Rollout | None = None
        self.evaluations = 0
        if start not in ("demonstration", "rest"):
            raise ReachError(f"start: expected 'demonstration' or 'rest', got {start!r}")
        scale = search_scale(self.spec.links)  # 1.0 for the 5-link arm
        self._initial_mean, self._initial_sigma = np.zeros(self.dim), 1.0 * scale
        demonstrate = FAMILIES[task_id(task).base].demonstration
        if start == "demonstration" and demonstrate is not None:
            demo = demonstrate(self.spec)
            # with learn_goal, imitate() also sets the goal offsets to the demo's end posture
            self._initial_mean, self._initial_sigma = self.dmp.imitate(demo), 0.1 * scale

    # -- the objective interface ---------------------------------------------------------
    @property
    def dim(self) -> int:
        return self.dmp.n_params

    @property
    def initial_mean(self) -> np.ndarray:
        return self._initial_mean.copy()

    @property
    def initial_sigma(self) -> float:
        return self._initial_sigma

    @property
    def ladder(self) -> TargetLadder:
        """The task's target ladder (largest waypoint error, 30 cm ... 1 mm)."""
        return reaching_ladder(self.spec)

    @property
    def noisy(self) -> bool:
        return self.spec.action_noise_std > 0

    def __call__(self, thetas) -> np.ndarray:
        """Returns of a batch: ``thetas`` ``(B, dim)`` -> ``(B,)``, higher is better."""
        thetas = as_finite_array(thetas, "thetas", (None, self.dim))
        return self._simulate(thetas).returns

    def evaluate(self, thetas) -> Evaluation:
        """Returns, target errors and solved flags of a batch (see :class:`Evaluation`).

        The error of an episode is its largest waypoint error in metres, ``inf`` if it
        collided or diverged; solved means within ``spec.success_tolerance`` (1 cm), the
        headline of :attr:`ladder`.
        """
        thetas = as_finite_array(thetas, "thetas", (None, self.dim))
        sim = self._simulate(thetas)
        return Evaluation(sim.returns, sim.target_errors, sim.solved)

    def episode(self, theta) -> Episode:
        """One episode in full (per-step terms, joint and tip paths, collision step)."""
        theta = as_finite_array(theta, "theta", (self.dim,))
        sim = self._simulate(theta[None])
        n = int(sim.end_step[0])
        terms = {k: v[0, :n].copy() for k, v in sim.terms.items()}
        qpos = np.vstack([self._initial_state[self._qpos], sim.qpos[0, :n]])
        qvel = np.vstack([self._initial_state[self._qvel], sim.qvel[0, :n]])
        tip = np.vstack([sim.tip0, sim.tip[0, :n]])
        return Episode(
            task=self.name,
            theta=theta.copy(),
            controls=sim.controls[0, :n].copy(),
            qpos=qpos,
            qvel=qvel,
            tip=tip,
            terms=terms,
            collision_step=n if bool(sim.collided[0]) else None,
            unstable=bool(sim.unstable[0]),
            waypoint_errors=sim.waypoint_errors[0],
            success_tolerance=self.spec.success_tolerance,
            episode_return=float(sim.returns[0]),
        )

    def controls(self, thetas: np.ndarray) -> np.ndarray:
        """Desired joint positions ``(B, T, links)`` of steps 1..T for validated ``thetas``."""
        with np.errstate(over="ignore", invalid="ignore"):
            return self._offset[None] + np.einsum("tjp,bp->btj", self._gain, thetas)

    # -- the simulation ------------------------------------------------------------------
    def _pool(self) -> rollout.Rollout:
        if self._roller is None:
            self._roller = rollout.Rollout(nthread=self.nthread)
        return self._roller

    def close(self) -> None:
        """Stop the rollout threads (also done when the object is collected)."""
        if self._roller is not None:
            self._roller.close()
            self._roller = None

    def __enter__(self) -> ReachingObjective:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass

    def _simulate(self, thetas: np.ndarray) -> Simulation:
        B, T = thetas.shape[0], self.spec.episode_steps
        controls = self.controls(thetas)
        if self.noisy:
            controls = controls + self._rng.normal(0.0, self.spec.action_noise_std, controls.shape)
        finite = np.all(np.isfinite(controls), axis=(1, 2))
        safe_controls = np.where(finite[:, None, None], controls, self._offset[None])
        # T + 1 steps: sensor row k holds the readings of the state after step k (see module doc)
        ctrl = np.concatenate([safe_controls, safe_controls[:, -1:]], axis=1)
        state, sensordata = self._pool().rollout(
            self.model,
            self._data,
            self._initial_state[None],  # rollout broadcasts a batch of one
            ctrl,
            nstep=T + 1,
        )
        qpos = state[:, :T, self._qpos]
        qvel = state[:, :T, self._qvel]
        tip = sensordata[:, 1:, self._tip]
        contact = np.zeros((B, T), dtype=bool)
        for adr in self._contacts:
            contact |= sensordata[:, 1:, adr] > 0
        # the first contact ends the episode: steps after it are not executed
        collided = contact.any(axis=1)
        first = np.where(collided, contact.argmax(axis=1) + 1, T)  # 1-based end step
        steps = np.arange(1, T + 1)
        executed = steps[None, :] <= first[:, None]
        with np.errstate(invalid="ignore", over="ignore"):
            # diverged at an executed step (as the step path sees it; later steps never run)
            bad = ~np.all(np.isfinite(state[:, :T]), axis=2)
            bad |= np.any(np.abs(qvel) > MAX_JOINT_SPEED, axis=2)
            unstable = ~finite | np.any(bad & executed, axis=1)
        prev_qvel = np.concatenate([np.zeros((B, 1, qvel.shape[2])), qvel[:, :-1]], axis=1)
        acceleration = (qvel - prev_qvel) / self.spec.control_timestep
        with np.errstate(invalid="ignore", over="ignore"):
            terms = step_terms(
                self.spec,
                steps[None, :],
                tip,
                acceleration,
                contact & (steps[None, :] == first[:, None]),
            )
        terms = {k: np.where(executed & ~unstable[:, None], v, 0.0) for k, v in terms.items()}
        returns = sum(terms.values()).sum(axis=1)
        returns = np.where(unstable, UNSTABLE_RETURN, returns)
        errors = waypoint_errors(self.spec, tip, first)
        solved = ~collided & ~unstable & np.all(errors <= self.spec.success_tolerance, axis=1)
        self.evaluations += B
        target_errors = np.where(collided | unstable, np.inf, errors.max(axis=1))
        return Simulation(
            returns=returns, solved=solved, waypoint_errors=errors, target_errors=target_errors,
            terms=terms, end_step=first, collided=collided, unstable=unstable, qpos=qpos,
            qvel=qvel, tip=tip, tip0=sensordata[0, 0, self._tip], controls=controls,
        )
