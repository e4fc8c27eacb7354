"""The MORE dual (thesis appendix A.1) for a Gaussian ``q`` and a concave quadratic model.

The search distribution is first whitened, ``z = W (x - mu)`` with ``q = N(0, I)`` in z,
and the model's quadratic term is diagonalised, ``R_z = V diag(lam) V^T`` with all
``lam < 0`` (see :func:`more.updates.joint.repair_quadratic`), ``rho = V^T r_z``.  Then
``F = (eta I - 2 R_z)^-1`` has eigenvalues ``phi_i = 1 / (eta - 2 lam_i)`` and every
quantity below costs O(d).

Corrected formulas (the draft has typos, noted where they are):

* update (eq. 2.2, corrected): ``Sigma' = (eta + omega) F``, ``mu' = F f`` with
  ``F = (eta Sigma^-1 - 2 R)^-1`` and ``f = eta Sigma^-1 mu + r``.  The draft prints
  ``Sigma' = (eta Sigma^-1 + R)/(eta+omega)``, which is neither inverted nor has the
  factor 2 of ``x^T R x``.  Derivation: ``pi ~ q^(eta/(eta+omega)) exp(f/(eta+omega))``
  has exponent ``-1/2 x^T (eta Sigma^-1 - 2R) x / (eta+omega) + x^T f / (eta+omega)``.
* dual (A.1, corrected): the factor in front of the log-integral is ``(eta + omega)``
  (the draft prints ``eta - omega``); in closed form

      g = eta eps - omega beta + 1/2 ( f^T F f - eta mu^T Sigma^-1 mu - eta log|2 pi Sigma|
                                        + (eta + omega) log|2 pi (eta + omega) F| )

  up to the constant ``r0`` (the draft's stray ``p`` dropped, ``b, Q`` read as ``mu, Sigma``).
* gradient: ``dg/deta = eps - KL(pi || q)`` and ``dg/domega = H(pi) - beta`` (the
  constraint values at the maximising pi, Danskin's theorem).

The dual is minimised over ``(log eta, log omega)`` with nlopt's L-BFGS (``LD_LBFGS``,
section 5.1) and box bounds; afterwards the constraints are checked and, if violated
beyond tolerance, repaired by a one-dimensional search: for a given eta the omega with
``H(pi) = beta`` is closed-form, and eta is raised (bisection in log eta) until
``KL <= eps``; as ``eta -> inf`` ``pi -> q``, which is feasible whenever ``H(q) >= beta``.

When nlopt raises (``RoundoffLimited`` and the like, 1-4 % of iterations on the reaching
task) the dual is solved by :func:`solve_profile_dual` instead, which always converges:
``omega`` is eliminated in closed form and the remaining convex one-dimensional problem
in ``log eta`` is solved by Brent's method on its derivative ``eps - KL``.  The solution
is marked (``DualSolution.fallback``; ``MORE.dual_fallbacks`` of :class:`more.core.MORE`
counts them).
Before, the warm start ``(eta0, omega0)`` was returned unoptimised whenever it happened
to be feasible, i.e. the update silently took a step far inside the trust region.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import nlopt
import numpy as np
from scipy.optimize import brentq

LOG_BOUNDS = (math.log(1e-20), math.log(1e20))
KL_RTOL = 1e-4
ENTROPY_ATOL = 1e-8


@dataclass
class DualSolution:
    """Multipliers, the new distribution (eigenbasis of ``R_z``) and its diagnostics."""

    eta: float
    omega: float
    mean: np.ndarray  # new mean, in whitened coordinates and the eigenbasis V
    var: np.ndarray  # new covariance eigenvalues (same basis)
    kl: float
    entropy: float
    feasible: bool
    message: str
    evaluations: int
    fallback: bool = False  # nlopt failed; solved by :func:`solve_profile_dual`


class Dual:
    """``g(eta, omega)`` and its gradient for eigenvalues ``lam`` (< 0) and ``rho``."""

    def __init__(self, lam: np.ndarray, rho: np.ndarray, epsilon: float, beta: float | None):
        self.lam = np.asarray(lam, dtype=np.float64)
        self.rho = np.asarray(rho, dtype=np.float64)
        self.d = len(self.lam)
        self.epsilon = float(epsilon)
        self.beta = None if beta is None else float(beta)
        self.evaluations = 0

    def distribution(self, eta: float, omega: float) -> tuple[np.ndarray, np.ndarray]:
        """New mean ``F f`` and covariance eigenvalues ``(eta + omega) phi``."""
        phi = 1.0 / (eta - 2.0 * self.lam)
        return phi * self.rho, (eta + omega) * phi

    def kl(self, mean: np.ndarray, var: np.ndarray) -> float:
        """``KL(N(mean, diag var) || N(0, I))``."""
        return 0.5 * float(np.sum(var) + mean @ mean - self.d - np.sum(np.log(var)))

    def entropy(self, var: np.ndarray) -> float:
        """``H(N(., diag var)) = 1/2 sum log(2 pi e var)``."""
        return 0.5 * float(np.sum(np.log(2.0 * np.pi * math.e * var)))

    def value_and_grad(self, eta: float, omega: float) -> tuple[float, float, float]:
        """``g``, ``dg/deta``, ``dg/domega`` (``omega`` ignored when ``beta`` is None)."""
        self.evaluations += 1
        if self.beta is None:
            omega = 0.0
        phi = 1.0 / (eta - 2.0 * self.lam)
        t = eta + omega
        g = eta * self.epsilon + 0.5 * (
            float(self.rho**2 @ phi)
            - eta * self.d * math.log(2.0 * math.pi)
            + t * float(np.sum(np.log(2.0 * math.pi * t * phi)))
        )
        mean, var = phi * self.rho, t * phi
        d_eta = self.epsilon - self.kl(mean, var)
        d_omega = 0.0
        if self.beta is not None:
            g -= omega * self.beta
            d_omega = self.entropy(var) - self.beta
        return g, d_eta, d_omega

    def omega_for_entropy(self, eta: float) -> float:
        """Smallest ``omega >= 0`` with ``H(pi) >= beta`` for this ``eta`` (closed form)."""
        if self.beta is None:
            return 0.0
        phi = 1.0 / (eta - 2.0 * self.lam)
        log_t = (2.0 * self.beta - float(np.sum(np.log(2.0 * math.pi * math.e * phi)))) / self.d
        return max(0.0, math.exp(min(log_t, 700.0)) - eta)

    def feasible(self, eta: float, omega: float) -> tuple[bool, float, float]:
        mean, var = self.distribution(eta, omega)
        kl, h = self.kl(mean, var), self.entropy(var)
        ok = kl <= self.epsilon * (1.0 + KL_RTOL) and (
            self.beta is None or h >= self.beta - ENTROPY_ATOL
        )
        return ok, kl, h


def solve_dual(
    lam: np.ndarray,
    rho: np.ndarray,
    epsilon: float,
    beta: float | None,
    eta0: float = 1.0,
    omega0: float = 1.0,
    max_evaluations: int = 1000,
) -> DualSolution:
    """Minimise the MORE dual with nlopt L-BFGS over log-multipliers; check and repair.

    The problem is solved for the model divided by ``s = max(max|lam|, max|rho|)`` and the
    multipliers are multiplied by ``s`` afterwards.  This is exact: scaling the model by
    ``c`` scales the optimal ``eta`` and ``omega`` by ``c`` and leaves the new
    distribution unchanged.  It matters because nlopt's L-BFGS stops once the gradient
    (in log-multipliers: ``eta dg/deta``, ``omega dg/domega``) falls below a fixed
    absolute tolerance; with rewards of order 1e-7 near an optimum the multipliers are
    of that order too, and the unscaled solver returned its warm start after one
    evaluation, freezing the search distribution.
    """
    lam = np.asarray(lam, dtype=np.float64)
    rho = np.asarray(rho, dtype=np.float64)
    scale = max(float(np.max(np.abs(lam), initial=0.0)), float(np.max(np.abs(rho), initial=0.0)))
    if not (math.isfinite(scale) and scale > 1e-300):
        scale = 1.0
    sol = _solve_scaled(
        lam / scale, rho / scale, epsilon, beta, eta0 / scale, omega0 / scale, max_evaluations
    )
    sol.eta *= scale
    sol.omega *= scale
    return sol


def _solve_scaled(
    lam: np.ndarray,
    rho: np.ndarray,
    epsilon: float,
    beta: float | None,
    eta0: float,
    omega0: float,
    max_evaluations: int,
) -> DualSolution:
    dual = Dual(lam, rho, epsilon, beta)
    with_entropy = beta is not None
    n = 2 if with_entropy else 1
    lo, hi = LOG_BOUNDS

    def objective(x: np.ndarray, grad: np.ndarray) -> float:
        eta = math.exp(x[0])
        omega = math.exp(x[1]) if with_entropy else 0.0
        g, ge, go = dual.value_and_grad(eta, omega)
        if grad.size > 0:
            grad[0] = ge * eta  # chain rule for log eta
            if with_entropy:
                grad[1] = go * omega
        return g if math.isfinite(g) else 1e300

    opt = nlopt.opt(nlopt.LD_LBFGS, n)
    opt.set_lower_bounds([lo] * n)
    opt.set_upper_bounds([hi] * n)
    opt.set_min_objective(objective)
    opt.set_ftol_rel(1e-12)
    opt.set_xtol_rel(1e-10)
    opt.set_maxeval(max_evaluations)
    x0 = [
        min(max(math.log(max(eta0, 1e-20)), lo), hi),
        min(max(math.log(max(omega0, 1e-20)), lo), hi),
    ][:n]
    message = "lbfgs"
    try:
        x = opt.optimize(x0)
        eta = math.exp(x[0])
        omega = math.exp(x[1]) if with_entropy else 0.0
    except (nlopt.RoundoffLimited, nlopt.nlopt.exception, RuntimeError, ValueError) as exc:
        eta, omega, ok, kl, h = solve_profile_dual(dual)
        message = f"lbfgs failed ({type(exc).__name__}: {exc}); 1-d profile dual (brent)"
        if not ok:
            message += "; infeasible"
        mean, var = dual.distribution(eta, omega)
        return DualSolution(eta, omega, mean, var, kl, h, ok, message, dual.evaluations, True)
    ok, kl, h = dual.feasible(eta, omega)
    if not ok or not (math.isfinite(eta) and math.isfinite(omega)):
        eta, omega, ok, kl, h = _repair(dual, eta)
        message += "; constraints repaired by 1-d search" if ok else "; infeasible"
    mean, var = dual.distribution(eta, omega)
    return DualSolution(eta, omega, mean, var, kl, h, ok, message, dual.evaluations)


def solve_profile_dual(dual: Dual) -> tuple[float, float, bool, float, float]:
    """The dual's minimiser by a one-dimensional search; ``(eta, omega, ok, kl, entropy)``.

    For fixed ``eta``, ``dg/domega = H(pi) - beta`` increases with ``omega`` (the new
    covariance is ``(eta + omega) F`` and ``F`` does not depend on ``omega``), so the
    minimising ``omega*(eta) >= 0`` is the closed form of :meth:`Dual.omega_for_entropy`.
    The profile ``g(eta, omega*(eta))`` is convex (a partial minimum of the convex dual)
    with derivative ``eps - KL(pi_eta || q)`` (Danskin), hence ``KL`` decreases along it
    and the minimiser over ``log eta`` in ``LOG_BOUNDS`` is

    * the lower bound, if ``KL <= eps`` already there (KL bound inactive);
    * the root of ``KL(eta) = eps`` (Brent's method; the KL bound is then tight);
    * none (``ok`` False), if ``KL > eps`` even at the upper bound (``H(q) < beta``).

    The result is nudged upwards in ``log eta`` until :meth:`Dual.feasible` accepts it.
    """
    lo, hi = LOG_BOUNDS

    def excess(t: float) -> float:
        dual.evaluations += 1
        e = math.exp(t)
        mean, var = dual.distribution(e, dual.omega_for_entropy(e))
        kl = dual.kl(mean, var)
        return kl - dual.epsilon if math.isfinite(kl) else math.inf

    if excess(lo) <= 0.0:
        t = lo
    elif excess(hi) > 0.0:
        t = hi
    else:
        t = float(brentq(excess, lo, hi, xtol=1e-14, rtol=1e-15, maxiter=500))
        step = 1e-12
        while not dual.feasible(math.exp(t), dual.omega_for_entropy(math.exp(t)))[0] and t < hi:
            t, step = min(t + step, hi), 4.0 * step
    eta = math.exp(t)
    omega = dual.omega_for_entropy(eta)
    ok, kl, h = dual.feasible(eta, omega)
    return eta, omega, ok, kl, h


def _repair(dual: Dual, eta: float) -> tuple[float, float, bool, float, float]:
    """Smallest feasible ``eta`` (bisection in log eta) with ``omega = omega(eta)``."""

    def check(e: float) -> tuple[bool, float, float, float]:
        w = dual.omega_for_entropy(e)
        ok, kl, h = dual.feasible(e, w)
        return ok, w, kl, h

    lo = math.log(max(eta, 1e-20)) if math.isfinite(eta) else 0.0
    hi = lo
    ok, w, kl, h = check(math.exp(hi))
    while not ok and hi < LOG_BOUNDS[1]:
        lo, hi = hi, hi + 2.0
        ok, w, kl, h = check(math.exp(hi))
    if not ok:
        return math.exp(hi), w, False, kl, h
    if lo < hi:  # bisect between infeasible lo and feasible hi
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if check(math.exp(mid))[0]:
                hi = mid
            else:
                lo = mid
    ok, w, kl, h = check(math.exp(hi))
    return math.exp(hi), w, ok, kl, h
