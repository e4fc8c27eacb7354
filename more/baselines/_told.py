"""What the ask/tell baselines of :mod:`more.baselines` share: the told batch checked and
counted (:func:`told`, what every ``tell`` does first) and the record behind it
(:class:`TellRecord`: whether the search has asked, its evaluations, its best so far, the
mean's copy). It stands on :mod:`more._validate` only, as the baselines do."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from more._validate import check_asked, finite_array


def told(opt: Any, X: np.ndarray, returns: np.ndarray, name: str,
         rows: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``X`` (``(rows, dim)``; any number of rows where ``rows`` is None) and ``returns``
    checked after an ``ask`` (``opt._asked``), then ``opt.evaluations`` and the best so far
    (``opt.best_return``, ``opt.best_x``) brought up to date."""
    check_asked(opt._asked, name)
    X = finite_array(X, "X", (rows, opt.dim))
    returns = finite_array(returns, "returns", (X.shape[0],))
    opt.evaluations += len(returns)
    if len(returns):
        i = int(np.argmax(returns))
        if returns[i] > opt.best_return:
            opt.best_return, opt.best_x = float(returns[i]), X[i].copy()
    return X, returns


class TellRecord:
    """The record every baseline keeps beside its distribution (module doc); a subclass sets
    ``dim`` and ``_mean`` and calls :meth:`_start_record` in its constructor."""

    dim: int
    _mean: np.ndarray

    def _start_record(self) -> None:
        self._asked = False
        self.evaluations = 0
        self.best_return = -math.inf
        self.best_x: np.ndarray | None = None

    @property
    def mean(self) -> np.ndarray:
        """A copy of the search distribution's mean."""
        return self._mean.copy()
