"""Natural evolution strategies: xNES (Glasmachers et al. 2010) and SNES (Schaul et al.
2011), written here with their equations.

Both follow the natural gradient of the expected fitness with rank-based utilities
(Wierstra et al. 2014, "Natural evolution strategies", JMLR 15, sec. 3.1, eq. (14)):
with the batch sorted best first, ``k = 1..n``,

    u_k = max(0, ln(n/2 + 1) - ln k) / sum_l max(0, ln(n/2 + 1) - ln l) - 1/n.

**xNES** (Glasmachers, Schaul, Sun, Wierstra and Schmidhuber 2010, "Exponential natural
evolution strategies", GECCO, Alg. 1; JMLR 2014 Alg. 5): the search distribution is
``N(mu, sigma^2 B B^T)`` with ``det B = 1``; the batch is ``z_k = mu + sigma B s_k``,
``s_k ~ N(0, I)``, and

    G_delta = sum_k u_k s_k,   G_M = sum_k u_k (s_k s_k^T - I),
    G_sigma = tr(G_M) / d,     G_B = G_M - G_sigma I,
    mu <- mu + eta_mu sigma B G_delta,
    sigma <- sigma exp(eta_sigma G_sigma / 2),   B <- B expm(eta_B G_B / 2),

with the paper's rates ``eta_mu = 1``, ``eta_sigma = eta_B = 3 (3 + ln d) / (5 d sqrt d)``
and ``n = 4 + floor(3 ln d)`` samples.

**SNES** (Schaul, Glasmachers and Schmidhuber 2011, "High dimensions and heavy tails for
natural evolution strategies", GECCO, Alg. 1; JMLR 2014 Alg. 6): a diagonal Gaussian,
``z_k = mu + sigma * s_k`` elementwise, ``O(d)`` per sample:

    mu <- mu + eta_mu sigma * sum_k u_k s_k,
    sigma <- sigma * exp(eta_sigma / 2 * sum_k u_k (s_k^2 - 1)),

with ``eta_mu = 1``, ``eta_sigma = (3 + ln d) / (5 sqrt d)``, the same ``n``.

Why written here: of the libraries that implement them, pypop7 (0.0.82) runs its own
loop (``optimize()`` evaluates the fitness function inside ``iterate()``: an ask/tell
driver would have to override its private methods) and its XNES ignores the initial
``sigma`` (it starts from ``A = I``); evotorch stands on PyTorch, a dependency of
hundreds of MB for two updates of a few lines; nevergrad has neither.

Restarts (IPOP, :class:`more.restarts.Restarts`): on MORE's tests
(:class:`more.contract.Stagnation`), from the initial distribution with ``restart_growth``
times the samples (the restart schedule of Schaul 2011's xNES/SNES comparisons on BBOB).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from more._validate import positive
from more.contract import Seed, TellRecord


def nes_utilities(returns: np.ndarray) -> np.ndarray:
    """The rank-based utilities ``u`` of a batch (module doc), by sample: the sample of
    the highest return gets the largest; ``sum u = 0``."""
    n = len(returns)
    ranks = np.empty(n, dtype=int)
    ranks[np.argsort(-np.asarray(returns), kind="stable")] = np.arange(1, n + 1)
    raw = np.maximum(0.0, math.log(n / 2 + 1) - np.log(ranks))
    return raw / raw.sum() - 1.0 / n


class _NES(TellRecord):
    """What xNES and SNES share: the start, the samples, the rates, convergence and
    restarts.  ``eta_mean`` = 1 is both papers' rate of the mean (a constant of the
    class); ``eta_sigma`` the rate of the step size (xNES: and of the shape ``B``, the
    paper's ``eta_B = eta_sigma``), None: the paper's rate of the dimension.  A subclass
    gives the paper's rate, ``default_eta_sigma(d)``, and the initial shape of its search
    distribution, ``_start_shape()`` (XNES: ``sigma`` and ``B``; SNES: ``sigmas``)."""

    name = "nes"
    eta_mean = 1.0

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        samples: int | None = None,
        eta_sigma: float | None = None,
        tol_std: float | None = None,
        tol_fun: float = 1e-12,
    ) -> None:
        self._start(dim, mean, sigma, seed)
        self.samples = self._samples(samples)
        self._eta_sigma_option = eta_sigma
        self.eta_sigma = (self.default_eta_sigma(self.dim) if eta_sigma is None
                          else positive(eta_sigma, "eta_sigma"))
        self._start_stagnation(tol_std, tol_fun)
        self._s: np.ndarray | None = None
        self._start_shape()

    def _utilities(self, X: np.ndarray, returns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        X, returns = self._told(X, returns, self.name, self.samples)
        self._stagnation.record(returns)
        return X, nes_utilities(returns)

    def converged(self) -> str | None:
        """MORE's tests (:class:`more.contract.Stagnation`), for :class:`more.restarts.Restarts`."""
        return self._stagnation.reason(np.sqrt(np.diag(self.cov)))

    def restarted(self, growth: float):
        """IPOP's next search: the initial distribution, ``growth`` times the samples;
        the rates of the paper for the grown batch are the same (they depend on d only)."""
        return type(self)(self.dim, self._start_mean, self.sigma0, self.rng,
                          samples=math.ceil(self.samples * growth),
                          eta_sigma=self._eta_sigma_option, tol_std=self.tol_std,
                          tol_fun=self.tol_fun)

    def stop(self) -> str | None:
        if not np.all(np.isfinite(self.cov)):
            return "diverged: non-finite covariance"
        return None


class XNES(_NES):
    """xNES (module doc); maximises ``returns``."""

    name = "xnes"

    @staticmethod
    def default_eta_sigma(d: int) -> float:
        """``eta_sigma = eta_B = 3 (3 + ln d) / (5 d sqrt d)`` (Glasmachers et al. 2010)."""
        return 3 * (3 + math.log(d)) / (5 * d * math.sqrt(d))

    def _start_shape(self) -> None:
        self.sigma = self.sigma0
        self.B = np.eye(self.dim)

    @property
    def cov(self) -> np.ndarray:
        return self.sigma**2 * self.B @ self.B.T

    def ask(self) -> np.ndarray:
        self._asked = True
        self._s = self.rng.standard_normal((self.samples, self.dim))
        return self._mean + self.sigma * self._s @ self.B.T

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        X, u = self._utilities(X, returns)
        # the standard-normal coordinates of the told samples (those asked, unless changed)
        s = np.linalg.solve(self.sigma * self.B, (X - self._mean).T).T
        d = self.dim
        g_delta = u @ s
        g_m = (u[:, None] * s).T @ s - u.sum() * np.eye(d)
        g_sigma = np.trace(g_m) / d
        g_b = g_m - g_sigma * np.eye(d)
        self._mean = self._mean + self.eta_mean * self.sigma * self.B @ g_delta
        self.sigma *= math.exp(0.5 * self.eta_sigma * g_sigma)
        self.B = self.B @ expm(0.5 * self.eta_sigma * g_b)  # eta_B = eta_sigma


class SNES(_NES):
    """SNES (module doc); maximises ``returns``."""

    name = "snes"

    @staticmethod
    def default_eta_sigma(d: int) -> float:
        """``eta_sigma = (3 + ln d) / (5 sqrt d)`` (Schaul et al. 2011)."""
        return (3 + math.log(d)) / (5 * math.sqrt(d))

    def _start_shape(self) -> None:
        self.sigmas = np.full(self.dim, self.sigma0)

    @property
    def cov(self) -> np.ndarray:
        return np.diag(self.sigmas**2)

    def ask(self) -> np.ndarray:
        self._asked = True
        self._s = self.rng.standard_normal((self.samples, self.dim))
        return self._mean + self._s * self.sigmas

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        X, u = self._utilities(X, returns)
        s = (X - self._mean) / self.sigmas
        self._mean = self._mean + self.eta_mean * self.sigmas * (u @ s)
        self.sigmas = self.sigmas * np.exp(0.5 * self.eta_sigma * (u @ (s**2 - 1.0)))
