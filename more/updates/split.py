"""The split MORE update of CAS-MORE: mean and covariance solved apart, step size by a path.

Hüttenrauch and Neumann (2024, "Robust Black-Box Optimization for Stochastic Search and
Episodic Reinforcement Learning", JMLR 25; "CAS-MORE") replace MORE's joint update (one KL
bound shared by mean and covariance, an entropy bound from a schedule: :mod:`more.updates.joint`)
by coordinate ascent on the two:

* **Mean** (KL bound ``epsilon_mean`` on the mean step at the old covariance):
  maximise ``E_{N(mu', Sigma)}[f]`` s.t. ``1/2 (mu' - mu)^T Sigma^-1 (mu' - mu) <=
  epsilon_mean``.  In the whitened coordinates of ``q`` (``q = N(0, I)``) and the
  eigenbasis of the model's quadratic term (``f(z) = z^T diag(lam) z + rho^T z``) the
  Lagrangian gives ``m_i = rho_i / (eta - 2 lam_i)`` for ``eta > max(0, 2 max lam)``;
  ``eta = 0`` (the model's optimum) when the model is concave and its optimum lies inside
  the bound, else ``eta`` solves ``1/2 sum m_i^2 = epsilon_mean`` (monotone in ``eta``).
  The model is *not* repaired: a direction of positive curvature only needs a larger
  ``eta``, and the bound limits the step.
* **Covariance** (KL bound ``epsilon_cov`` at the old mean, no entropy term): maximise
  ``E_{N(0, S)}[f]`` s.t. ``KL(N(0, S) || N(0, I)) <= epsilon_cov`` gives ``S^-1 = I - 2
  diag(lam) / nu``, i.e. ``s_i = nu / (nu - 2 lam_i)``, ``nu > max(0, 2 max lam)``, with
  ``1/2 sum (s_i - 1 - log s_i) = epsilon_cov`` (monotone in ``nu``).  CAS-MORE's
  ``epsilon_cov = 1.5 / (10 + d^1.5)`` makes the shape learn slowly, as CMA-ES's rank-mu
  rate does.
* **Step size**: the whitened mean steps, in units of the trust region's
  radius ``sqrt(2 epsilon_mean)``, enter an evolution path ``p <- (1 - c) p + sqrt(c (2 -
  c)) dz / sqrt(2 epsilon_mean)``; its length is compared with the length ``L`` a path of
  steps at the bound would have if successive steps had the correlation ``rho_c``
  (:attr:`SplitUpdate.correlation`): ``L <- |(1 - c) L u + sqrt(c (2 - c)) v|`` with
  ``u . v = cos((1 - rho_c) pi / 2)``, from ``L = 0`` at the start, so that ``L`` grows
  with the path.  The entropy then changes by ``-beta``, ``beta = clip(1 - |p| / L,
  -max_change, max_change)`` nats: the covariance is scaled by ``exp(-2 beta / d)``.  A
  path longer than expected (steps that keep their direction) grows the distribution, a
  shorter one shrinks it.

Defaults (CAS-MORE's, as in the authors' code, ALRhub/cas-more, ``get_default_config``):
``epsilon_mean = 0.5`` (the core's ``epsilon``), ``epsilon_cov = 1.5 / (10 + d^1.5)``,
``c = 1 / (2 + d^0.7)``, ``correlation = 0.25``, ``max_change = 1`` (the last two
constants of the class, not options: the authors give them no rule).
Departure, decided here: CAS-MORE adapts the step size only once its model is the full
quadratic (before, ``p`` decays); here it adapts from the first update, because the
structured and auto surrogates of this package may never be full (d >= 32), and the
path is a statement about the mean's steps, whatever the model.

Both one-dimensional problems are solved by Brent's method in ``log eta`` / ``log nu``
(:func:`more.updates.trust_region.solve_multiplier`), to a relative tolerance of 1e-10 on
the bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from more._validate import positive
from more.updates import Proposal, UpdateFailed
from more.updates.trust_region import mean_step, solve_multiplier
from more.whitening import Whitening


def default_epsilon_cov(dim: int) -> float:
    """CAS-MORE's covariance bound ``1.5 / (10 + d^1.5)``."""
    return 1.5 / (10.0 + dim**1.5)


def default_path_c(dim: int) -> float:
    """CAS-MORE's path rate ``1 / (2 + d^0.7)``."""
    return 1.0 / (2.0 + dim**0.7)


@dataclass
class SplitStep:
    """One split update in the whitened eigenbasis: new mean, covariance eigenvalues."""

    mean: np.ndarray
    var: np.ndarray
    kl_mean: float
    kl_cov: float
    beta: float  # the entropy change is -beta (nats)
    eta: float
    nu: float
    path: np.ndarray  # the evolution path and its expected length after this update
    expected_length: float


def cov_step(lam: np.ndarray, epsilon: float) -> tuple[np.ndarray, float]:
    """``s = nu / (nu - 2 lam)`` with ``KL(N(0, diag s) || N(0, I)) <= epsilon``; ``(s, nu)``."""
    lam = np.asarray(lam, float)
    if not np.any(lam):
        return np.ones_like(lam), math.inf  # a linear model says nothing of the shape

    def kl(nu: float) -> float:
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            s = nu / (nu - 2.0 * lam)
            return 0.5 * float(np.sum(s - 1.0 - np.log(s)))

    nu = solve_multiplier(kl, max(2.0 * float(lam.max()), 0.0), epsilon)
    return nu / (nu - 2.0 * lam), nu


class SplitUpdate:
    """CAS-MORE's update (module doc): ``epsilon_cov``, ``path_c`` (None: the defaults of the
    dimension); the path's expected correlation and the largest entropy change per update
    (nats) are the authors' constants, :attr:`correlation` and :attr:`max_change`."""

    correlation = 0.25
    max_change = 1.0

    def __init__(self, epsilon_cov: float | None = None, path_c: float | None = None) -> None:
        self._epsilon_cov = None if epsilon_cov is None else positive(epsilon_cov, "epsilon_cov")
        self._c = None if path_c is None else positive(path_c, "path_c")
        if self._c is not None and self._c > 1.0:
            raise ValueError(f"path_c: expected a number in (0, 1], got {path_c!r}")
        self.dim = 0
        self.epsilon_cov = math.nan
        self.c = math.nan
        self.path = np.zeros(0)
        self.expected_length = 0.0

    def reset(self, dim: int, sigma: float) -> None:
        """A search starts: the path and its expected length start at 0."""
        self.dim = dim
        self.epsilon_cov = (
            default_epsilon_cov(dim) if self._epsilon_cov is None else self._epsilon_cov
        )
        self.c = default_path_c(dim) if self._c is None else self._c
        self.path = np.zeros(dim)
        self.expected_length = 0.0

    def step(
        self, lam: np.ndarray, rho: np.ndarray, V: np.ndarray, epsilon_mean: float
    ) -> SplitStep:
        """The update of ``q = N(0, I)`` for the model ``z^T R z + r^T z`` with ``R = V
        diag(lam) V^T`` and ``rho = V^T r``, in the eigenbasis; the path enters in the
        whitened coordinates (``V m``).  :meth:`accept` advances the path."""
        m, eta = mean_step(lam, rho, epsilon_mean)
        s, nu = cov_step(lam, self.epsilon_cov)
        kl_mean = 0.5 * float(m @ m)
        kl_cov = 0.5 * float(np.sum(s - 1.0 - np.log(s)))
        c, a = self.c, math.sqrt(self.c * (2.0 - self.c))
        path = (1.0 - c) * self.path + a * (V @ m) / math.sqrt(2.0 * epsilon_mean)
        # |(1 - c) L u + a v| for unit u, v at the angle (1 - correlation) pi / 2
        cos = math.cos((1.0 - self.correlation) * math.pi / 2.0)
        old = (1.0 - c) * self.expected_length
        length = math.sqrt(old**2 + a**2 + 2.0 * old * a * cos)
        beta = min(max(1.0 - float(np.linalg.norm(path)) / length, -self.max_change),
                   self.max_change)  # fmt: skip
        var = s * math.exp(-2.0 * beta / len(lam))
        return SplitStep(m, var, kl_mean, kl_cov, beta, eta, nu, path, length)

    def accept(self, step: SplitStep) -> None:
        """The update ``step`` was taken: its path is the path now."""
        self.path, self.expected_length = step.path, step.expected_length

    # -- the update protocol of more.updates: the core's view of CAS-MORE's update ----------
    name = "split"

    def propose(self, lam: np.ndarray, rho: np.ndarray, V: np.ndarray, wh: Whitening,
                cov: np.ndarray, epsilon: float, info: dict[str, Any]) -> Proposal:
        """:meth:`step` with the core's ``epsilon`` as the mean's bound; the model is not
        repaired (module doc)."""
        try:
            step = self.step(lam, rho, V, epsilon)
        except (ValueError, FloatingPointError, ZeroDivisionError) as exc:
            raise UpdateFailed(f"split update failed: {exc}") from exc
        info.update(kl_mean=step.kl_mean, kl_cov=step.kl_cov, beta=step.beta,
                    eta=step.eta, nu=step.nu, positive_eigenvalues=int(np.sum(lam > 0)))
        return Proposal(step.mean, step.var, step)

    def accepted(self, proposal: Proposal, step: np.ndarray, info: dict[str, Any]) -> None:
        """The core took ``proposal``: its step-size path moves (:meth:`accept`)."""
        self.accept(proposal.state)
