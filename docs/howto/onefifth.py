"""A plug-in optimiser for the how-to "Place your optimiser on the v1 board".

A (1+lambda) evolution strategy with the one-fifth success rule (Rechenberg 1973; the
factors of Kern et al. 2004, "Learning probability distributions in continuous
evolutionary algorithms", sec. 3.1): lambda samples around the parent per iteration; the
best replaces the parent when it is better, and the step size grows by exp(1/3) after a
success and shrinks by exp(-1/12) after a failure, so that it stays where one
iteration in five succeeds.
"""

from __future__ import annotations

import math

import numpy as np


class OnePlusLambda:
    """(1+lambda)-ES with the one-fifth rule; maximises (the suite's returns)."""

    def __init__(self, dim: int, mean=None, sigma: float = 1.0, seed: int | None = None,
                 samples: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self.mean = np.zeros(dim) if mean is None else np.array(mean, dtype=float)
        self.sigma = float(sigma)
        self.samples = samples or 4 + int(3 * math.log(dim))  # CMA-ES's default lambda
        self.best = -math.inf

    def ask(self) -> np.ndarray:
        noise = self.rng.standard_normal((self.samples, len(self.mean)))
        return self.mean + self.sigma * noise

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        i = int(np.argmax(returns))
        if returns[i] > self.best:
            self.best, self.mean = float(returns[i]), X[i].copy()
            self.sigma *= math.exp(1 / 3)
        else:
            self.sigma *= math.exp(-1 / 12)

    @property
    def cov(self) -> np.ndarray:
        return self.sigma**2 * np.eye(len(self.mean))

    def stop(self) -> str | None:
        return "converged: step below 1e-12" if self.sigma < 1e-12 else None
