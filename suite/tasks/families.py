"""The reaching tasks, one row each: :data:`FAMILIES`.

A row names a published task and what the suite makes of it: its instance 1 (the task as
published), the draw of its other instances (:mod:`suite.tasks.instances`), the scripted
demonstration a search starts from by imitation (thesis 4.3; None: from rest), and the
noisy variant it has (``viapoint-noisy``: the same instances with actuation noise). The
registered names follow from the rows: each published task and its noisy variant, in
every size of the arm family (:mod:`suite.tasks.ids`, :mod:`suite.tasks.arm`).

A new task is one module (its :class:`~suite.tasks.spec.ReachingSpec` and scene, its
``draw``, in the style of :mod:`suite.tasks.hole`) plus one row here
(``docs/howto/extend.md``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from suite.tasks import hole, viapoint
from suite.tasks.demonstrations import hole_demonstration
from suite.tasks.spec import ReachingSpec

NOISY_SUFFIX = "-noisy"


@dataclass(frozen=True)
class Family:
    """A published reaching task (module doc).

    Attributes:
        published: its instance 1, whose ``name`` is the task's name.
        draw: ``draw(rng, instance)``, a drawn instance (2, 3, ...) of the 5-link task.
        demonstration: ``demonstration(spec)``, desired joint positions ``(T, links)`` of
            any instance and size; None: the search starts from rest.
        noisy: ``noisy(spec)``, the noisy variant of an instance, named
            ``<name>-noisy``; None: the task has none.
    """

    published: ReachingSpec
    draw: Callable[[np.random.Generator, int], ReachingSpec]
    demonstration: Callable[[ReachingSpec], np.ndarray] | None = None
    noisy: Callable[[ReachingSpec], ReachingSpec] | None = None

    @property
    def name(self) -> str:
        return self.published.name

    def published_specs(self) -> list[ReachingSpec]:
        """Instance 1 of the task and of its noisy variant."""
        return [self.published, *([self.noisy(self.published)] if self.noisy else [])]


FAMILIES: dict[str, Family] = {f.name: f for f in (
    Family(viapoint.SPEC, viapoint.draw, noisy=viapoint.noisy),
    Family(hole.SPEC, hole.draw, demonstration=hole_demonstration),
)}
"""Every reaching task by its name (module doc)."""

PUBLISHED_SPECS: dict[str, ReachingSpec] = {
    spec.name: spec for family in FAMILIES.values() for spec in family.published_specs()}
"""Instance 1 of every published task and noisy variant, in the order of the rows."""
