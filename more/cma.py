"""CMA-ES (Hansen 2006) from the ``cmaes`` package behind the optimiser interface.

``cmaes.CMA`` minimises and asks one candidate at a time: a batch ``ask`` is
``population_size`` single asks and ``tell`` passes ``-returns``.  ``cmaes`` draws from
its own ``numpy.random.RandomState``, seeded from this optimiser's Generator, so one seed
still fixes the run.  ``cov`` is ``sigma^2 C`` read from the CMA state.

Restarts: IPOP-CMA-ES (Auger and Hansen 2005, "A restart CMA evolution strategy with
increasing population size", CEC).  When ``cmaes.CMA.should_stop()`` says the search has
converged (its TolFun, TolX, no-effect and condition tests, Hansen 2016 appendix B.3), a
new ``CMA`` starts from the initial mean and sigma with ``restart_growth`` (default 2)
times the population, up to ``max_restarts`` times (None: until the budget ends; 0: the
plain CMA-ES, which then stops).  The MORE variants restart by the same rule
(:mod:`more.core`), so that neither side of the comparison keeps a converged run idle.
"""

from __future__ import annotations

import math

import numpy as np
from cmaes import CMA

from more._validate import at_least_one, finite_array, integer, restart_limit, start_distribution
from more.core import default_samples


class CMAES:
    """CMA-ES adapter (maximises ``returns``)."""

    def __init__(
        self,
        dim: int,
        mean: np.ndarray | None = None,
        sigma: float = 1.0,
        seed: int | None = None,
        *,
        population_size: int | None = None,
        max_restarts: int | None = None,
        restart_growth: float = 2.0,
    ) -> None:
        self.dim, self._start_mean, self.sigma0 = start_distribution(dim, mean, sigma)
        self.population_size = (
            default_samples(self.dim)
            if population_size is None
            else integer(population_size, "population_size", 2)
        )
        self.max_restarts = restart_limit(max_restarts)
        self.restart_growth = at_least_one(restart_growth, "restart_growth")
        self.restarts = 0
        self.rng = np.random.default_rng(seed)
        self._cma = self._new_cma()
        self.evaluations = 0
        self.best_return = -math.inf
        self.best_x: np.ndarray | None = None

    def _new_cma(self) -> CMA:
        return CMA(
            mean=np.array(self._start_mean, dtype=np.float64),
            sigma=self.sigma0,
            seed=int(self.rng.integers(2**31 - 1)),
            population_size=self.population_size,
        )

    @property
    def mean(self) -> np.ndarray:
        return np.array(self._cma.mean, dtype=np.float64)

    @property
    def cov(self) -> np.ndarray:
        return self._cma._sigma**2 * np.array(self._cma._C, dtype=np.float64)

    def ask(self) -> np.ndarray:
        return np.stack([self._cma.ask() for _ in range(self.population_size)])

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        X = finite_array(X, "X", (self.population_size, self.dim))
        returns = finite_array(returns, "returns", (self.population_size,))
        self._cma.tell([(x, -float(y)) for x, y in zip(X, returns, strict=True)])
        self.evaluations += len(returns)
        i = int(np.argmax(returns))
        if returns[i] > self.best_return:
            self.best_return, self.best_x = float(returns[i]), X[i].copy()
        exhausted = self.max_restarts is not None and self.restarts >= self.max_restarts
        if not exhausted and np.all(np.isfinite(self.cov)) and self._cma.should_stop():
            self.restarts += 1
            self.population_size = math.ceil(self.population_size * self.restart_growth)
            self._cma = self._new_cma()

    def stop(self) -> str | None:
        if not np.all(np.isfinite(self.cov)):
            return "diverged: non-finite covariance"
        if self._cma.should_stop():
            return "converged: cmaes.CMA.should_stop()"
        return None
