"""Target ladders: the precisions at which a run counts as having reached a task, easy to final.

As in COCO (Hansen et al. 2016, "COCO: performance assessment"), a run is judged against
a ladder of targets rather than one threshold, so that a comparison says something even
where nobody reaches the final precision. Each evaluated episode has an *error*, lower
is better, and reaches every target it is at or below:

=================  =======================================================================
objective          error of an episode, and the ladder
=================  =======================================================================
reaching tasks     the largest tip distance (metres) over the task's waypoints, each at its
                   step; ``inf`` if the episode collided or its physics diverged (a target
                   counts only collision-free). Ladder 30 cm, 10 cm, 3 cm, **1 cm**, 3 mm,
                   1 mm; the headline is the task's ``success_tolerance`` (1 cm).
test functions     the noise-free ``f(x) - f*`` (also for the ``-noisy`` variants, whose
                   returns carry the noise). Ladder 1e1, 1e0, ..., **1e-8**; the headline
                   is :data:`~suite.objectives.testfunctions.TARGET_F`.
=================  =======================================================================

The ladder of reaching tasks stops at 1 mm: within the thesis preset's budget CMA-ES's
runs on the via-point task end with a median largest error of 0.52 mm, 9 of 10 below
1 mm (``docs/results/thesis-viapoint.md``), so 3 mm and 1 mm separate the optimisers that
converge from those that merely get inside the headline target.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from suite import tasks
from suite.errors import ReachError
from suite.tasks.spec import ReachingSpec

REACHING_LADDER = (0.3, 0.1, 0.03, 0.01, 0.003, 0.001)  # metres


@dataclass(frozen=True)
class TargetLadder:
    """Targets on an episode's error, from the easiest (largest) to the final one.

    Attributes:
        measure: what the error is, in words (for table headers and plot axes).
        unit: ``"m"`` for distances, ``""`` for function values.
        targets: strictly decreasing positive values.
        headline: the target that ranks the leaderboard (one of ``targets``).
    """

    measure: str
    unit: str
    targets: tuple[float, ...]
    headline: float

    def __post_init__(self) -> None:
        t = np.asarray(self.targets, dtype=np.float64)
        if t.size == 0 or np.any(~np.isfinite(t)) or np.any(t <= 0) or np.any(np.diff(t) >= 0):
            raise ReachError(
                f"targets: expected strictly decreasing positive numbers, got {self.targets}"
            )
        if self.headline not in self.targets:
            raise ReachError(f"headline: expected one of {self.targets}, got {self.headline}")

    @property
    def headline_index(self) -> int:
        return self.targets.index(self.headline)

    def reached(self, errors: np.ndarray) -> np.ndarray:
        """``(..., n_targets)`` booleans: which targets each error is at or below."""
        errors = np.asarray(errors, dtype=np.float64)
        return errors[..., None] <= np.asarray(self.targets)

    def label(self, value: float) -> str:
        """``30 cm``, ``3 mm``, ``1e-08``: a target as the tables print it."""
        if self.unit == "m":
            if value >= 0.01 - 1e-12:
                return f"{value * 100:g} cm"
            return f"{value * 1000:g} mm"
        return f"{value:.0e}"

    def describe(self) -> str:
        """One line: the measure and the headline target."""
        return f"{self.measure} <= {self.label(self.headline)}"


def is_reaching_task(task: str) -> bool:
    """Whether ``task`` is a reaching task (else a test function)."""
    return task in tasks.TASKS


def reaching_ladder(spec: ReachingSpec) -> TargetLadder:
    """The ladder of a reaching task: :data:`REACHING_LADDER` with its success tolerance."""
    tol = spec.success_tolerance
    targets = tuple(sorted(set(REACHING_LADDER) | {tol}, reverse=True))
    return TargetLadder("largest waypoint error, collision-free", "m", targets, tol)


def first_hits(errors: np.ndarray, ladder_: TargetLadder, offset: int = 0) -> list[int | None]:
    """1-based episode index of the first error at or below each target (None: never).

    Args:
        errors: ``(B,)`` errors of consecutive episodes.
        offset: episodes evaluated before ``errors[0]``.
    """
    reached = ladder_.reached(errors)
    out: list[int | None] = []
    for k in range(len(ladder_.targets)):
        column = reached[:, k]
        out.append(offset + int(np.argmax(column)) + 1 if column.any() else None)
    return out

