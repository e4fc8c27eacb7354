"""TuRBO-1: Bayesian optimisation in one trust region (Eriksson et al. 2019), on
scikit-learn's Gaussian process.

Eriksson, Pearce, Gardner, Turner and Poloczek (2019, "Scalable global optimization via
local Bayesian optimization", NeurIPS, sec. 2): a Gaussian-process model of the objective
on the points of the current run, and a hyper-rectangle, the trust region, centred on
the best point so far, of side lengths

    L_i = lambda_i L / (prod_j lambda_j)^(1/d)                               (sec. 2, TR)

(``lambda`` the GP's ARD length scales, scaled to mean 1 as the authors' code does). Each
batch of ``samples`` points is chosen by Thompson sampling: joint draws of the GP
posterior on ``n_candidates = min(100 d, 5000)`` candidates in the region (a scrambled
Sobol set, each coordinate of the centre replaced with probability ``min(20/d, 1)``), the
minimiser of each draw taken. After a batch, ``success_tolerance = 3`` successes in a row
(a new best by more than ``1e-3 |best|``) double ``L`` (at most ``length_max = 1.6``) and
``failure_tolerance = ceil(max(4/q, d/q))`` failures halve it; below ``length_min =
2^-7`` the run has converged and TuRBO-1 starts again from a new initial design of
``n_init`` points (a Latin hypercube), its data left behind. ``L`` starts at 0.8.
Inputs are scaled to the unit cube; the objective (``f = -return``) is standardised by
its median and standard deviation, as in the authors' code.

The model: a Matérn-5/2 ARD kernel times a constant, plus white noise, fitted by
maximising the marginal likelihood (scikit-learn's L-BFGS-B, no restarts) within the
authors' bounds (length scales 0.005-2, output scale 0.05-20, noise 5e-4 to 0.2).

Decisions, and why (said here):

* **Which implementation.** The authors' TuRBO (uber-research/TuRBO) is not on the
  package registry and stands on GPyTorch; BoTorch ships TuRBO only as a tutorial, not as
  an importable optimiser, and pulls PyTorch (``docs/results/field-baselines.md`` has the
  install measured). So TuRBO-1 is written here, with its published constants, on the GP
  of scikit-learn (the ``bo`` extra, ``reach-bench[bo]``), which needs no PyTorch. The
  departures from the authors' code: the GP hyperparameters by L-BFGS-B instead of 50 Adam
  steps, and exact Cholesky draws on every candidate set (their code switches to Lanczos
  above 2,000 points; here the candidate set is at most ``n_candidates``, 5,000).
* **The domain.** BO searches a box; the contract gives a Gaussian ``N(mean, sigma^2 I)``:
  the box is ``mean +- BOX_WIDTH * sigma`` per coordinate, :data:`BOX_WIDTH` = 3 (99.7 % of
  the initial distribution's mass per coordinate).  The box and the candidates' number
  are constants of the method here, not options.
* **Defaults**: the authors' README runs ``n_init = 20, batch_size = 10`` on a 10-d
  problem; here ``n_init = 2 d`` (the same at d = 10) and ``samples = 10`` (the batch).
* **Restarts** are TuRBO-1's own (a new design when ``L < length_min``), made by the one
  restart wrapper (:class:`more.restarts.Restarts`, registered without growth).

The cost: a GP fit of ``O(n^3)`` on the run's ``n`` points and a Cholesky factor of the
candidates' ``n_candidates x n_candidates`` posterior covariance per batch; the board
gives its CPU time per episode and runs it at a smaller budget.
"""

from __future__ import annotations

import importlib.util
import math
import warnings

import numpy as np

from more._validate import integer
from more.contract import Seed, TellRecord

LENGTH_INIT, LENGTH_MIN, LENGTH_MAX = 0.8, 0.5**7, 1.6
SUCCESS_TOLERANCE = 3
BOX_WIDTH = 3.0
MAX_CANDIDATES = 5000
LENGTHSCALE_BOUNDS, OUTPUTSCALE_BOUNDS, NOISE_BOUNDS = (0.005, 2.0), (0.05, 20.0), (5e-4, 0.2)


def trust_region(center: np.ndarray, lengthscales: np.ndarray, length: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The trust region's bounds in the unit cube (module doc: ``L_i``)."""
    w = lengthscales / lengthscales.mean()
    w = w / np.prod(np.power(w, 1.0 / len(w)))
    return (np.clip(center - w * length / 2, 0.0, 1.0),
            np.clip(center + w * length / 2, 0.0, 1.0))


class TuRBO(TellRecord):
    """TuRBO-1 (module doc); maximises ``returns``."""

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        n_init: int | None = None,
        samples: int = 10,
    ) -> None:
        if importlib.util.find_spec("sklearn") is None:
            raise ValueError("optimiser 'turbo': needs the scikit-learn package, which is not "
                             "installed (pip install 'reach-bench[bo]')")
        self._start(dim, mean, sigma, seed)
        d = self.dim
        self.n_init = 2 * d if n_init is None else integer(n_init, "n_init", 2)
        self.samples = integer(samples, "samples")
        self.n_candidates = min(100 * d, MAX_CANDIDATES)
        self._lower = self._start_mean - BOX_WIDTH * self.sigma0
        self._span = 2 * BOX_WIDTH * self.sigma0
        self.failure_tolerance = math.ceil(max(4 / self.samples, d / self.samples))
        self.length = LENGTH_INIT
        self._successes = self._failures = 0
        self._U = np.empty((0, d))  # this run's points in the unit cube
        self._f = np.empty(0)  # and their f = -return
        self._lengthscales = np.full(d, 0.5)

    # -- the contract --------------------------------------------------------------------
    @property
    def mean(self) -> np.ndarray:
        """The trust region's centre (the run's best point), or the box's centre."""
        if not len(self._f):
            return self._start_mean.copy()
        return self._to_x(self._U[int(np.argmin(self._f))])

    @property
    def cov(self) -> np.ndarray:
        """The trust region as a Gaussian: variance ``(L_i span / 2)^2`` per coordinate."""
        lo, hi = (np.zeros(self.dim), np.ones(self.dim)) if not len(self._f) else \
            trust_region(self._U[int(np.argmin(self._f))], self._lengthscales, self.length)
        return np.diag(((hi - lo) * self._span / 2) ** 2 + 1e-300)

    def ask(self) -> np.ndarray:
        self._asked = True
        if len(self._f) < self.n_init:
            from scipy.stats import qmc

            design = qmc.LatinHypercube(self.dim, seed=self.rng).random(self.n_init)
            return self._to_x(design[len(self._f):])
        return self._to_x(self._thompson())

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        X, returns = self._told(X, returns, "turbo")
        if not len(returns):
            return
        f_new = -returns
        if len(self._f) >= self.n_init:  # after the design: TuRBO's success counting
            best = float(self._f.min())
            if f_new.min() < best - 1e-3 * abs(best):
                self._successes, self._failures = self._successes + 1, 0
            else:
                self._successes, self._failures = 0, self._failures + 1
            if self._successes == SUCCESS_TOLERANCE:
                self.length, self._successes = min(2 * self.length, LENGTH_MAX), 0
            elif self._failures == self.failure_tolerance:
                self.length, self._failures = self.length / 2, 0
        self._U = np.vstack([self._U, np.clip((X - self._lower) / self._span, 0.0, 1.0)])
        self._f = np.concatenate([self._f, f_new])

    def converged(self) -> str | None:
        """TuRBO-1's restart signal, for :class:`more.restarts.Restarts`."""
        if self.length < LENGTH_MIN:
            return f"trust region length {self.length:.3g} below length_min 2^-7"
        return None

    def restarted(self, growth: float) -> TuRBO:
        """TuRBO-1's restart: a new design, this run's data left behind (``growth`` unused)."""
        return TuRBO(self.dim, self._start_mean, self.sigma0, self.rng, n_init=self.n_init,
                     samples=self.samples)

    def stop(self) -> str | None:
        return None

    # -- TuRBO's batch -------------------------------------------------------------------
    def _to_x(self, U: np.ndarray) -> np.ndarray:
        return self._lower + self._span * U

    def _fit(self, y: np.ndarray):
        # scikit-learn: the optional extra reach-bench[bo], imported when a batch is chosen
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

        kernel = (ConstantKernel(1.0, OUTPUTSCALE_BOUNDS)
                  * Matern(np.full(self.dim, 0.5), LENGTHSCALE_BOUNDS, nu=2.5)
                  + WhiteKernel(1e-3, NOISE_BOUNDS))
        gp = GaussianProcessRegressor(kernel, alpha=1e-8, normalize_y=False,
                                      n_restarts_optimizer=0)
        with warnings.catch_warnings():  # hyperparameters at their bounds: expected
            warnings.simplefilter("ignore")
            gp.fit(self._U, y)
        return gp

    def _thompson(self) -> np.ndarray:
        from scipy.stats import qmc

        f = self._f
        std = f.std()
        y = (f - np.median(f)) / (1.0 if std < 1e-6 else std)
        gp = self._fit(y)
        self._lengthscales = np.atleast_1d(gp.kernel_.k1.k2.length_scale).astype(float)
        center = self._U[int(np.argmin(f))]
        lo, hi = trust_region(center, self._lengthscales, self.length)
        d, n = self.dim, self.n_candidates
        with warnings.catch_warnings():  # a Sobol set of n points, n not a power of 2
            warnings.simplefilter("ignore")
            sobol = qmc.Sobol(d, scramble=True, seed=self.rng).random(n)
        pert = lo + (hi - lo) * sobol
        mask = self.rng.random((n, d)) <= min(20.0 / d, 1.0)
        empty = np.flatnonzero(~mask.any(axis=1))
        mask[empty, self.rng.integers(0, d, size=len(empty))] = True
        cand = np.where(mask, pert, center)
        mu, cov = gp.predict(cand, return_cov=True)  # the noise kernel's diagonal included
        jitter = 1e-8 * max(float(np.mean(np.diag(cov))), 1e-12)
        for _ in range(6):
            try:
                chol = np.linalg.cholesky(cov + jitter * np.eye(n))
                break
            except np.linalg.LinAlgError:
                jitter *= 10
        else:
            vals, vecs = np.linalg.eigh(cov)
            chol = vecs * np.sqrt(np.maximum(vals, 0.0))
        draws = mu[:, None] + chol @ self.rng.standard_normal((n, self.samples))
        chosen = np.empty((self.samples, d))
        for i in range(self.samples):  # each draw's minimiser, without repeats
            j = int(np.argmin(draws[:, i]))
            chosen[i] = cand[j]
            draws[j, :] = np.inf
        return chosen
