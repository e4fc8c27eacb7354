"""Is a task instance solvable? A collision-free posture of the arm at each of its waypoints.

A drawn instance (:mod:`suite.tasks.instances`) is offered only if, for every waypoint,
inverse kinematics finds joint angles that put the tip on the target while the posture
has no penalised contact in the task's own compiled scene (the contact sensors that end
an episode, read after ``mj_forward``). This is necessary, not sufficient, for a
movement to exist (the path between the postures may still collide); that the offered
instances are solvable in practice is measured: ``docs/instances.md``.

The inverse kinematics is a least-squares solve of the tip residual (``scipy``'s
trust-region reflective method, which takes the under-determined 2-by-n system) from a
fixed list of starting postures: seeded random ones, and for targets below the floor
line ``y = 0`` ones with the last link held vertical, the only way into a hole.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.optimize import least_squares

from suite import kinematics
from suite.tasks import scene
from suite.tasks.spec import ReachingSpec

TIP_TOLERANCE = 1e-6  # metres: the IK solution must put the tip this close to the target
GUESSES = 48  # random starting postures per waypoint (seeded: the check is deterministic)
GUESS_SEED = 20261216


def _solve(target: np.ndarray, guess: np.ndarray, links: np.ndarray,
           tip_down: bool) -> np.ndarray:
    def residual(q: np.ndarray) -> np.ndarray:
        r = kinematics.tip_position(q, links) - target
        if tip_down:  # last link along -y: absolute angle -pi/2
            heading = q.sum()
            r = np.concatenate([r, [np.cos(heading), np.sin(heading) + 1.0]])
        return r

    return least_squares(residual, guess, method="trf", xtol=1e-14, ftol=1e-14,
                         gtol=1e-14).x


class PostureChecker:
    """Contacts of the task's scene at a posture (kinematics only, no dynamics)."""

    def __init__(self, spec: ReachingSpec) -> None:
        self.model = scene.build_model(spec)
        self.data = mujoco.MjData(self.model)
        self.contacts = scene.contact_sensor_slices(self.model, spec.contact_sensors)
        self.links = np.ones(self.model.nq)  # link lengths of the arm in the scene (1 m each)

    def collides(self, q: np.ndarray) -> bool:
        """Whether the posture ``q`` has a penalised contact."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q
        mujoco.mj_forward(self.model, self.data)
        return any(self.data.sensordata[adr] > 0 for adr in self.contacts)


def target_posture(checker: PostureChecker, target: tuple[float, float]) -> np.ndarray | None:
    """A collision-free posture with the tip at ``target``, or None if none was found."""
    target = np.asarray(target, dtype=np.float64)
    rng = np.random.default_rng(GUESS_SEED)
    n = checker.model.nq
    guesses = [np.array([np.pi / 2, *np.zeros(n - 1)])]
    guesses += list(rng.uniform(-np.pi, np.pi, (GUESSES, n)))
    modes = [True, False] if target[1] < 0 else [False]
    for tip_down in modes:
        for guess in guesses:
            q = _solve(target, guess, checker.links, tip_down)
            q = (q + np.pi) % (2 * np.pi) - np.pi  # the actuators' ctrlrange is [-pi, pi]
            error = np.linalg.norm(kinematics.tip_position(q, checker.links) - target)
            if error <= TIP_TOLERANCE and not checker.collides(q):
                return q
    return None


def waypoint_postures(spec: ReachingSpec) -> list[np.ndarray] | None:
    """A collision-free IK posture for every waypoint of ``spec``, or None if one has none."""
    checker = PostureChecker(spec)
    out = []
    for wp in spec.waypoints:
        q = target_posture(checker, wp.target)
        if q is None:
            return None
        out.append(q)
    return out


__all__ = ["PostureChecker", "target_posture", "waypoint_postures"]
