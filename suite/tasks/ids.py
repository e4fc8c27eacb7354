"""A reaching task's name, parsed once: :class:`TaskId` (the published task it is a member
of, its arm's links, the DMP's basis functions per joint, its noise) for every registered
name (:data:`suite.tasks.TASKS`: ``viapoint``, ``hole-10x5``, ``viapoint-noisy-20x10``).

The arm family (:mod:`suite.tasks.arm`) names its members ``<published>-<links>x<basis>``
and keeps the published name for the 5 x 5 member; every module that needs a part of a
name asks :func:`task_id` instead of reading the string.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

from suite.errors import unknown_name
from suite.tasks.arm import BASIS, LINKS
from suite.tasks.families import NOISY_SUFFIX, PUBLISHED_SPECS

PUBLISHED_NAMES = tuple(PUBLISHED_SPECS)  # the tasks as published (suite.tasks.families)
_SIZED = re.compile(r"^(?P<published>.+)-(?P<links>\d+)x(?P<basis>\d+)$")


@dataclass(frozen=True)
class TaskId:
    """The parts of a reaching task's name.

    Attributes:
        name: the registered name.
        published: the published task it is a member of (``viapoint-noisy``).
        links: the arm's links.
        basis: the DMP's basis functions per joint.
    """

    name: str
    published: str
    links: int
    basis: int

    @property
    def noisy(self) -> bool:
        """Whether its actuation is noisy (the ``-noisy`` tasks)."""
        return self.published.endswith(NOISY_SUFFIX)

    @property
    def base(self) -> str:
        """The task without its noise: ``viapoint`` or ``hole``."""
        return self.published.removesuffix(NOISY_SUFFIX)

    @property
    def published_size(self) -> bool:
        """Whether it is the 5 x 5 member, which keeps the published name."""
        return (self.links, self.basis) == (5, 5)

    @property
    def dim(self) -> int:
        """The search space's dimension: links x basis functions."""
        return self.links * self.basis


def member_name(published: str, links: int, basis: int) -> str:
    """The registered name of a member of the arm family (the published name at 5 x 5)."""
    return published if (links, basis) == (5, 5) else f"{published}-{links}x{basis}"


NAMES: tuple[str, ...] = tuple(member_name(p, links, basis) for p in PUBLISHED_NAMES
                               for links in LINKS for basis in BASIS)
"""Every registered reaching task's name."""


@functools.cache
def task_id(name: str) -> TaskId:
    """The :class:`TaskId` of a registered reaching task (a ReachError naming close matches
    for any other name)."""
    if not isinstance(name, str) or name not in NAMES:
        raise unknown_name("task", str(name), NAMES)
    m = _SIZED.match(name)
    if m is None:
        return TaskId(name, name, 5, 5)
    return TaskId(name, m["published"], int(m["links"]), int(m["basis"]))
