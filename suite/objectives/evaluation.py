"""What an objective says about a batch: returns, target errors, solved."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
