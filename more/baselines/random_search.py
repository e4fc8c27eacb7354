"""Random search baseline: samples a fixed ``N(mean, sigma^2 I)`` and keeps the best."""

from __future__ import annotations

import numpy as np

from more._validate import check_asked, finite_array, integer, seed_generator, start_distribution
from more.baselines._told import TellRecord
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
        check_asked(self._asked, "random")
        X = finite_array(X, "X", (None, self.dim))
        returns = finite_array(returns, "returns", (X.shape[0],))
        self.evaluations += len(returns)
        if len(returns):
            i = int(np.argmax(returns))
            if returns[i] > self.best_return:
                self.best_return, self.best_x = float(returns[i]), X[i].copy()

    def stop(self) -> str | None:
        """Why the search should stop, or None."""
        return None
