"""Imitation of a demonstrated joint trajectory by a DMP's parameters
(:meth:`dmp.core.DMP.imitate`, whose docstring gives the two methods)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dmp._checks import _finite_array, _shape

if TYPE_CHECKING:  # annotations only
    from dmp.core import DMP


def demo_positions(dmp: DMP, demo_pos: ArrayLike) -> NDArray[np.float64]:
    """Demo as ``(T + 1, J)`` positions at steps ``0..T``."""
    d = np.asarray(demo_pos, dtype=np.float64)
    T, J = dmp.n_steps, dmp.n_joints
    if d.ndim != 2 or d.shape[1] != J or d.shape[0] not in (T, T + 1):
        raise ValueError(
            f"demo_pos: expected shape ({T}, {J}) (steps 1..T) or ({T + 1}, {J}) "
            f"(steps 0..T), got {_shape(d)}"
        )
    d = _finite_array("demo_pos", d)
    if d.shape[0] == T:
        return np.vstack([dmp.start[None], d])
    if not np.allclose(d[0], dmp.start, rtol=0.0, atol=1e-9):
        raise ValueError(
            f"demo_pos: expected row 0 (step 0) equal to start {dmp.start.tolist()}, "
            f"got {d[0].tolist()}"
        )
    return d


def imitate(dmp: DMP, demo_pos: ArrayLike, ridge: float = 0.0, method: str = "forcing"
            ) -> NDArray[np.float64]:
    """``theta`` of ``dmp`` fitted to ``demo_pos`` (:meth:`dmp.core.DMP.imitate`)."""
    ridge = float(ridge)
    if not np.isfinite(ridge) or ridge < 0.0:
        raise ValueError(f"ridge: expected a finite number >= 0, got {ridge!r}")
    if method not in ("forcing", "position"):
        raise ValueError(f"method: expected 'forcing' or 'position', got {method!r}")
    d = demo_positions(dmp, demo_pos)
    goal = dmp.goal.copy()
    offsets = np.zeros(0)
    if dmp.learn_goal:
        offsets = d[-1] - dmp.goal
        goal = d[-1].copy()
    J, N = dmp.n_joints, dmp.n_basis
    if method == "forcing":
        yd = np.gradient(d, dmp.dt, axis=0, edge_order=2)
        ydd = np.gradient(yd, dmp.dt, axis=0, edge_order=2)
        tau, az, bz = dmp.tau, dmp.alpha_z, dmp.beta_z
        f_target = tau**2 * ydd - az * (bz * (goal - d) - tau * yd)  # (T+1, J)
        X = dmp._features  # (T+1, N)
        lhs = X.T @ X + ridge * np.eye(N)
        W = np.linalg.lstsq(lhs, X.T @ f_target, rcond=None)[0].T  # (J, N)
        return np.concatenate([W.reshape(-1), offsets])
    # method == "position": weights enter linearly with the goal fixed at `goal`.
    fixed = type(dmp)(
        n_joints=J,
        n_basis=N,
        duration=dmp.duration,
        dt=dmp.dt,
        start=dmp.start,
        goal=goal,
        learn_goal=False,
        weight_scale=dmp.weight_scale,
        alpha_x=dmp.alpha_x,
        alpha_z=dmp.alpha_z,
        beta_z=dmp.beta_z,
    )
    p0, G = fixed.linear_map()  # (T, J), (T, J, J N)
    # Joints are decoupled: joint j's positions depend on its own N weights only.
    W = np.empty((J, N))
    for j in range(J):
        Gj = G[:, j, j * N : (j + 1) * N]
        rj = d[1:, j] - p0[:, j]
        W[j] = np.linalg.lstsq(Gj.T @ Gj + ridge * np.eye(N), Gj.T @ rj, rcond=None)[0]
    return np.concatenate([W.reshape(-1), offsets])
