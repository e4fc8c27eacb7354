"""Convergence tests shared by the field's baselines (REPS, PoWER, PI^BB, xNES, SNES).

The same two tests as MORE's (:meth:`more.core.MORE.converged`) and CMA-ES's TolX and
TolFun (Hansen 2016, "The CMA evolution strategy: a tutorial", appendix B.3), so that
every restartable search on a board restarts by one rule:

* every standard deviation of the search distribution below ``tol_std``;
* the best returns of the last ``10 + ceil(30 d / n)`` iterations (``n`` samples per
  iteration) and the returns of the latest batch within ``tol_fun * max(1, |best|)``.

It stands on numpy only (no MORE module), as the baselines do.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np


class Stagnation:
    """``tol_std`` and ``tol_fun`` (module doc) for a search of ``dim`` and ``samples``."""

    def __init__(self, dim: int, samples: int, tol_std: float, tol_fun: float) -> None:
        self.tol_std, self.tol_fun = tol_std, tol_fun
        self._best: deque[float] = deque(maxlen=10 + math.ceil(30 * dim / samples))
        self._last: np.ndarray | None = None

    def record(self, returns: np.ndarray) -> None:
        """Remember one iteration's returns."""
        if len(returns):
            self._best.append(float(np.max(returns)))
            self._last = np.asarray(returns, dtype=np.float64)

    def reason(self, std: np.ndarray) -> str | None:
        """Why the search with standard deviations ``std`` has converged, or None."""
        if float(np.max(std)) < self.tol_std:
            return f"every standard deviation below tol_std={self.tol_std:g}"
        if self._last is None or len(self._best) < self._best.maxlen:
            return None
        scale = max(1.0, abs(max(self._best)))
        spread = max(max(self._best) - min(self._best), float(np.ptp(self._last)))
        if spread < self.tol_fun * scale:
            return (f"returns of the last {len(self._best)} iterations within "
                    f"tol_fun={self.tol_fun:g} x {scale:.3g}")
        return None
