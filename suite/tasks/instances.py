"""Numbered instances of the reaching tasks, as COCO has instances of each function.

A task is a family of problems; instance 1 is the task as published (the thesis's
via-point task; the hole at x = 2, 0.25 wide, 1 deep) and instances 2, 3, ... draw the
targets (and the hole) from the ranges below with ``numpy.random.default_rng(instance)``,
so an instance number means the same problem on every machine. A draw is offered only
if every waypoint has a collision-free inverse-kinematics posture
(:func:`suite.tasks.reachability.waypoint_postures`); otherwise the same generator draws
again. Results aggregate over (instance, seed) pairs: a ranking then speaks of the task,
not of one problem, and a deterministic optimiser has one run per instance.

Ranges (polar coordinates about the arm's base; the arm is five 1 m links, so the reach
is 5 m; angles in degrees from +x):

==============  =========================================================================
task            drawn per instance
==============  =========================================================================
viapoint        via-point at radius U(1.0, 2.5), angle U(15, 75) (instance 1: (1, 1),
                radius 1.41 at 45); goal at radius U(4.0, 4.8), angle U(-40, 10)
                (instance 1: (5, 0), the arm at full stretch). viapoint-noisy has the
                same instances with its actuation noise.
hole            centre x U(1.6, 2.8), width U(0.22, 0.32), depth U(0.85, 1.0) (instance
                1: 2, 0.25, 1); the target 0.1 m above the hole's bottom.
==============  =========================================================================

The ranges were chosen so that CMA-ES, from the task's usual start, reaches the
headline target (1 cm) on the offered instances within the ``quick`` budgets in most
runs; the measurement is in ``docs/instances.md``. The goal stays off full stretch
(radius at most 4.8 of 5): at full stretch the problem is ill-conditioned, which is what
instance 1 keeps.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from suite.errors import ReachError
from suite.tasks import hole, viapoint
from suite.tasks.reachability import waypoint_postures
from suite.tasks.spec import ReachingSpec

MAX_INSTANCE = 1_000_000
MAX_DRAWS = 100  # draws per instance before giving up (none needed more than a few)

VIA_RADIUS = (1.0, 2.5)
VIA_ANGLE = (15.0, 75.0)
GOAL_RADIUS = (4.0, 4.8)
GOAL_ANGLE = (-40.0, 10.0)
HOLE_X = (1.6, 2.8)
HOLE_WIDTH = (0.22, 0.32)
HOLE_DEPTH = (0.85, 1.0)

PUBLISHED: dict[str, ReachingSpec] = {
    spec.name: spec for spec in (viapoint.SPEC, viapoint.NOISY_SPEC, hole.SPEC)
}
"""Instance 1 of every task: the task as published."""


def check_instance(instance: object, where: str = "instance") -> int:
    """``instance`` as an int in 1..MAX_INSTANCE, else a ReachError naming ``where``."""
    if (isinstance(instance, bool) or not isinstance(instance, (int, np.integer))
            or not 1 <= instance <= MAX_INSTANCE):
        raise ReachError(f"{where}: expected an integer in 1..{MAX_INSTANCE}, got "
                         f"{instance!r}")
    return int(instance)


def _polar(rng: np.random.Generator, radius: tuple[float, float],
           angle: tuple[float, float]) -> tuple[float, float]:
    r = rng.uniform(*radius)
    a = math.radians(rng.uniform(*angle))
    return (round(r * math.cos(a), 4), round(r * math.sin(a), 4))  # 0.1 mm: readable


def _draw_viapoint(rng: np.random.Generator, instance: int) -> ReachingSpec:
    via = _polar(rng, VIA_RADIUS, VIA_ANGLE)
    goal = _polar(rng, GOAL_RADIUS, GOAL_ANGLE)
    return viapoint.viapoint_spec(via, goal, instance=instance)


def _draw_hole(rng: np.random.Generator, instance: int) -> ReachingSpec:
    x, width, depth = (round(rng.uniform(*r), 4) for r in (HOLE_X, HOLE_WIDTH, HOLE_DEPTH))
    return hole.hole_spec(x, width, depth, instance=instance)


_FAMILIES = {"viapoint": _draw_viapoint, "hole": _draw_hole}


@functools.cache
def _drawn(family: str, instance: int) -> ReachingSpec:
    rng = np.random.default_rng(instance)
    for _ in range(MAX_DRAWS):
        spec = _FAMILIES[family](rng, instance)
        if waypoint_postures(spec) is not None:
            return spec
    raise ReachError(f"instance {instance} of {family}: no reachable draw in {MAX_DRAWS} tries")


def instance_spec(name: str, instance: int = 1) -> ReachingSpec:
    """Instance ``instance`` of the published task ``name`` (a key of :data:`PUBLISHED`)."""
    instance = check_instance(instance)
    base = PUBLISHED[name]
    if instance == 1:
        return base
    if name == "viapoint-noisy":
        return viapoint.noisy(_drawn("viapoint", instance))
    return dataclasses.replace(_drawn(name, instance), name=name)


__all__ = ["MAX_INSTANCE", "PUBLISHED", "check_instance", "instance_spec"]
