"""dm_control reaching tasks of the 5-link arm, in the style of ``dm_control.suite``.

>>> from suite import tasks
>>> env = tasks.load("viapoint", seed=0)
>>> timestep = env.reset()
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
