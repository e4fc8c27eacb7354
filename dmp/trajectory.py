"""A DMP rollout: positions, velocities and accelerations at the control steps."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Trajectory:
    """Joint trajectory of a DMP rollout.

    The ``*_full`` arrays include step 0 (the start, ``t = 0``) and have ``T + 1`` rows
    along the time axis; the properties :attr:`pos`, :attr:`vel`, :attr:`acc` and
    :attr:`time` drop it and hold steps ``1..T`` (``t = dt, 2 dt, ..., T dt``), i.e. the
    desired positions to feed to the actuators at control steps ``1..T``.

    Shapes: ``(B, T + 1, J)`` for a batch of parameter vectors, ``(T + 1, J)`` when
    :meth:`DMP.rollout` was given one vector ``(n_params,)``. ``goal`` is ``(B, J)`` or
    ``(J,)`` likewise.
    """

    pos_full: NDArray[np.float64]
    vel_full: NDArray[np.float64]
    acc_full: NDArray[np.float64]
    time_full: NDArray[np.float64]
    goal: NDArray[np.float64]

    @property
    def pos(self) -> NDArray[np.float64]:
        """Positions ``y`` at steps ``1..T``: ``(B, T, J)`` (or ``(T, J)``)."""
        return self.pos_full[..., 1:, :]

    @property
    def vel(self) -> NDArray[np.float64]:
        """Velocities ``y' = z / tau`` at steps ``1..T``."""
        return self.vel_full[..., 1:, :]

    @property
    def acc(self) -> NDArray[np.float64]:
        """Accelerations ``y''`` from eq. (2.1) at steps ``1..T``."""
        return self.acc_full[..., 1:, :]

    @property
    def time(self) -> NDArray[np.float64]:
        """Times ``dt * (1..T)`` of :attr:`pos` rows, ``(T,)``."""
        return self.time_full[1:]

    @property
    def start(self) -> NDArray[np.float64]:
        """Position at step 0, ``(B, J)`` or ``(J,)``."""
        return self.pos_full[..., 0, :]
