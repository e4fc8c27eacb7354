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

Arms of other sizes (:mod:`suite.tasks.arm`): their inverse kinematics starts from the
5-link arm's solutions from the same guesses, resampled onto their links
(:func:`suite.kinematics.resample_posture`: the same curve, the tip on the target), then
polished on their own links; random guesses of 20 joints end curled onto themselves. A
5-link posture may fold a joint by up to pi (MuJoCo excludes adjacent links from contact,
so two 1 m links lying on each other do not count); resampled, such a fold is a real
self-contact of the shorter links, so the check tries the next guess (hole instance 3:
the accepted 5-link posture bends joint 4 by 3.01 rad).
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
        self.links = kinematics.family_link_lengths(self.model.nq)  # the scene's arm (5 m)

    def collides(self, q: np.ndarray) -> bool:
        """Whether the posture ``q`` has a penalised contact."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q
        mujoco.mj_forward(self.model, self.data)
        return any(self.data.sensordata[adr] > 0 for adr in self.contacts)


def target_posture(checker: PostureChecker, target: tuple[float, float],
                   first: np.ndarray | None = None) -> np.ndarray | None:
    """A collision-free posture with the tip at ``target``, or None if none was found.

    ``first``: a starting posture tried before the fixed list (the arm family tries the
    5-link arm's posture resampled onto its links first: the same curve, so the same
    clearance; random guesses of 20 joints mostly end curled onto themselves)."""
    target = np.asarray(target, dtype=np.float64)
    rng = np.random.default_rng(GUESS_SEED)
    n = checker.model.nq
    if n == 5:
        guesses = [np.array([np.pi / 2, *np.zeros(n - 1)])]
        guesses += list(rng.uniform(-np.pi, np.pi, (GUESSES, n)))
    else:  # the 5-link arm's solutions resampled onto the n links (module doc)
        guesses = [np.array([np.pi / 2, *np.zeros(4)])]
        guesses += list(rng.uniform(-np.pi, np.pi, (GUESSES, 5)))
    if first is not None:  # as it is if it is on the target (a resampled exact solution)
        q = np.asarray(first, dtype=np.float64)
        error = np.linalg.norm(kinematics.tip_position(q, checker.links) - target)
        if error <= TIP_TOLERANCE and not checker.collides(q):
            return q
    modes = [True, False] if target[1] < 0 else [False]
    for tip_down in modes:
        for guess in guesses:
            if guess.size == n:
                q = _solve(target, guess, checker.links, tip_down)
            else:
                five = _solve(target, guess, kinematics.LINK_LENGTHS, tip_down)
                q = kinematics.resample_posture(five, n)
                if n % 5:  # resampled onto a multiple of 5 links it is exact: no polish
                    q = _solve(target, q, checker.links, tip_down)
            q = (q + np.pi) % (2 * np.pi) - np.pi  # the actuators' ctrlrange is [-pi, pi]
            error = np.linalg.norm(kinematics.tip_position(q, checker.links) - target)
            if error <= TIP_TOLERANCE and not checker.collides(q):
                return q
    return None


def waypoint_postures(spec: ReachingSpec,
                      first: list[np.ndarray] | None = None) -> list[np.ndarray] | None:
    """A collision-free IK posture for every waypoint of ``spec``, or None if one has none
    (``first[k]``: a starting posture to try first for waypoint k)."""
    checker = PostureChecker(spec)
    out = []
    for k, wp in enumerate(spec.waypoints):
        q = target_posture(checker, wp.target, None if first is None else first[k])
        if q is None:
            return None
        out.append(q)
    return out


__all__ = ["PostureChecker", "target_posture", "waypoint_postures"]
