"""Scripted demonstrations that start a search by imitation (thesis section 4.3).

The hole task is a needle's eye: from the start posture almost every random movement
hits the floor, and a search from zero weights stalls on the collision penalty (CMA-ES
from zero weights, sigma 1: no success in 6,000 episodes; its best episodes touched
the floor 10 cm from the target). Robot-learning practice is to start from a
demonstration, as the thesis does for its reaching tasks; the demonstration here is
scripted and deliberately imperfect, so that the optimisers still have work to do:

1. 0-1.2 s: a minimum-jerk joint-space swing from the start posture to a posture with the
   tip 0.6 m above the hole's centre and the last link pointing straight down;
2. 1.2-1.85 s: a vertical descent of the tip into the hole, solved by inverse kinematics
   at every step (last link kept vertical), that stops :data:`SHORTFALL` (0.3 m) above
   the target, then held.

The DMP's least-squares imitation of it (5 basis functions per joint) enters the hole
without a collision and ends 28 cm from the target (return about -794). Measured from
there with sigma 0.1 and 1,500 episodes (seeds 0 and 1): random search did not solve it;
CMA-ES solved it after 481 and 949 episodes. A demonstration that went all the way down
(3.5 cm short) let random search solve the task in about 200 episodes: no benchmark.

The arm family (:mod:`suite.tasks.arm`): the demonstration of the ``n``-link arm is the
5-link one resampled onto its links (:func:`suite.kinematics.resample_posture`): every
5-link joint angle on the first of the ``n / 5`` short links that make up that 1 m link,
zeros on the others, so that the curve of the arm, and with it "the last link vertical
down the hole", is the 5-link demonstration's (at 20 links the last four links point
down). Inverse kinematics of the ``n`` links with only the last short link vertical let
the links above it lean into the walls, and its imitation at 20 links touched the hole's
wall (the tip link, 2 mm deep, at step 145). The imitation of a resampled path is the
5-link imitation on the first joint of each group and zero on the others, so every size
with 5 basis functions starts from the 5-link arm's movement; checked
(tests/suite/test_arm_family.py): the imitation's first episode is collision-free on
instances 1-5 of the hole at 10 and 20 links, with 5 and 10 basis functions.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.optimize import least_squares

from suite import kinematics
from suite.kinematics import resample_posture
from suite.tasks import hole
from suite.tasks.spec import EPISODE_STEPS, START_POSTURE, ReachingSpec

ABOVE_HOLE = 0.6  # m above the floor where the descent starts
SWING_STEPS = 120
DESCENT_STEPS = 65
SHORTFALL = 0.3  # m: the demonstrated descent stops this far above the target


def _minimum_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _ik_tip_down(tip: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """Joint angles with the tip at ``tip`` and the last link pointing along -y."""

    def residual(q):
        heading = q.sum()
        return np.concatenate(
            [
                10 * (kinematics.tip_position(q) - tip),
                [3 * np.cos(heading), 3 * (np.sin(heading) + 1)],
                0.05 * (q - guess),  # stay near the previous posture: a continuous path
            ]
        )

    return least_squares(residual, guess, xtol=1e-12, ftol=1e-12).x


# an arch above the floor that reaches into the hole: found once by a clearance-aware search
_HOLE_POSTURE_GUESS = np.array([1.4487, -0.7677, -1.1720, -0.8584, -0.2214])


def hole_demonstration(spec: ReachingSpec = hole.SPEC) -> np.ndarray:
    """Desired joint positions ``(T, links)`` of steps 1..T of the hole demonstration of the
    hole task ``spec`` (any instance and size: the hole's centre and the target come from
    its waypoint, the arm from ``spec.links``; module doc)."""
    x, y = spec.waypoints[0].target
    path = _hole_demonstration(float(x), float(y))
    if spec.links == 5:
        return path
    resampled = resample_posture(path, spec.links)
    resampled.setflags(write=False)
    return resampled


@functools.cache
def _hole_demonstration(x: float, target_y: float) -> np.ndarray:
    start = np.asarray(START_POSTURE)
    above = _ik_tip_down(np.array([x, ABOVE_HOLE]), _HOLE_POSTURE_GUESS)
    target_y = target_y + SHORTFALL
    path = []
    for t in range(1, EPISODE_STEPS + 1):
        if t <= SWING_STEPS:
            path.append(start + _minimum_jerk(np.asarray(t / SWING_STEPS)) * (above - start))
        else:
            s = _minimum_jerk(np.asarray((t - SWING_STEPS) / DESCENT_STEPS))
            y = ABOVE_HOLE + s * (target_y - ABOVE_HOLE)
            path.append(_ik_tip_down(np.array([x, y]), path[-1]))
    path = np.array(path)
    path.setflags(write=False)
    return path

