"""PI^BB: the black-box form of policy improvement with path integrals, with covariance
adaptation.

Stulp and Sigaud (2012, "Path integral policy improvement with covariance matrix
adaptation", ICML, sec. 3-4; and "Policy improvement methods: between black-box
optimization and episodic reinforcement learning", 2012/2013, where PI^2-CMA reduced to
one cost per rollout is named PI^BB).  Each update draws ``samples`` rollouts
``theta_k ~ N(theta, Sigma)`` and weights them by their costs ``J_k = -R_k``:

    P_k = exp(-h (J_k - min J) / (max J - min J)) / sum_l exp(...),     h = 10,

then (the paper's reward-weighted averaging, with covariance matrix adaptation about the
*old* mean, as CMA-ES's rank-mu update):

    theta' = sum_k P_k theta_k,
    Sigma' = sum_k P_k (theta_k - theta)(theta_k - theta)^T,

low-pass filtered, ``Sigma' <- (1 - c) Sigma + c Sigma'`` (``c`` =
:attr:`PIBB.covar_learning_rate`), and bounded below, every eigenvalue at least
:attr:`PIBB.covar_lower_bound` times the largest (the paper's lower bound against
premature convergence, relative so that the search can still converge).  The two are
constants of the class, not options (a subclass may set others).

Defaults: those of Stulp's reference implementation (dmp_bbo, ``UpdaterPIBB``):
eliteness ``h = 10``, the diagonal of ``Sigma'`` only (``diagonal=True``), learning rate
1 (no filter), relative lower bound 0.01; ``samples = 10`` rollouts per update, the
number of the paper's experiments.  Decided here: restarts (IPOP,
:class:`more.restarts.Restarts`) on MORE's tests (:class:`more.contract.Stagnation`), from
the initial distribution with ``restart_growth`` times the samples.
"""

from __future__ import annotations

import math

import numpy as np

from more._validate import positive
from more.contract import Seed, TellRecord


def pibb_weights(returns: np.ndarray, eliteness: float) -> np.ndarray:
    """PI^BB's normalised weights ``P`` of one batch (module doc; costs ``J = -returns``)."""
    costs = -np.asarray(returns, dtype=np.float64)
    spread = float(np.ptp(costs))
    if spread == 0.0:
        return np.full(len(costs), 1.0 / len(costs))
    w = np.exp(-eliteness * (costs - costs.min()) / spread)
    return w / w.sum()


def bound_eigenvalues(cov: np.ndarray, relative: float) -> np.ndarray:
    """``cov`` with every eigenvalue raised to at least ``relative`` times the largest."""
    vals, vecs = np.linalg.eigh(cov)
    vals = np.maximum(vals, relative * vals.max())
    return (vecs * vals) @ vecs.T


class PIBB(TellRecord):
    """PI^BB (module doc); maximises ``returns``."""

    covar_learning_rate = 1.0
    covar_lower_bound = 0.01

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        samples: int = 10,
        eliteness: float = 10.0,
        diagonal: bool = True,
        tol_std: float | None = None,
        tol_fun: float = 1e-12,
    ) -> None:
        self._start(dim, mean, sigma, seed)
        self.samples = self._samples(samples)
        self.eliteness = positive(eliteness, "eliteness")
        if not isinstance(diagonal, (bool, np.bool_)):
            raise ValueError(f"diagonal: expected true or false, got {diagonal!r}")
        self.diagonal = bool(diagonal)
        self._start_stagnation(tol_std, tol_fun)
        self._cov = self.sigma0**2 * np.eye(self.dim)

    @property
    def cov(self) -> np.ndarray:
        return self._cov.copy()

    def ask(self) -> np.ndarray:
        self._asked = True
        chol = np.linalg.cholesky(self._cov)
        return self._mean + self.rng.standard_normal((self.samples, self.dim)) @ chol.T

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        X, returns = self._told(X, returns, "pibb", self.samples)
        p = pibb_weights(returns, self.eliteness)
        eps = X - self._mean  # about the old mean
        cov = (p[:, None] * eps).T @ eps
        if self.diagonal:
            cov = np.diag(np.diag(cov))
        c = self.covar_learning_rate
        cov = (1.0 - c) * self._cov + c * cov
        if self.covar_lower_bound > 0.0:
            cov = bound_eigenvalues(cov, self.covar_lower_bound)
        self._mean = p @ X
        self._cov = 0.5 * (cov + cov.T)
        self._stagnation.record(returns)

    def converged(self) -> str | None:
        """MORE's tests (:class:`more.contract.Stagnation`), for :class:`more.restarts.Restarts`."""
        return self._stagnation.reason(np.sqrt(np.diag(self._cov)))

    def restarted(self, growth: float) -> PIBB:
        """IPOP's next search: the initial distribution, ``growth`` times the samples."""
        return type(self)(self.dim, self._start_mean, self.sigma0, self.rng,
                    samples=math.ceil(self.samples * growth), eliteness=self.eliteness,
                    diagonal=self.diagonal, tol_std=self.tol_std, tol_fun=self.tol_fun)

    def stop(self) -> str | None:
        if not np.all(np.isfinite(self._cov)):
            return "diverged: non-finite covariance"
        return None
