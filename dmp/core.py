"""Discrete dynamic movement primitives (Ijspeert, Nakanishi, Hoffmann, Pastor, Schaal 2013).

Equation numbers refer to Ijspeert et al., "Dynamical movement primitives: learning
attractor models for motor behaviors", Neural Computation 25 (2013), section 2.1:

* transformation system, eq. (2.1)::

      tau z' = alpha_z (beta_z (g - y) - z) + f(x)
      tau y' = z

  with ``alpha_z = 25`` and ``beta_z = alpha_z / 4`` (critically damped);
* canonical system, eq. (2.2): ``tau x' = -alpha_x x``, solved in closed form
  ``x(t) = exp(-alpha_x t / tau)``;
* forcing term, eq. (2.3) *without* the amplitude factor ``(g - y0)``::

      f(x) = s * x * sum_i psi_i(x) w_i / sum_i psi_i(x),
      psi_i(x) = exp(-h_i (x - c_i)^2).

Departure from eq. (2.3): the suite's default goal is the start posture (``g = y0``),
which would make ``(g - y0) = 0`` cancel the forcing term entirely. The factor is dropped
and replaced by a fixed weight scale ``s`` (:data:`DEFAULT_WEIGHT_SCALE`), the same for
every joint, so that the rollout is linear in the weights and spatial scaling invariance
(section 2.1.4 of the paper) is given up on purpose.

The whole system is linear in ``(y, z)`` with a time-varying input ``f``; it is integrated
by *exact discretisation* with the forcing interpolated linearly between control steps
(first-order hold), see :class:`DMP`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from dmp._checks import _finite_array, _positive, _positive_int, _shape
from dmp.imitation import imitate
from dmp.trajectory import Trajectory

__all__ = [
    "DEFAULT_ALPHA_X",
    "DEFAULT_ALPHA_Z",
    "DEFAULT_WEIGHT_SCALE",
    "DMP",
    "Trajectory",
    "arm_dmp",
]

#: ``alpha_z`` of eq. (2.1); ``beta_z = alpha_z / 4`` makes the system critically damped.
DEFAULT_ALPHA_Z: float = 25.0

#: ``alpha_x`` of eq. (2.2), with ``tau = T``: ``x(T) = exp(-alpha_x) = 0.37``. Chosen by
#: measurement, not the usual "phase has decayed" ``x(T) ~ 0.01`` (``alpha_x = ln 100``):
#: the suite's tasks want end postures far from the default goal ``g = y0`` and the forcing
#: at ``T`` is gated by ``x(T)``, so that choice makes the late basis functions 65 times
#: weaker than the first and needs weights of ~170 to imitate a 2 s minimum-jerk move of
#: ``pi/2`` ending at rest away from ``g`` (0.17 rad fit error); ``alpha_x = 1`` needs
#: weights <= 4.4 (0.008 rad error) and keeps every basis within a factor 2.5 of the others.
#: Convergence to ``g`` is unaffected for ``t -> inf``; with ``learn_goal`` the goal is
#: reached by ``T`` all the same (the critically damped response decays as
#: ``(1 + w T) exp(-w T)``, ``w = 6.25 / s``: 5e-5 of the initial error after 2 s).
DEFAULT_ALPHA_X: float = 1.0

#: Fixed forcing scale ``s`` replacing the ``(g - y0)`` amplitude of eq. (2.3). It equals
#: ``alpha_z * beta_z`` (= 156.25 with the defaults), which turns eq. (2.1) into
#: ``tau^2 y'' = alpha_z beta_z (g + x * phi(x).w - y) - alpha_z tau y'``: a weight is a
#: shift of the attractor in radians, gated by the phase ``x``. With the default
#: ``alpha_x`` a weight of 1 on all 5 basis functions of a joint deflects it by 0.76 rad at
#: its peak; a weight of 1 on a single basis function makes a bump of 0.17-0.42 rad.
DEFAULT_WEIGHT_SCALE: float = DEFAULT_ALPHA_Z * DEFAULT_ALPHA_Z / 4.0



class DMP:
    """Discrete multi-joint DMP with a batched, exact-discretisation rollout.

    One transformation system (eq. 2.1) per joint, all sharing one canonical system
    (eq. 2.2) and one set of ``n_basis`` Gaussian basis functions (eq. 2.3).

    Parameters
    ----------
    n_joints, n_basis:
        ``J`` joints, ``N`` basis functions per joint.
    duration:
        Movement duration ``T * dt`` in seconds; also the time constant ``tau``.
    dt:
        Control step; ``duration / dt`` must be an integer ``T`` (number of steps).
    start:
        ``y0``, shape ``(J,)``; default zeros (the suite uses :data:`ARM_START`).
    goal:
        Base goal ``g``, shape ``(J,)``; default ``start`` (the attractor sits at the start
        posture and the forcing term alone makes the movement).
    learn_goal:
        When true, ``J`` goal offsets follow the weights in ``theta`` and the goal becomes
        ``goal + offsets``.
    weight_scale:
        ``s`` in ``f = s x phi(x).w`` (replaces ``(g - y0)`` of eq. 2.3).
    alpha_x, alpha_z, beta_z:
        Gains of eqs. (2.1)-(2.2); ``beta_z`` defaults to ``alpha_z / 4``.

    Parameter layout
    ----------------
    ``theta = [w_00 .. w_0(N-1), w_10 .. w_1(N-1), ..., (goal offsets g_0 .. g_(J-1))]``:
    weights joint-major (``theta[j * N + i]`` is basis ``i`` of joint ``j``), then, only
    with ``learn_goal``, the goal offsets in radians. ``n_params = J N (+ J)``.

    Basis
    -----
    Centres evenly spaced in time: ``t_i = i T / (N - 1)``, ``c_i = exp(-alpha_x t_i / tau)``;
    widths from the neighbouring centre, ``h_i = 1 / (c_(i+1) - c_i)^2`` (so
    ``psi_i(c_(i+1)) = e^-1``), the last one copying its neighbour's.

    Integration
    -----------
    With ``e = y - g`` and ``v = y'`` eq. (2.1) reads ``e'' = -K e - D v + f / tau^2``,
    ``K = alpha_z beta_z / tau^2``, ``D = alpha_z / tau``: linear and time-invariant except
    the input ``f(t)``. The forcing is evaluated at every control step and taken linear in
    between (first-order hold); for that input the step map
    ``[e, v]_(k+1) = A [e, v]_k + b0 f_k + b1 f_(k+1)`` is *exact* (``A``, ``b0``, ``b1``
    from one matrix exponential), so there is no integration error beyond the
    interpolation of ``f``, no step-size stability limit, and zero forcing gives the exact
    critically damped response. Deterministic; all batch rows go through the same
    element-wise operations in the same order, so batch and one-at-a-time rollouts are
    bitwise identical. The system starts at rest: ``y(0) = y0``, ``y'(0) = 0``.
    """

    def __init__(
        self,
        n_joints: int = 5,
        n_basis: int = 5,
        duration: float = 2.0,
        dt: float = 0.01,
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        learn_goal: bool = False,
        weight_scale: float = DEFAULT_WEIGHT_SCALE,
        alpha_x: float = DEFAULT_ALPHA_X,
        alpha_z: float = DEFAULT_ALPHA_Z,
        beta_z: float | None = None,
    ) -> None:
        self.n_joints = _positive_int("n_joints", n_joints)
        self.n_basis = _positive_int("n_basis", n_basis)
        self.duration = _positive("duration", duration)
        self.dt = _positive("dt", dt)
        steps = self.duration / self.dt
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps) or round(steps) < 1:
            raise ValueError(
                f"duration/dt: expected a positive whole number of steps, got "
                f"{self.duration}/{self.dt} = {steps}"
            )
        self.n_steps = int(round(steps))
        self.weight_scale = _positive("weight_scale", weight_scale)
        self.alpha_x = _positive("alpha_x", alpha_x)
        self.alpha_z = _positive("alpha_z", alpha_z)
        self.beta_z = self.alpha_z / 4.0 if beta_z is None else _positive("beta_z", beta_z)
        if not isinstance(learn_goal, bool | np.bool_):
            raise ValueError(f"learn_goal: expected a bool, got {learn_goal!r}")
        self.learn_goal = bool(learn_goal)
        self.tau = self.duration

        J = self.n_joints
        self.start = self._joint_vector("start", start, np.zeros(J))
        self.goal = self._joint_vector("goal", goal, self.start)

        # Basis (eq. 2.3): centres evenly spaced in time, widths from neighbours.
        t_c = np.linspace(0.0, self.duration, self.n_basis)
        self.centers = np.exp(-self.alpha_x * t_c / self.tau)
        if self.n_basis == 1:
            self.widths = np.ones(1)
        else:
            gaps = np.diff(self.centers)
            self.widths = np.concatenate([1.0 / gaps**2, [1.0 / gaps[-1] ** 2]])
        for arr in (self.centers, self.widths):
            arr.setflags(write=False)

        # Time grid with step 0 and the per-step features s * x * psi_i / sum psi.
        self.time_full = self.dt * np.arange(self.n_steps + 1)
        self.time_full.setflags(write=False)
        self._features = self.weight_scale * self.phase()[:, None] * self.basis()
        self._features.setflags(write=False)

        self._A, self._b0, self._b1 = self._discretise()

    # ------------------------------------------------------------------ helpers
    def _joint_vector(
        self, name: str, value: ArrayLike | None, default: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        if value is None:
            out = np.array(default, dtype=np.float64)
        else:
            out = _finite_array(name, value)
            if out.shape != (self.n_joints,):
                raise ValueError(f"{name}: expected shape ({self.n_joints},), got {_shape(out)}")
            out = out.copy()
        out.setflags(write=False)
        return out

    def _discretise(self) -> tuple[NDArray[np.float64], float, float]:
        """Exact step map of ``[e, v]`` for forcing linear over one step (first-order hold).

        ``d/dt [e, v, u, u'] = [[M, B, 0], [0, 0, 1], [0, 0, 0]] [e, v, u, u']`` with
        ``M = [[0, 1], [-K, -D]]``, ``B = [0, 1]`` and input ``u = f / tau^2``; ``expm`` of it
        over ``dt`` gives ``Phi = A``, ``Gamma1``, ``Gamma2`` and ``x_(k+1) = A x_k +
        (Gamma1 - Gamma2 / dt) u_k + (Gamma2 / dt) u_(k+1)``.
        """
        K = self.alpha_z * self.beta_z / self.tau**2
        D = self.alpha_z / self.tau
        aug = np.zeros((4, 4))
        aug[0, 1] = 1.0
        aug[1, 0] = -K
        aug[1, 1] = -D
        aug[1, 2] = 1.0  # input u = f / tau^2 enters v' directly
        aug[2, 3] = 1.0
        E = expm(aug * self.dt)
        A = E[:2, :2].copy()
        g1 = E[:2, 2]
        g2 = E[:2, 3]
        b0 = g1 - g2 / self.dt
        b1 = g2 / self.dt
        A.setflags(write=False)
        return A, (float(b0[0]), float(b0[1])), (float(b1[0]), float(b1[1]))

    # --------------------------------------------------------------- public API
    @property
    def n_weights(self) -> int:
        """Number of forcing weights, ``n_joints * n_basis``."""
        return self.n_joints * self.n_basis

    @property
    def n_params(self) -> int:
        """Length of ``theta``: ``J N`` weights (+ ``J`` goal offsets with ``learn_goal``)."""
        return self.n_weights + (self.n_joints if self.learn_goal else 0)

    def phase(self, time: ArrayLike | None = None) -> NDArray[np.float64]:
        """Canonical system (eq. 2.2) in closed form: ``x(t) = exp(-alpha_x t / tau)``.

        Default ``time``: the control steps ``0..T`` (``T + 1`` values, step 0 first).
        """
        t = self.time_full if time is None else _finite_array("time", time)
        return np.exp(-self.alpha_x * t / self.tau)

    def basis(self, phase: ArrayLike | None = None) -> NDArray[np.float64]:
        """Normalised Gaussian basis ``psi_i(x) / sum_k psi_k(x)`` (eq. 2.3), ``(..., N)``.

        Default ``phase``: :meth:`phase` at steps ``0..T``, giving ``(T + 1, N)``.
        """
        x = self.phase() if phase is None else _finite_array("phase", phase)
        x = np.asarray(x)[..., None]
        logpsi = -self.widths * (x - self.centers) ** 2
        # Shift by the max before exponentiating: every row keeps one basis at exp(0).
        psi = np.exp(logpsi - logpsi.max(axis=-1, keepdims=True))
        return psi / psi.sum(axis=-1, keepdims=True)

    def split(self, theta: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Validate ``theta`` and return ``(weights (B, J, N), goal (B, J))`` (always batched)."""
        P = self.n_params
        try:
            th = np.asarray(theta, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"theta: expected an array of shape (B, {P}) or ({P},), got {theta!r}"
            ) from exc
        if th.ndim not in (1, 2) or th.shape[-1] != P:
            raise ValueError(f"theta: expected shape (B, {P}) or ({P},), got {_shape(th)}")
        th = _finite_array("theta", th)
        th2 = th.reshape(-1, P)
        w = th2[:, : self.n_weights].reshape(-1, self.n_joints, self.n_basis)
        goal = np.broadcast_to(self.goal, (th2.shape[0], self.n_joints)).copy()
        if self.learn_goal:
            goal = goal + th2[:, self.n_weights :]
        return w, goal

    def forcing(self, theta: ArrayLike) -> NDArray[np.float64]:
        """Forcing term ``f = s x phi(x).w`` at steps ``0..T``: ``(B, T + 1, J)``."""
        w, _ = self.split(theta)
        return self._forcing(w)

    def _forcing(self, w: NDArray[np.float64]) -> NDArray[np.float64]:
        # Explicit sum over the (few) basis functions in a fixed order: element-wise
        # arithmetic only, so each batch row is computed bitwise as on its own.
        F = self._features  # (T+1, N)
        f = F[None, :, 0, None] * w[:, None, :, 0]
        for i in range(1, self.n_basis):
            f = f + F[None, :, i, None] * w[:, None, :, i]
        return f

    def rollout(self, theta: ArrayLike) -> Trajectory:
        """Integrate eq. (2.1) for one ``(n_params,)`` or a batch ``(B, n_params)`` of ``theta``.

        Returns a :class:`Trajectory` with arrays ``(B, T + 1, J)`` (``(T + 1, J)`` for 1-D
        ``theta``), step 0 = start included in the ``*_full`` arrays and dropped by
        ``.pos`` / ``.vel`` / ``.acc``.

        Output is linear in ``theta`` and the step map is stable, so every finite ``theta``
        gives finite output unless ``|theta| * weight_scale`` itself overflows float64
        (around 1e300); that case raises ``ValueError`` instead of returning NaN/inf.
        """
        w, goal = self.split(theta)
        th = np.asarray(theta, dtype=np.float64)
        single = th.ndim == 1
        B, J, T = w.shape[0], self.n_joints, self.n_steps
        with np.errstate(over="ignore", invalid="ignore"):
            f = self._forcing(w)
            u = f / self.tau**2
            (a00, a01), (a10, a11) = self._A
            (p0, p1), (q0, q1) = self._b0, self._b1
            K = self.alpha_z * self.beta_z / self.tau**2
            D = self.alpha_z / self.tau
            pos = np.empty((B, T + 1, J))
            vel = np.empty((B, T + 1, J))
            e = np.broadcast_to(self.start - goal, (B, J)).copy()
            v = np.zeros((B, J))
            pos[:, 0] = e
            vel[:, 0] = v
            for k in range(T):
                uk, uk1 = u[:, k], u[:, k + 1]
                e, v = (
                    a00 * e + a01 * v + p0 * uk + q0 * uk1,
                    a10 * e + a11 * v + p1 * uk + q1 * uk1,
                )
                pos[:, k + 1] = e
                vel[:, k + 1] = v
            acc = -K * pos - D * vel + u
            pos = pos + goal[:, None, :]
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)) and np.all(np.isfinite(acc))):
            raise ValueError(
                "theta: expected magnitudes the rollout can represent, got values so large "
                f"(max |theta| = {np.max(np.abs(th)):.3g}) that the trajectory overflowed "
                "float64 (NaN/inf refused)"
            )
        if single:
            pos, vel, acc, goal = pos[0], vel[0], acc[0], goal[0]
        return Trajectory(pos, vel, acc, self.time_full.copy(), goal)

    def zeros(self) -> NDArray[np.float64]:
        """``theta`` with all weights and goal offsets zero (the rest posture if ``g = y0``)."""
        return np.zeros(self.n_params)

    def linear_map(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Positions at steps ``1..T`` as an affine map of ``theta``.

        Returns ``(p0, G)`` with ``p0`` of shape ``(T, J)`` and ``G`` of shape
        ``(T, J, n_params)`` such that ``rollout(theta).pos == p0 + G @ theta`` (up to
        rounding): the rollout is linear in the weights and the goal offsets.
        """
        P = self.n_params
        zero = self.rollout(np.zeros(P)).pos
        G = self.rollout(np.eye(P)).pos - zero[None]
        return zero, np.moveaxis(G, 0, -1)

    def imitate(
        self, demo_pos: ArrayLike, ridge: float = 0.0, method: str = "forcing"
    ) -> NDArray[np.float64]:
        """Fit ``theta`` (``(n_params,)``) to a demonstrated joint trajectory.

        ``demo_pos``: ``(T, J)`` positions at steps ``1..T`` (the layout of
        :attr:`Trajectory.pos`; the DMP's ``start`` is prepended) or ``(T + 1, J)`` at steps
        ``0..T`` whose first row must equal ``start``. With ``learn_goal`` the goal offsets
        are set to the demo's last posture minus the base goal; otherwise the goal stays.

        ``method="forcing"`` (Ijspeert et al. 2013, section 2.1.3, eq. 2.5-2.6): velocity
        and acceleration by second-order finite differences (``numpy.gradient``), target
        forcing ``f_t = tau^2 y'' - alpha_z (beta_z (g - y) - tau y')`` and, per joint, least
        squares of ``f_t`` on the features ``s x psi_i / sum psi`` over steps ``0..T``.

        ``method="position"``: least squares of the rollout's positions at steps ``1..T``
        on the demo directly, through the exact affine map :meth:`linear_map`; it accounts
        for the integration and the start-at-rest condition and is the best fit in
        positions the DMP can reach.

        ``ridge`` (>= 0) adds ``ridge * |w|^2`` to either cost (weights only, not the goal).
        """
        return imitate(self, demo_pos, ridge, method)


def arm_dmp(start: ArrayLike, dt: float, n_steps: int, learn_goal: bool = False,
            **kwargs: object) -> DMP:
    """The suite's DMP: one joint per entry of ``start``, 5 basis functions each, ``n_steps``
    steps of ``dt``, goal = start (25 parameters for 5 joints), or + one goal offset per joint
    with ``learn_goal=True``. The arm's posture and timing are the task's
    (``suite.tasks.spec.ReachingSpec``), passed in, not known here. ``kwargs`` override any
    other :class:`DMP` argument.
    """
    start = np.asarray(start, dtype=np.float64)
    opts: dict[str, object] = dict(n_joints=start.size, n_basis=5, duration=n_steps * dt,
                                   dt=dt, start=start)
    opts.update(kwargs)
    return DMP(learn_goal=learn_goal, **opts)  # type: ignore[arg-type]
