"""Episodic REPS: relative entropy policy search on the parameters of a Gaussian.

Episode-based REPS as in the survey of Deisenroth, Neumann and Peters (2013, "A Survey on
Policy Search for Robotics", sec. 2.4.2, "episode-based REPS"; Peters, Mülling and Altün
2010 for the step-based original).  Each iteration maximises the expected return of a
re-weighting ``p`` of the samples subject to ``KL(p || q) <= epsilon``, ``q`` the
sampling distribution (here uniform over the samples used).  Its solution is

    p_i  ∝  exp(R_i / eta)                                                  (weights)

with the temperature ``eta > 0`` the minimiser of the dual

    g(eta) = eta * epsilon + eta * log( (1/N) sum_i exp(R_i / eta) ),

a convex function of one variable.  It is minimised exactly here (to ``1e-10`` in
``log eta``) by scipy's bounded scalar minimisation on ``log eta`` (a monotone map of the
variable: the minimiser is the same), with the log-sum-exp evaluated stably; at the
minimiser ``KL(p || uniform) = epsilon`` whenever the bound binds (``epsilon < log N``).
The returns are scaled to the unit range first (``(R - max R) / ptp R``): the weights of
a given ``epsilon`` do not depend on that scale (``eta`` scales with it).

The new search distribution is the weighted maximum-likelihood fit (the survey's
"weighted ML estimate" of a Gaussian):

    mu' = sum_i p_i theta_i,    Sigma' = sum_i p_i (theta_i - mu')(theta_i - mu')^T,

plus ``ridge * tr(Sigma') / d * I`` (default ``ridge = 1e-8``) so that it stays positive
definite where the weights sit on fewer than ``d + 1`` samples.

Defaults and decisions (the survey leaves them to the user; said here):

* ``epsilon = 0.5``: inside the range of the survey's examples (0.1-1), and the KL bound
  of MORE's core (``more.core.MORE``), so that on a board the two differ in the update
  and not in the bound.
* ``samples`` per iteration: CMA-ES's ``4 + floor(3 ln d)`` (:func:`more.sampling.default_samples`),
  the batch of the other contestants.
* Sample reuse: the survey's practice of reusing the samples of the last iterations,
  without importance weights: the fit uses the newest ``pool_size`` samples, by default
  the fewest whole batches that hold ``2 (d + 1)`` samples (a full covariance needs more
  than ``d`` samples of weight).
* Restarts (IPOP, :class:`more.restarts.Restarts`): on MORE's convergence tests
  (:class:`more.contract.Stagnation`: every standard deviation below ``tol_std``, default
  ``1e-13 sigma``, or the returns flat to ``tol_fun``); a restart starts from the initial
  distribution with ``restart_growth`` times the samples (and the pool: the default for
  them, or a given ``pool_size`` grown alike).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.special import logsumexp

from more._validate import integer, non_negative, positive
from more.contract import Seed, TellRecord

LOG_ETA_BOUNDS = (math.log(1e-8), math.log(1e8))
"""The search interval of ``log eta`` for returns scaled to the unit range."""


def reps_weights(returns: np.ndarray, epsilon: float) -> tuple[np.ndarray, float]:
    """The REPS weights ``p`` (summing to 1) of ``returns`` and the temperature ``eta`` of
    the unit-scaled returns (module doc: the dual minimised exactly)."""
    returns = np.asarray(returns, dtype=np.float64)
    n = len(returns)
    spread = float(np.ptp(returns))
    if spread == 0.0:
        return np.full(n, 1.0 / n), math.inf
    r = (returns - returns.max()) / spread  # in [-1, 0]

    def dual(log_eta: float) -> float:
        eta = math.exp(log_eta)
        return eta * epsilon + eta * (logsumexp(r / eta) - math.log(n))

    res = minimize_scalar(dual, bounds=LOG_ETA_BOUNDS, method="bounded",
                          options={"xatol": 1e-10, "maxiter": 500})
    eta = math.exp(float(res.x))
    logw = r / eta
    w = np.exp(logw - logsumexp(logw))
    return w, eta


class REPS(TellRecord):
    """Episode-based REPS (module doc); maximises ``returns``."""

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        samples: int | None = None,
        pool_size: int | None = None,
        epsilon: float = 0.5,
        ridge: float = 1e-8,
        tol_std: float | None = None,
        tol_fun: float = 1e-12,
    ) -> None:
        self._start(dim, mean, sigma, seed)
        d = self.dim
        self.samples = self._samples(samples)
        self._pool_option = pool_size
        self.pool_size = (self.samples * math.ceil(2 * (d + 1) / self.samples)
                          if pool_size is None else integer(pool_size, "pool_size", 2))
        self.epsilon = positive(epsilon, "epsilon")
        self.ridge = non_negative(ridge, "ridge")
        self._start_stagnation(tol_std, tol_fun)
        self._cov = self.sigma0**2 * np.eye(d)
        self._X = np.empty((0, d))
        self._R = np.empty(0)
        self.last_update_info: dict = {}

    @property
    def cov(self) -> np.ndarray:
        return self._cov.copy()

    def ask(self) -> np.ndarray:
        self._asked = True
        chol = np.linalg.cholesky(self._cov)
        return self._mean + self.rng.standard_normal((self.samples, self.dim)) @ chol.T

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        X, returns = self._told(X, returns, "reps")
        if not len(returns):
            return
        self._X = np.vstack([self._X, X])[-self.pool_size:]
        self._R = np.concatenate([self._R, returns])[-self.pool_size:]
        w, eta = reps_weights(self._R, self.epsilon)
        mean = w @ self._X
        diff = self._X - mean
        cov = (w[:, None] * diff).T @ diff
        cov += self.ridge * np.trace(cov) / self.dim * np.eye(self.dim)
        self._mean, self._cov = mean, 0.5 * (cov + cov.T)
        self._stagnation.record(returns)
        self.last_update_info = {"eta": eta, "kl": float(np.sum(w * np.log(len(w) * w + 1e-300))),
                                 "pool": len(self._R)}

    def converged(self) -> str | None:
        """MORE's tests (:class:`more.contract.Stagnation`), for :class:`more.restarts.Restarts`."""
        return self._stagnation.reason(np.sqrt(np.diag(self._cov)))

    def restarted(self, growth: float) -> REPS:
        """IPOP's next search: the initial distribution, ``growth`` times the samples."""
        return REPS(self.dim, self._start_mean, self.sigma0, self.rng,
                    samples=math.ceil(self.samples * growth), epsilon=self.epsilon,
                    pool_size=None if self._pool_option is None
                    else math.ceil(self.pool_size * growth),
                    ridge=self.ridge, tol_std=self.tol_std, tol_fun=self.tol_fun)

    def stop(self) -> str | None:
        if not np.all(np.isfinite(self._cov)):
            return "diverged: non-finite covariance"
        return None
