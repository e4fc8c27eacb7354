"""The told batch of a baseline, checked and counted (one place for what every ask/tell
search of :mod:`more.baselines` does first in ``tell``): it stands on
:mod:`more._validate` only, as the baselines do."""

from __future__ import annotations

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
