"""What an objective says about a batch: returns, target errors, solved; and the target ladder."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from suite.errors import ReachError


@dataclass(frozen=True)
class Evaluation:
    """One batch, evaluated.

    Attributes:
        returns: ``(B,)`` returns, higher is better (what the optimiser sees).
        errors: ``(B,)`` the target error of each evaluation, lower is better, judged by the
            objective's :class:`~suite.objectives.targets.TargetLadder` (``inf`` where no
            target can count: a collision, diverged physics).
        solved: ``(B,)`` whether the error is at or below the ladder's headline target.
    """

    returns: np.ndarray
    errors: np.ndarray
    solved: np.ndarray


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
