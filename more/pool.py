"""Sample pool: the samples of the last few iterations (thesis 4.2.1), newest last."""

from __future__ import annotations

import itertools

import numpy as np

from more._validate import integer

_BATCHES = itertools.count(1)  # names of the batches added to any pool


class SamplePool:
    """A first-in first-out store of ``(x, y)`` pairs holding at most ``max_size`` samples.

    Rows are kept in arrival order (oldest first, newest last), which is the order the
    recursive surrogate processes them in.  ``counts[i]`` says how many surrogate fits
    have used sample ``i`` so far (:meth:`mark_used`): ``counts == 0`` marks the newest
    batch, which the ``"auto"`` reward rule judges (:class:`more.transform_rules.AutoRule`)
    and RLSAuto's levels score.  ``newest_batch`` names the last batch added, uniquely in
    the process (a rule's state outlives a restart's new pool).
    """

    def __init__(self, dim: int, max_size: int) -> None:
        self.dim = integer(dim, "dim")
        self.max_size = integer(max_size, "pool_size")
        self._X = np.empty((0, self.dim))
        self._y = np.empty(0)
        self._counts = np.empty(0, dtype=np.int64)
        self.newest_batch: int | None = None

    def __len__(self) -> int:
        return len(self._y)

    @property
    def X(self) -> np.ndarray:
        """Samples (n, dim), oldest first (read-only view)."""
        v = self._X.view()
        v.flags.writeable = False
        return v

    @property
    def y(self) -> np.ndarray:
        """Rewards (n,), oldest first (read-only view)."""
        v = self._y.view()
        v.flags.writeable = False
        return v

    @property
    def counts(self) -> np.ndarray:
        """How many fits have used each sample (n,) (read-only view)."""
        v = self._counts.view()
        v.flags.writeable = False
        return v

    def add(self, X: np.ndarray, y: np.ndarray) -> None:
        """Append new samples; drop the oldest beyond ``max_size``."""
        X = np.asarray(X, dtype=np.float64).reshape(-1, self.dim)
        y = np.asarray(y, dtype=np.float64).reshape(-1)
        self._X = np.vstack([self._X, X])[-self.max_size :]
        self._y = np.concatenate([self._y, y])[-self.max_size :]
        self._counts = np.concatenate([self._counts, np.zeros(len(y), np.int64)])[-self.max_size :]
        self.newest_batch = next(_BATCHES)

    def newest(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The ``n`` newest samples and rewards."""
        n = min(n, len(self))
        return self._X[len(self) - n :], self._y[len(self) - n :]

    def mark_used(self) -> None:
        """Count one more use for every sample in the pool."""
        self._counts = self._counts + 1
