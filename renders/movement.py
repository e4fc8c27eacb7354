"""What the renderer draws of one episode: joint paths, the tip's path, targets, labels.

A :class:`Movement` is plain data handed over by the caller (the suite gathers it from an
episode and the task instance that produced it); the renderer knows no task, no number of
links and no target position of its own, as ``mujoco.Renderer`` knows no dm_control task.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Target:
    """A point to mark: where the tip should be, and the legend text of the marker.

    Attributes:
        position: ``(x, y)`` in the arm's plane (world coordinates, metres).
        label: legend text, e.g. ``"via-point (step 100)"``.
        final: drawn as the goal (a filled star) rather than as a via-point (a ring).
    """

    position: tuple[float, float]
    label: str
    final: bool = False


@dataclass(frozen=True, eq=False)
class Movement:
    """One movement of an arm, as the renderer draws it.

    Attributes:
        qpos: ``(n + 1, nq)`` joint positions of the model, row 0 the start (any nq).
        tip: ``(n + 1, 2)`` positions of the point whose path is traced (the tip).
        dt: seconds between rows (videos play in real time at this step).
        targets: markers drawn on overlays and sheets, in order.
        collision_step: the last row collided (drawn red, marked with a cross), or None.
        name: what the movement is of (the task), heading the default titles.
        caption: one line about the outcome, e.g. ``"return -0.7237 (solved)"``.
    """

    qpos: np.ndarray
    tip: np.ndarray
    dt: float
    targets: tuple[Target, ...] = ()
    collision_step: int | None = None
    name: str = ""
    caption: str = ""

    def __post_init__(self) -> None:
        qpos = np.asarray(self.qpos, dtype=np.float64)
        tip = np.asarray(self.tip, dtype=np.float64)
        if qpos.ndim != 2 or not len(qpos):
            raise ValueError(f"qpos: expected shape (n + 1, nq) with n >= 0, got {qpos.shape}")
        if tip.shape != (len(qpos), 2):
            raise ValueError(f"tip: expected shape ({len(qpos)}, 2) (one row per qpos row), "
                             f"got {tip.shape}")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt: expected a positive number of seconds, got {self.dt}")
        object.__setattr__(self, "qpos", qpos)
        object.__setattr__(self, "tip", tip)
        object.__setattr__(self, "targets", tuple(self.targets))

    @property
    def title(self) -> str:
        """``name: caption`` (or whichever of the two is given)."""
        return ": ".join(t for t in (self.name, self.caption) if t)
