"""PoWER: policy learning by weighting exploration with the returns (episodic form).

Kober and Peters (2011, "Policy search for motor primitives in robotics", Machine
Learning 84, sec. 3; NIPS 2008 for the first version), the episodic case where a rollout
``i`` explores with parameters ``theta_i = theta + eps_i``, ``eps_i ~ N(0, diag(s^2))``
drawn around the current ``theta``.  The EM-derived update with importance sampling over
the best rollouts so far (the paper's practice: "we only use the best sigma rollouts"):

    theta' = theta + sum_{i in best} Q_i (theta_i - theta) / sum_{i in best} Q_i,

with ``Q_i`` the rollout's return transformed to be positive; ``best``: the ``n_best``
highest returns among every rollout told so far (the published code keeps 10), each
with its stored parameters, so that ``theta_i - theta`` is its exploration relative to
the current parameters.  The exploration variance is adapted the same way (the paper's
variance update, per parameter):

    s_j'^2 = sum_{i in best} Q_i (theta_ij - theta_j)^2 / sum_{i in best} Q_i.

Decisions where the paper is vague or tied to its tasks (said here):

* Positive returns: the paper's tasks give rewards of the form ``exp(-cost)``. A black-box
  return is any real number, so ``Q_i = exp((R_i - max R) / (max R - min R))`` over the
  kept rollouts (an exponential of the unit-scaled return: the best weighs ``e`` times
  the worst; all equal where the returns are).  It is invariant to shifts and scales of
  the returns, as the ranking baselines are.
* ``samples`` per iteration: 1, as published (one rollout per update).
* The variance is adapted once ``n_best`` rollouts are kept (before that it stays the
  initial ``sigma^2``): the estimate of a variance from fewer rollouts than that is too
  noisy to shrink on.
* Restarts (IPOP, :class:`more.restarts.Restarts`): on MORE's tests
  (:class:`more.contract.Stagnation`); a restart starts from the initial distribution with
  an empty store and ``restart_growth`` times the samples per iteration.
"""

from __future__ import annotations

import math

import numpy as np

from more._validate import integer
from more.contract import Seed, TellRecord


def power_weights(returns: np.ndarray) -> np.ndarray:
    """The positive transform ``Q`` of the kept returns (module doc), not normalised."""
    returns = np.asarray(returns, dtype=np.float64)
    spread = float(np.ptp(returns))
    if spread == 0.0:
        return np.ones(len(returns))
    return np.exp((returns - returns.max()) / spread)


class PoWER(TellRecord):
    """Episodic PoWER (module doc); maximises ``returns``.  :attr:`adapt_variance`: the
    paper's variance update (a constant of the class; a subclass may fix the exploration)."""

    adapt_variance = True

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        samples: int = 1,
        n_best: int = 10,
        tol_std: float | None = None,
        tol_fun: float = 1e-12,
    ) -> None:
        self._start(dim, mean, sigma, seed)
        self.samples = self._samples(samples, 1)
        self.n_best = integer(n_best, "n_best", 2)
        self._start_stagnation(tol_std, tol_fun)
        self._var = np.full(self.dim, self.sigma0**2)
        self._X = np.empty((0, self.dim))  # the best rollouts so far, best first
        self._R = np.empty(0)

    @property
    def cov(self) -> np.ndarray:
        return np.diag(self._var)

    def ask(self) -> np.ndarray:
        self._asked = True
        eps = self.rng.standard_normal((self.samples, self.dim)) * np.sqrt(self._var)
        return self._mean + eps

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        X, returns = self._told(X, returns, "power")
        if not len(returns):
            return
        # importance sampling: keep the n_best highest returns so far (stable: older first)
        X_all = np.vstack([self._X, X])
        R_all = np.concatenate([self._R, returns])
        keep = np.argsort(-R_all, kind="stable")[: self.n_best]
        self._X, self._R = X_all[keep], R_all[keep]
        q = power_weights(self._R)
        explore = self._X - self._mean  # relative to the current parameters
        self._mean = self._mean + q @ explore / q.sum()
        if self.adapt_variance and len(self._R) >= self.n_best:
            self._var = q @ explore**2 / q.sum()
        self._stagnation.record(returns)

    def converged(self) -> str | None:
        """MORE's tests (:class:`more.contract.Stagnation`), for :class:`more.restarts.Restarts`."""
        return self._stagnation.reason(np.sqrt(self._var))

    def restarted(self, growth: float) -> PoWER:
        """IPOP's next search: the initial distribution, an empty store, ``growth`` times
        the samples per iteration."""
        return type(self)(self.dim, self._start_mean, self.sigma0, self.rng,
                          samples=math.ceil(self.samples * growth), n_best=self.n_best,
                          tol_std=self.tol_std, tol_fun=self.tol_fun)

    def stop(self) -> str | None:
        if not np.all(np.isfinite(self._var)):
            return "diverged: non-finite variance"
        return None
