"""Via-point task: the thesis's 5-link reaching task (section 5.2.3).

The tip must be at the via-point (1, 1) at control step 100 and at the goal (5, 0) at
step 200. The thesis gives the points and the steps; the weights are this suite's:

* distance weight 1e4 per m^2 at each point: a miss of 1 cm costs 1, so the return is
  read in "centimetres squared" near a solution and the success tolerance (1 cm) is where
  the distance cost is of the order of the smoothness cost;
* acceleration weight 1e-4 per (rad/s^2)^2 per step: a smooth 2 s movement of a few
  radians costs a few units, small against missing a point by centimetres;
* collision penalty 1e4 (the cost of missing a point by 1 m) when two non-adjacent links
  touch, plus the distance costs of the points not yet reached (see ``spec.py``).

With the arm held at its start posture the tip stays at (0, 5): the return is
``-1e4 * (|(0,5)-(1,1)|^2 + |(0,5)-(5,0)|^2) = -1e4 * (17 + 50) = -670000``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from suite.tasks.spec import ReachingSpec, Waypoint

VIA_POINT = Waypoint(step=100, target=(1.0, 1.0), weight=1e4)
GOAL = Waypoint(step=200, target=(5.0, 0.0), weight=1e4)

# the instances' draws (suite.tasks.instances): polar coordinates about the arm's base,
# angles in degrees from +x
VIA_RADIUS = (1.0, 2.5)
VIA_ANGLE = (15.0, 75.0)
GOAL_RADIUS = (4.0, 4.8)
GOAL_ANGLE = (-40.0, 10.0)


def viapoint_spec(via: tuple[float, float], goal: tuple[float, float],
                  instance: int = 1) -> ReachingSpec:
    """The via-point task through ``via`` at step 100 to ``goal`` at step 200."""
    return ReachingSpec(
        name="viapoint",
        description=f"tip through the via-point ({via[0]:.3g}, {via[1]:.3g}) at step 100 to "
        f"the goal ({goal[0]:.3g}, {goal[1]:.3g}) at step 200; self-collision ends the episode",
        scene="viapoint.xml",
        waypoints=(dataclasses.replace(VIA_POINT, target=tuple(via)),
                   dataclasses.replace(GOAL, target=tuple(goal))),
        acceleration_weight=1e-4,
        collision_penalty=1e4,
        contact_sensors=("self_contact",),
        instance=instance,
    )


SPEC = viapoint_spec(VIA_POINT.target, GOAL.target)


def _polar(rng: np.random.Generator, radius: tuple[float, float],
           angle: tuple[float, float]) -> tuple[float, float]:
    r = rng.uniform(*radius)
    a = math.radians(rng.uniform(*angle))
    return (round(r * math.cos(a), 4), round(r * math.sin(a), 4))  # 0.1 mm: readable


def draw(rng: np.random.Generator, instance: int) -> ReachingSpec:
    """A drawn instance (:mod:`suite.tasks.instances`): the via-point at radius
    :data:`VIA_RADIUS` and angle :data:`VIA_ANGLE`, the goal at :data:`GOAL_RADIUS`,
    :data:`GOAL_ANGLE`."""
    via = _polar(rng, VIA_RADIUS, VIA_ANGLE)
    goal = _polar(rng, GOAL_RADIUS, GOAL_ANGLE)
    return viapoint_spec(via, goal, instance=instance)


def noisy(spec: ReachingSpec) -> ReachingSpec:
    """``spec`` with the actuation noise of ``viapoint-noisy``."""
    return dataclasses.replace(
        spec,
        name="viapoint-noisy",
        description="viapoint with Gaussian actuation noise (std 0.005 rad on every set-point), "
        "drawn per episode from the seed",
        # measured on a noise-free solution (tests/renders/data/viapoint_solved.npy, return
        # -0.72): with std 0.005 rad it solves 35 % of 200 noisy episodes, mean return -37;
        # with 0.02 rad 0.5 %, mean -586 (too noisy to rank anything)
        action_noise_std=0.005,
    )
