"""dm_control reaching tasks of the planar arm, in the style of ``dm_control.suite``.

>>> from suite import tasks
>>> env = tasks.load("viapoint", seed=0)
>>> env = tasks.load("hole-20x10", instance=12)   # 20 links, 10 basis functions: d = 200
>>> timestep = env.reset()

The arm family (:mod:`suite.tasks.arm`). Every task exists for arms of 5, 10 and 20 links
(5 m in all) and DMPs of 5 or 10 basis functions per joint, as registered task names
``<task>-<links>x<basis>``: ``viapoint-10x5`` (d = 50), ``hole-20x10`` (d = 200),
``viapoint-noisy-20x5``; the 5 x 5 member keeps its published name (``viapoint``, ``hole``,
``viapoint-noisy``: one name per problem, so that earlier results keep their key). Names,
not objective options, because the size is part of what the problem is: dm_control's
suite names its sizes as tasks (``swimmer6``, ``swimmer15`` of one generated swimmer),
COCO and this suite's test functions put the dimension in the name (``rosenbrock-15``),
and fancy_gym registers its reachers per link count. A name keys the run in the store,
the leaderboard's board, the target ladder and the renders without a new key or schema,
and a sweep over sizes is a list of tasks.
"""

from __future__ import annotations

from dm_control.rl import control

from suite.errors import unknown_name
from suite.tasks.instances import FAMILY, PUBLISHED, SIZED, check_instance, instance_spec
from suite.tasks.spec import ReachingSpec
from suite.tasks.task import ArmPhysics, ReachingTask, make_environment

TASKS: dict[str, ReachingSpec] = PUBLISHED | SIZED
"""Every task by name, at instance 1 (the task as published): the three tasks of the 5-link
arm and their arm family, ``<task>-<links>x<basis>`` for 5, 10, 20 links and 5, 10 basis
functions per joint (:mod:`suite.tasks.arm`)."""


def get_spec(name: str, instance: int = 1) -> ReachingSpec:
    """The constants of instance ``instance`` of task ``name``
    (:mod:`suite.tasks.instances`); unknown names raise a ValueError with close matches."""
    if not isinstance(name, str) or name not in TASKS:
        raise unknown_name("task", str(name), TASKS)
    return instance_spec(name, instance)


def load(name: str, seed: int | None = None, instance: int = 1) -> control.Environment:
    """The dm_control ``Environment`` of instance ``instance`` of task ``name``
    (200 steps of 0.01 s)."""
    return make_environment(get_spec(name, instance), seed=seed)


__all__ = ["FAMILY", "TASKS", "ArmPhysics", "ReachingSpec", "ReachingTask", "check_instance",
           "get_spec", "load"]
