"""Numbered instances of the reaching tasks, as COCO has instances of each function.

A task is a family of problems; instance 1 is the task as published (the thesis's
via-point task; the hole at x = 2, 0.25 wide, 1 deep) and instances 2, 3, ... draw the
targets (and the hole) from the ranges below with ``numpy.random.default_rng(instance)``,
so an instance number means the same problem on every machine. A draw is offered only
if every waypoint has a collision-free inverse-kinematics posture
(:func:`suite.tasks.reachability.waypoint_postures`); otherwise the same generator draws
again. Results aggregate over (instance, seed) pairs: a ranking then speaks of the task,
not of one problem, and a deterministic optimiser has one run per instance.

The draws are the tasks' own (``draw`` of each row of :mod:`suite.tasks.families`).
Ranges (polar coordinates about the arm's base; the arm is five 1 m links, so the reach
is 5 m; angles in degrees from +x):

==============  =========================================================================
task            drawn per instance
==============  =========================================================================
viapoint        via-point at radius U(1.0, 2.5), angle U(15, 75) (instance 1: (1, 1),
                radius 1.41 at 45); goal at radius U(4.0, 4.8), angle U(-40, 10)
                (instance 1: (5, 0), the arm at full stretch). viapoint-noisy has the
                same instances with its actuation noise. (:func:`suite.tasks.viapoint.draw`)
hole            centre x U(1.6, 2.8), width U(0.22, 0.32), depth U(0.85, 1.0) (instance
                1: 2, 0.25, 1); the target 0.1 m above the hole's bottom.
                (:func:`suite.tasks.hole.draw`)
==============  =========================================================================

The arm family (:mod:`suite.tasks.arm`): every size of a task (``viapoint-10x5``,
``hole-20x10``, ...) has the same instances, the same targets and hole per instance
number as the 5-link task, since every arm is 5 m long: a draw is accepted or rejected by
the 5-link arm's check, as before, and the instance of each size is then checked again
with the arm of that size (its inverse kinematics starts from the 5-link posture
resampled onto its links), which raises a ReachError if it had no collision-free posture
(none of instances 1-15 at 10 and 20 links fails it: tests/suite/test_arm_family.py).

The ranges were chosen so that CMA-ES, from the task's usual start, reaches the
headline target (1 cm) on the offered instances within the ``quick`` budgets in most
runs; the measurement is in ``docs/instances.md``. The goal stays off full stretch
(radius at most 4.8 of 5): at full stretch the problem is ill-conditioned, which is what
instance 1 keeps.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from suite import kinematics
from suite.errors import ReachError
from suite.tasks.arm import sized
from suite.tasks.families import FAMILIES, PUBLISHED_SPECS
from suite.tasks.ids import NAMES, task_id
from suite.tasks.reachability import waypoint_postures
from suite.tasks.spec import ReachingSpec

MAX_INSTANCE = 1_000_000
MAX_DRAWS = 100  # draws per instance before giving up (none needed more than a few)

PUBLISHED: dict[str, ReachingSpec] = PUBLISHED_SPECS
"""Instance 1 of every task: the task as published."""

FAMILY: dict[str, tuple[str, int, int]] = {
    tid.name: (tid.published, tid.links, tid.basis)
    for tid in map(task_id, NAMES) if not tid.published_size
}
"""The arm family's other members: name -> (published task, links, basis functions per
joint); ``viapoint-10x5`` is the via-point task of the 10-link arm with 5 basis functions
per joint (d = 50). The 5 x 5 member of each task keeps its published name."""

SIZED: dict[str, ReachingSpec] = {
    name: sized(PUBLISHED[base], links, basis) for name, (base, links, basis) in FAMILY.items()
}
"""Instance 1 of every member of the family."""


def check_instance(instance: object, where: str = "instance") -> int:
    """``instance`` as an int in 1..MAX_INSTANCE, else a ReachError naming ``where``."""
    if (isinstance(instance, bool) or not isinstance(instance, (int, np.integer))
            or not 1 <= instance <= MAX_INSTANCE):
        raise ReachError(f"{where}: expected an integer in 1..{MAX_INSTANCE}, got "
                         f"{instance!r}")
    return int(instance)


@functools.cache
def _drawn(family: str, instance: int) -> ReachingSpec:
    rng = np.random.default_rng(instance)
    for _ in range(MAX_DRAWS):
        spec = FAMILIES[family].draw(rng, instance)
        if waypoint_postures(spec) is not None:
            return spec
    raise ReachError(f"instance {instance} of {family}: no reachable draw in {MAX_DRAWS} tries")


@functools.cache
def _five_postures(base: str, instance: int) -> list[np.ndarray] | None:
    return waypoint_postures(instance_spec(base, instance))


@functools.cache
def _sized_instance(name: str, instance: int) -> ReachingSpec:
    tid = task_id(name)
    base, links, basis = tid.published, tid.links, tid.basis
    five = instance_spec(base, instance)
    spec = sized(five, links, basis)
    guesses = _five_postures(tid.base, instance)
    if guesses is None:  # not for a drawn instance; the published ones are reachable
        raise ReachError(f"instance {instance} of {base}: no collision-free posture")
    first = [kinematics.resample_posture(q, links) for q in guesses]
    if waypoint_postures(spec, first) is None:
        raise ReachError(f"instance {instance} of {name}: no collision-free posture of the "
                         f"{links}-link arm at its waypoints")
    return spec


def instance_spec(name: str, instance: int = 1) -> ReachingSpec:
    """Instance ``instance`` of task ``name`` (a key of :data:`PUBLISHED` or :data:`FAMILY`)."""
    instance = check_instance(instance)
    tid = task_id(name)
    if not tid.published_size:
        return _sized_instance(name, instance)
    base = PUBLISHED[name]
    if instance == 1:
        return base
    if tid.noisy:
        return FAMILIES[tid.base].noisy(_drawn(tid.base, instance))
    return dataclasses.replace(_drawn(name, instance), name=name)


__all__ = ["FAMILY", "MAX_INSTANCE", "PUBLISHED", "SIZED", "check_instance", "instance_spec"]
