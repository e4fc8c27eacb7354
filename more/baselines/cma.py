"""CMA-ES (Hansen 2006) from the ``cmaes`` package behind the optimiser interface.

``cmaes.CMA`` minimises and asks one candidate at a time: a batch ``ask`` is ``samples``
single asks (``cmaes.CMA``'s ``population_size``) and ``tell`` passes ``-returns``.
``cmaes`` draws from its own ``numpy.random.RandomState``, seeded from this optimiser's
Generator, so one seed still fixes the run.  ``cov`` is ``sigma^2 C`` read from the CMA state.

Restarts: IPOP-CMA-ES (Auger and Hansen 2005) by the wrapper every restartable
optimiser shares (:class:`more.restarts.Restarts`, registered as ``cmaes`` with
``restart_growth`` 2).  :meth:`CMAES.converged` is ``cmaes.CMA.should_stop()`` (its
TolFun, TolX, no-effect and condition tests, Hansen 2016 appendix B.3);
:meth:`CMAES.restarted` is a new ``CMA`` from the initial mean and sigma with the
population grown, seeded from the same generator.
"""

from __future__ import annotations

import math

import numpy as np
from cmaes import CMA

from more.contract import Seed, TellRecord, count


class CMAES(TellRecord):
    """CMA-ES adapter (maximises ``returns``)."""

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        samples: int | None = None,
    ) -> None:
        self._start(dim, mean, sigma, seed)
        self.samples = self._samples(samples)
        self._cma = self._new_cma()

    def _new_cma(self) -> CMA:
        return CMA(
            mean=np.array(self._start_mean, dtype=np.float64),
            sigma=self.sigma0,
            seed=int(self.rng.integers(2**31 - 1)),
            population_size=self.samples,
        )

    @property
    def mean(self) -> np.ndarray:
        return np.array(self._cma.mean, dtype=np.float64)

    @property
    def cov(self) -> np.ndarray:
        return self._cma._sigma**2 * np.array(self._cma._C, dtype=np.float64)

    def ask(self) -> np.ndarray:
        """This iteration's candidates, ``(n, dim)`` (see :class:`more.registry.Optimizer`)."""
        self._asked = True
        return np.stack([self._cma.ask() for _ in range(self.samples)])

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """Update on the asked ``X`` and their returns (higher is better)."""
        X, returns = self._checked(X, returns, "cmaes", self.samples)
        self._cma.tell([(x, -float(y)) for x, y in zip(X, returns, strict=True)])
        count(self, X, returns)

    def converged(self) -> str | None:
        """``cmaes.CMA.should_stop()``'s verdict (what :class:`more.restarts.Restarts` asks)."""
        return "cmaes.CMA.should_stop()" if self._cma.should_stop() else None

    def restarted(self, growth: float) -> CMAES:
        """IPOP's next search: the initial distribution, ``growth`` times the population."""
        return CMAES(self.dim, self._start_mean, self.sigma0, self.rng,
                     samples=math.ceil(self.samples * growth))

    def stop(self) -> str | None:
        """Why the search should stop, or None."""
        if not np.all(np.isfinite(self.cov)):
            return "diverged: non-finite covariance"
        if self._cma.should_stop():
            return "converged: cmaes.CMA.should_stop()"
        return None
