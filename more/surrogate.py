"""The interface every surrogate shares: fit on the sample pool -> ``Quadratic(R, r, r0)``.

A surrogate is fitted on the pool in the whitened coordinates of the current search
distribution ``N(mean, cov)`` (thesis 2.6.1, 4.2.2) and on normalised rewards, and returns
the model in the original coordinates and reward scale.  ``reward_transform``
(``"standardize"``, ``"robust"``, ``"rank"``) and ``reward_clip`` choose the reward
normalisation (:class:`more.preprocessing.RewardNormalizer`); the class default is plain
standardisation, the registry's MORE defaults use ``"robust"`` with clip 5.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from more._validate import positive
from more.features import Quadratic
from more.pool import SamplePool
from more.preprocessing import DEFAULT_CLIP, REWARD_TRANSFORMS, RewardNormalizer, Whitening


def locality_weights(Z: np.ndarray, locality: float | None) -> np.ndarray | None:
    """Weights ``exp(-|z|^2 / (2 locality^2 d))`` of whitened samples ``Z`` (n, d), or None.

    Locally weighted regression (Atkeson, Moore and Schaal 1997, "Locally weighted
    learning", AI Review): the fit counts a sample by its distance from the search mean,
    in units of the typical sample's ``sqrt(d)``, so that the quadratic describes the
    objective near the mean where it is trusted (``docs/more-tuning.md``, "The model's
    validity").  None (no locality): every sample counts fully.
    """
    if locality is None:
        return None
    return np.exp(-np.sum(Z**2, axis=1) / (2.0 * locality**2 * Z.shape[1]))


class Surrogate(ABC):
    """A quadratic surrogate ``f(x) ~ x^T R x + x^T r + r0`` learned from a sample pool."""

    name: str = "surrogate"

    def __init__(
        self,
        *,
        whiten: bool = True,
        normalize: bool = True,
        reward_transform: str = "standardize",
        reward_clip: float = DEFAULT_CLIP,
    ) -> None:
        self.whiten = bool(whiten)
        self.normalize = bool(normalize)
        if reward_transform not in REWARD_TRANSFORMS:
            raise ValueError(
                f"reward_transform: expected one of {', '.join(REWARD_TRANSFORMS)}, "
                f"got {reward_transform!r}"
            )
        self.reward_transform = reward_transform
        self.reward_clip = positive(reward_clip, "reward_clip")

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

    def _preprocess(
        self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, Whitening, RewardNormalizer]:
        """Whitened samples, normalised rewards and the two (invertible) transformations."""
        d = pool.dim
        if self.whiten:
            wh = Whitening.from_distribution(mean, cov)
        else:
            wh = Whitening(np.zeros(d), np.eye(d), np.eye(d), "none")
        norm = (
            RewardNormalizer.fit(pool.y, self.reward_transform, self.reward_clip)
            if self.normalize
            else RewardNormalizer.identity()
        )
        return wh.transform(pool.X), norm.transform(pool.y), wh, norm

    @staticmethod
    def _to_original(model_z: Quadratic, wh: Whitening, norm: RewardNormalizer) -> Quadratic:
        """A model of normalised rewards in whitened coordinates -> original ones."""
        return norm.model_to_original(wh.model_to_original(model_z))
