"""The bookkeeping of the optimiser contract (``ask``, ``tell``, ``stop``, ``mean``,
``cov``: :class:`more.registry.Optimizer`), written once for MORE and every baseline:

* :class:`TellRecord`: the start (``_start``: the contract's ``dim``, ``mean``, ``sigma``
  and ``seed`` checked, then the record; ``_samples``, the batch; ``_start_stagnation``,
  the convergence tests), the record (``_start_record``: asked, ``evaluations``, the best
  so far ``best_return``, ``best_x``), ``_checked`` (a told batch checked: after an
  ``ask``, finite, of the right shape), ``_told`` (checked, then counted) and ``mean``;
* :func:`count`: the record brought up to date after a batch (the library's own record
  for a user of ``more``; a sweep keeps the best of a run once, in its loop,
  :mod:`suite.runner.loop`);
* :class:`Stagnation`: the convergence tests of MORE and the field's baselines.

It stands on :mod:`more._validate`, :mod:`more.sampling` and numpy only: the baselines and
the MORE core both stand on it, and it knows neither.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from more._validate import (
    check_asked,
    finite_array,
    integer,
    positive,
    seed_generator,
    start_distribution,
)
from more.sampling import default_samples

Seed = int | np.random.Generator | None
"""An optimiser's ``seed``: an integer, a generator (drawn on, as a restarted search does)
or None (fresh entropy); :func:`more._validate.seed_generator`."""


def count(record: Any, X: np.ndarray, returns: np.ndarray) -> None:
    """``record.evaluations`` and the best so far (``record.best_return``,
    ``record.best_x``) after the checked batch ``X``, ``returns`` (public fields: the
    :class:`more.restarts.Restarts` wrapper counts over its searches with it too)."""
    record.evaluations += len(returns)
    if len(returns):
        i = int(np.argmax(returns))
        if returns[i] > record.best_return:
            record.best_return = float(returns[i])
            record.best_x = np.array(X[i], dtype=np.float64)


class TellRecord:
    """The start and the record every optimiser keeps beside its distribution (module
    doc); a subclass calls :meth:`_start` (or sets ``dim``, ``_mean`` and calls
    :meth:`_start_record`) in its constructor."""

    dim: int
    samples: int
    _mean: np.ndarray

    def _start(self, dim: int, mean: np.ndarray | None, sigma: float, seed: Seed) -> None:
        """The contract's four arguments checked: ``dim``, the initial mean
        (``_start_mean``, and ``_mean``, a copy), ``sigma0`` and the one generator ``rng``;
        then the record (:meth:`_start_record`)."""
        self.dim, self._start_mean, self.sigma0 = start_distribution(dim, mean, sigma)
        self._mean = self._start_mean.copy()
        self.rng = seed_generator(seed)
        self._start_record()

    def _samples(self, samples: int | None, least: int = 2) -> int:
        """``samples`` per batch checked (an integer >= ``least``); None: CMA-ES's
        ``4 + floor(3 ln d)`` (:func:`more.sampling.default_samples`)."""
        return default_samples(self.dim) if samples is None else integer(samples, "samples",
                                                                          least)

    def _start_stagnation(self, tol_std: float | None, tol_fun: float) -> None:
        """The convergence tests (:class:`Stagnation`) at ``tol_std`` (None: ``1e-13``
        times the initial ``sigma``) and ``tol_fun``, for ``samples`` per batch."""
        self.tol_std = 1e-13 * self.sigma0 if tol_std is None else positive(tol_std, "tol_std")
        self.tol_fun = positive(tol_fun, "tol_fun")
        self._stagnation = Stagnation(self.dim, self.samples, self.tol_std, self.tol_fun)

    def _start_record(self) -> None:
        self._asked = False
        self.evaluations = 0
        self.best_return = -math.inf
        self.best_x: np.ndarray | None = None

    def _checked(self, X: np.ndarray, returns: np.ndarray, name: str, rows: int | None = None,
                 min_rows: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """``X`` (``(rows, dim)``; any number of rows, at least ``min_rows``, where ``rows``
        is None) and ``returns`` checked after an ``ask`` (``name`` in the error)."""
        check_asked(self._asked, name)
        X = finite_array(X, "X", (rows, self.dim))
        returns = finite_array(returns, "returns", (X.shape[0],))
        if X.shape[0] < min_rows:
            least = "one candidate" if min_rows == 1 else f"{min_rows} candidates"
            raise ValueError(f"X: expected at least {least}, got {X.shape[0]} rows")
        return X, returns

    def _told(self, X: np.ndarray, returns: np.ndarray, name: str, rows: int | None = None,
              min_rows: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_checked`, then :func:`count`: what most ``tell`` methods do first."""
        X, returns = self._checked(X, returns, name, rows, min_rows)
        count(self, X, returns)
        return X, returns

    @property
    def mean(self) -> np.ndarray:
        """A copy of the search distribution's mean."""
        return self._mean.copy()


class Stagnation:
    """When a search of ``dim`` and ``samples`` per iteration has converged: the same two
    tests as CMA-ES's TolX and TolFun (Hansen 2016, "The CMA evolution strategy: a
    tutorial", appendix B.3), so that every restartable search on a board restarts by one
    rule:

    * every standard deviation of the search distribution below ``tol_std``;
    * the best returns of the last ``10 + ceil(30 d / n)`` iterations and the returns of the
      latest batch within ``tol_fun * max(1, |best|)``, ``best`` the best of that window
      (or the search's best so far, where :meth:`reason` is given it: MORE's rule).
    """

    def __init__(self, dim: int, samples: int, tol_std: float, tol_fun: float) -> None:
        self.tol_std, self.tol_fun = tol_std, tol_fun
        self._best: deque[float] = deque(maxlen=10 + math.ceil(30 * dim / samples))
        self._last: np.ndarray | None = None

    @property
    def window(self) -> int:
        """TolFun's window in iterations, ``10 + ceil(30 d / n)``."""
        return int(self._best.maxlen or 0)

    def record(self, returns: np.ndarray) -> None:
        """Remember one iteration's returns."""
        if len(returns):
            self._best.append(float(np.max(returns)))
            self._last = np.asarray(returns, dtype=np.float64)

    def reason(self, std: np.ndarray, best: float | None = None) -> str | None:
        """Why the search with standard deviations ``std`` has converged, or None."""
        if float(np.max(std)) < self.tol_std:
            return f"every standard deviation below tol_std={self.tol_std:g}"
        if self._last is None or len(self._best) < self.window:
            return None
        scale = max(1.0, abs(max(self._best) if best is None else best))
        spread = max(max(self._best) - min(self._best), float(np.ptp(self._last)))
        if spread < self.tol_fun * scale:
            return (f"returns of the last {len(self._best)} iterations within "
                    f"tol_fun={self.tol_fun:g} x {scale:.3g}")
        return None
