"""The trust-region step of a quadratic model in whitened coordinates, and the one-dimensional
multiplier problem it reduces to.

In the eigenbasis of the model ``f(z) = z^T diag(lam) z + rho^T z`` (whitened coordinates
of the search distribution, ``q = N(0, I)``), the best point within the KL ball ``1/2 |m|^2
<= epsilon`` (the KL divergence of ``N(m, I)`` from ``q``) is ``m_i = rho_i / (eta - 2
lam_i)``: ``eta = 0`` where the model is concave and its optimum lies inside the ball, else
the ``eta > max(0, 2 max lam)`` of ``1/2 sum m_i^2 = epsilon`` (the secular equation of the
trust-region subproblem; Conn, Gould and Toint 2000, ch. 7), which decreases in ``eta``.
CAS-MORE's mean update solves it (:mod:`more.updates.split`), and so does MORE's model
optimum (:class:`more.core.MORE`, ``optimum_epsilon``).  The multiplier is found by Brent's
method in ``log eta`` to a relative tolerance of :data:`BOUND_RTOL` on the bound.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.optimize import brentq

BOUND_RTOL = 1e-10


def solve_multiplier(kl: Callable[[float], float], lower: float, bound: float) -> float:
    """The multiplier ``x > lower`` with ``kl(x) = bound`` (``kl`` decreasing); ``lower``
    itself (plus a hair) where even that is within the bound."""
    lo = lower * (1.0 + 1e-12) + 1e-300 if lower > 0 else 1e-300
    if kl(lo) <= bound:
        return lo
    hi = max(2.0 * lo, 1.0)
    while kl(hi) > bound:
        hi *= 4.0
    # kl is decreasing and continuous on (lower, inf): bracket [lo, hi], solve in log space
    t = brentq(lambda s: kl(math.exp(s)) - bound, math.log(lo), math.log(hi),
               rtol=BOUND_RTOL, xtol=1e-14)  # fmt: skip
    return math.exp(t)


def mean_step(lam: np.ndarray, rho: np.ndarray, epsilon: float) -> tuple[np.ndarray, float]:
    """``m = rho / (eta - 2 lam)`` with ``1/2 |m|^2 <= epsilon`` (module doc); ``(m, eta)``."""
    lam, rho = np.asarray(lam, float), np.asarray(rho, float)

    def kl(eta: float) -> float:
        with np.errstate(over="ignore", divide="ignore"):  # inf at the pole is the answer
            return 0.5 * float(np.sum((rho / (eta - 2.0 * lam)) ** 2))

    top = float(lam.max())
    if top < 0 and kl(0.0) <= epsilon:
        return rho / (-2.0 * lam), 0.0  # the concave model's optimum lies inside the bound
    eta = solve_multiplier(kl, max(2.0 * top, 0.0), epsilon)
    return rho / (eta - 2.0 * lam), eta
