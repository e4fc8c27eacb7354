"""Random search baseline: samples a fixed ``N(mean, sigma^2 I)`` and keeps the best."""

from __future__ import annotations

import numpy as np

from more._validate import integer, seed_generator, start_distribution
from more.contract import TellRecord
from more.sampling import default_samples


class RandomSearch(TellRecord):
    """The floor every optimiser should beat: the distribution never moves."""

    def __init__(
        self,
        dim: int,
        mean: np.ndarray | None = None,
        sigma: float = 1.0,
        seed: int | np.random.Generator | None = None,
        *,
        samples: int | None = None,
    ) -> None:
        self.dim, self._mean, self.sigma = start_distribution(dim, mean, sigma)
        self.samples = default_samples(self.dim) if samples is None else integer(samples, "samples")
        self.rng = seed_generator(seed)
        self._start_record()

    @property
    def cov(self) -> np.ndarray:
        return self.sigma**2 * np.eye(self.dim)

    def ask(self) -> np.ndarray:
        """This iteration's candidates, ``(n, dim)`` (see :class:`more.registry.Optimizer`)."""
        self._asked = True
        return self._mean + self.sigma * self.rng.standard_normal((self.samples, self.dim))

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """Update on the asked ``X`` and their returns (higher is better)."""
        self._told(X, returns, "random")  # the distribution never moves: only the record

    def stop(self) -> str | None:
        """Why the search should stop, or None."""
        return None
