"""Hole task: reach into a hole in the floor without touching it.

The floor's top is the line y = 0; a hole centred at x = 2, 0.25 wide and 1 deep is cut
into it. The tip must be at the bottom of the hole at control step 200: the target is
the hole's centre line 0.1 m above its bottom, so that the tip capsule's rounded end
(radius 0.05) clears the bottom. Touching the floor, the walls or the bottom of the hole
ends the episode with the collision penalty (and self-collision too). Weights as in the
via-point task (``viapoint.py``): 1e4 per m^2 at the target, 1e-4 acceleration weight,
penalty 1e4.

With the arm held at its start posture the tip stays at (0, 5) and the return is
``-1e4 * |(0, 5) - (2, -0.9)|^2 = -1e4 * (4 + 34.81) = -388100``.
"""

from __future__ import annotations

import numpy as np

from suite.tasks.spec import ReachingSpec, Waypoint

HOLE_CENTRE_X = 2.0
HOLE_WIDTH = 0.25
HOLE_DEPTH = 1.0
FLOOR_THICKNESS = 2.5  # visual and collision depth of the floor slab below y = 0
FLOOR_HALF_LENGTH = 7.0  # the floor spans x in [-7, 7]
TARGET_CLEARANCE = 0.1

# the instances' draws (suite.tasks.instances), in m
DRAWN_X = (1.6, 2.8)
DRAWN_WIDTH = (0.22, 0.32)
DRAWN_DEPTH = (0.85, 1.0)


def floor_geometry(centre_x: float, width: float, depth: float) -> dict:
    """``scene_edits`` of the floor's three boxes for a hole at ``centre_x`` of ``width``
    and ``depth`` (the floor's top is y = 0; the slab is :data:`FLOOR_THICKNESS` deep)."""
    left_end, right_end = centre_x - width / 2, centre_x + width / 2
    half_t = FLOOR_THICKNESS / 2
    bottom_top = -depth
    bottom_half = (FLOOR_THICKNESS - depth) / 2
    return {
        "floor_left": {
            "pos": [(-FLOOR_HALF_LENGTH + left_end) / 2, -half_t, 0.0],
            "size": [(left_end + FLOOR_HALF_LENGTH) / 2, half_t, 0.1],
        },
        "floor_right": {
            "pos": [(right_end + FLOOR_HALF_LENGTH) / 2, -half_t, 0.0],
            "size": [(FLOOR_HALF_LENGTH - right_end) / 2, half_t, 0.1],
        },
        "hole_bottom": {
            "pos": [centre_x, bottom_top - bottom_half, 0.0],
            "size": [width / 2, bottom_half, 0.1],
        },
    }


def hole_spec(centre_x: float, width: float, depth: float, instance: int = 1) -> ReachingSpec:
    """The hole task with its hole at ``centre_x``, ``width`` wide and ``depth`` deep."""
    target = Waypoint(step=200, target=(centre_x, -depth + TARGET_CLEARANCE), weight=1e4)
    return ReachingSpec(
        name="hole",
        description=f"tip into the hole (x = {centre_x:.3g}, {width:.3g} wide, {depth:.3g} "
        "deep) in the floor at step 200; touching the floor or the hole ends the episode",
        scene="hole.xml",
        waypoints=(target,),
        acceleration_weight=1e-4,
        collision_penalty=1e4,
        contact_sensors=("self_contact", "env_contact"),
        scene_edits=floor_geometry(centre_x, width, depth),
        instance=instance,
    )


SPEC = hole_spec(HOLE_CENTRE_X, HOLE_WIDTH, HOLE_DEPTH)
TARGET = SPEC.waypoints[0]


def draw(rng: np.random.Generator, instance: int) -> ReachingSpec:
    """A drawn instance (:mod:`suite.tasks.instances`): the hole's centre, width and depth
    from :data:`DRAWN_X`, :data:`DRAWN_WIDTH`, :data:`DRAWN_DEPTH`."""
    x, width, depth = (round(rng.uniform(*r), 4) for r in (DRAWN_X, DRAWN_WIDTH, DRAWN_DEPTH))
    return hole_spec(x, width, depth, instance=instance)
