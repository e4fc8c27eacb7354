"""Random search baseline: samples a fixed ``N(mean, sigma^2 I)`` and keeps the best."""

from __future__ import annotations

import numpy as np

from more.contract import Seed, TellRecord


class RandomSearch(TellRecord):
    """The floor every optimiser should beat: the distribution never moves."""

    def __init__(
        self, dim: int, mean: np.ndarray | None = None, sigma: float = 1.0, seed: Seed = None,
        *,
        samples: int | None = None,
    ) -> None:
        self._start(dim, mean, sigma, seed)
        self.samples = self._samples(samples, 1)

    @property
    def cov(self) -> np.ndarray:
        return self.sigma0**2 * np.eye(self.dim)

    def ask(self) -> np.ndarray:
        """This iteration's candidates, ``(n, dim)`` (see :class:`more.registry.Optimizer`)."""
        self._asked = True
        return self._mean + self.sigma0 * self.rng.standard_normal((self.samples, self.dim))

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """Update on the asked ``X`` and their returns (higher is better)."""
        self._told(X, returns, "random")  # the distribution never moves: only the record

    def stop(self) -> str | None:
        """Why the search should stop, or None."""
        return None
