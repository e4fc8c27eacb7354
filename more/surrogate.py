"""The interface every surrogate shares: fit on the sample pool -> ``Quadratic(R, r, r0)``.

A surrogate is fitted on the pool in the whitened coordinates of the current search
distribution ``N(mean, cov)`` (thesis 2.6.1, 4.2.2) and on normalised rewards, and returns
the model in the original coordinates and reward scale.  The preprocessing is an object
of its own (:class:`more.preprocessing.Preprocessing`: whitening, reward transform and
clip), which every surrogate takes first; its other parameters are its own.  A new
surrogate is a subclass with ``min_samples`` and ``fit`` (and ``reset`` where it carries
state between fits); the registry then builds its options from its signature
(:func:`more.registry.table.more_variant`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np

from more.features import Quadratic
from more.preprocessing import Preprocessing

if TYPE_CHECKING:  # annotations only
    from more.pool import SamplePool


class Surrogate(ABC):
    """A quadratic surrogate ``f(x) ~ x^T R x + x^T r + r0`` learned from a sample pool."""

    name: str = "surrogate"
    selects_transform: bool = False
    """Whether :meth:`fit` can refit the pool under each candidate reward transform and
    choose by leave-one-out error: the ``"select"`` transform
    (:class:`more.transform_rules.SelectRule`)."""

    def __init__(self, preprocessing: Preprocessing | None = None) -> None:
        self.preprocessing = Preprocessing() if preprocessing is None else preprocessing
        rule = self.preprocessing.rule
        if rule.refits and not self.selects_transform:
            raise ValueError(
                f"reward_transform: {rule.name!r} refits the pool under each transform and "
                f"needs a surrogate fitted afresh by least squares (ls, ls-auto), not "
                f"{type(self).__name__}; use 'auto'"
            )

    @abstractmethod
    def min_samples(self, dim: int) -> int:
        """Fewest pool samples this surrogate needs for a fit."""

    @abstractmethod
    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        """Fit on ``pool`` given the current search distribution; original coordinates."""

    def reset(self) -> None:
        """Forget what earlier fits carried over (a restart of the search); a surrogate
        fitted afresh on every call has nothing to forget."""
        return
