"""Reward transforms (thesis 2.6, "normalization"): a monotone warp of the pool's rewards,
then standardisation, fitted anew at every fit and inverted on the fitted model.

Reward transform (the options ``reward_transform`` and ``reward_clip``).
Thesis 2.6 names the "high range of objective values, and sharp bumps in reward from
penalties (e.g. collisions)" as the key difficulty.  On the via-point task returns span
-7e5 (arm at rest) to about -1, and a collision costs 1e4: after plain standardisation a
few penalised samples carry almost all the variance of the pool, the least-squares
quadratic fits *them*, and the bulk of the samples, where the optimum is, has a spread
of ~0.01 in normalised units.  The ``"robust"`` transform compresses the bad tail
logarithmically (:func:`soft_clip` below the pool's median minus ``clip`` robust
standard deviations) and then standardises.  5 robust deviations
(:data:`DEFAULT_CLIP`) is the smallest clip that left Rosenbrock unchanged
(``docs/lab/more-tuning.md``, "Registry defaults").  The ``"rank"`` transform (issue 31)
replaces each reward of the pool by the normal score of its rank, ``Phi^-1((r - 1/2) / n)``
(ties share their mean rank; the scores interpolated linearly between the pool's rewards,
so that the warp is a strictly increasing function), then standardises: the quadratic is
fitted to what CMA-ES's selection sees, the order of the samples, on a normal scale.  The
reaching returns span five decades (sums of squared distances) and collisions add cliffs
of 1e4: a linear fit to the returns steers worse than CMA-ES's selection of the best samples
(``docs/lab/early-phase.md``), and a fit to the scores of their ranks steers as selection
does while keeping a model (on the tuning instances, episodes to 1 cm 0.65-0.85 times
those of the log warp it replaced; held out, on hole 0.26-0.63 times, on viapoint
0.78 times for more-rls; ``docs/lab/warp-rule.md``, section
'The rank scores in the first phase').  Where the returns are
what a quadratic fits (the smooth test functions) the ranks only bend them: the
pool-fitted variants take up to 2.6 times the robust transform's evaluations on the
sphere and the ellipsoid.  ``"auto"`` (the
default, :class:`more.transform_rules.AutoRule`) takes the rank scores until the
surrogate's last model ranks the new batches well, then ``"robust"`` for the rest of the
run; the rule and the measurements behind it are in ``docs/lab/warp-rule.md``.  The log
warp that ``"auto"`` used before (issues 22 and 31, compression from the pool's best reward
down) was measured and removed (``docs/lab/removed-options.md``).

The transforms are objects (:class:`Standardise`, :class:`Robust`, :class:`Rank`,
:func:`reward_transform` by name) whose ``fit(y)`` gives the fitted, invertible
:class:`RewardNormalizer`; which one a fit uses is the choice rule's
(:mod:`more.transform_rules`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Protocol

import numpy as np
from scipy.special import ndtri
from scipy.stats import rankdata

from more.features import Quadratic

REWARD_TRANSFORMS = ("standardize", "robust", "rank")
"""Names of the reward preprocessings of :meth:`RewardNormalizer.fit` (``method``)."""

DEFAULT_CLIP = 5.0
"""Where the ``"robust"`` transform starts compressing, in robust standard deviations."""

def soft_clip(u: np.ndarray, c: float) -> np.ndarray:
    """Identity on ``u >= -c``, logarithmic below: ``-c - log(1 - c - u)`` for ``u < -c``.

    One-sided (we maximise: only the *bad* tail, e.g. collision penalties, is
    compressed; the best samples keep their values).  Strictly increasing, continuous
    with a continuous first derivative (slope 1 at ``u = -c``), and invertible
    (:func:`soft_clip_inverse`).
    """
    u = np.asarray(u, dtype=np.float64)
    return np.where(u >= -c, u, -c - np.log1p(np.maximum(-c - u, 0.0)))


def soft_clip_inverse(v: np.ndarray, c: float) -> np.ndarray:
    """Inverse of :func:`soft_clip`."""
    v = np.asarray(v, dtype=np.float64)
    return np.where(v >= -c, v, -c - np.expm1(np.maximum(-c - v, 0.0)))


@dataclass(frozen=True)
class RewardNormalizer:
    """Reward preprocessing ``y_n = (w(y) - offset) / scale`` (thesis 2.6, "normalization").

    A monotone *warp* ``w`` in reward units followed by standardisation: ``offset`` and
    ``scale`` are the mean and standard deviation of the warped pool rewards (``scale`` 1
    when they are all equal).  ``method`` (see :meth:`fit`) picks the warp, built from
    the pool's median ``center`` and robust spread ``spread`` (interquartile range /
    1.349, the standard deviation for normal rewards; the standard deviation when the IQR
    vanishes):

    * ``"standardize"``: ``w`` the identity (plain standardisation).
    * ``"robust"``: ``w(y) = center + spread * soft_clip((y - center) / spread, clip)``,
      the identity for ``y >= center - clip * spread`` and logarithmic below
      (:func:`soft_clip`): rewards far *below* the median, such as collision penalties,
      are compressed, so a penalty of 1e4 counts like ``clip + log(1e4 / spread)``
      robust deviations and a handful of them no longer dominates the least-squares fit
      of a quadratic; the upper tail (the samples we climb towards) is untouched.

    * ``"rank"``: ``w`` the pool's normal scores of ranks, ``Phi^-1((r_i - 1/2) / n)`` at
      the pool's rewards ``y_i`` (``r_i`` the rank, ties their mean rank; Hazen's
      plotting position, the choice of the field's rank-based weights being as arbitrary),
      linear between them and, beyond the pool's range, continued with the slope of the
      outermost segment, so that the warp is defined and strictly increasing everywhere
      (``knots_y``, ``knots_w``).  It depends on the pool only through the order of its
      rewards.

    Every ``w`` is strictly increasing on distinct rewards and invertible
    (:meth:`inverse`).  ``RewardNormalizer.identity()`` leaves rewards unchanged.
    :meth:`model_to_original` and the RLS carry-over use the affine part ``offset``,
    ``scale`` only: exact for ``"standardize"`` and, for ``"robust"``, wherever the warp
    is the identity; MORE's update depends on the model only up to a positive affine
    change of the reward, so the warp's shape is what matters.
    """

    offset: float
    scale: float
    method: str = "standardize"
    center: float = 0.0
    spread: float = 1.0
    clip: float = DEFAULT_CLIP
    knots_y: np.ndarray | None = field(default=None, compare=False, repr=False)
    knots_w: np.ndarray | None = field(default=None, compare=False, repr=False)

    @classmethod
    def fit(cls, y: np.ndarray, method: str, clip: float = DEFAULT_CLIP) -> RewardNormalizer:
        """The transform ``method`` fitted to the (pool's) rewards ``y``
        (:func:`reward_transform`'s object of that name)."""
        return reward_transform(method, clip).fit(np.asarray(y, dtype=np.float64))

    @staticmethod
    def _interp(v: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """The piecewise-linear function through ``(xs, ys)`` (increasing), continued
        linearly beyond both ends with the outermost slopes (slope 1 with one knot)."""
        if len(xs) == 1:
            return ys[0] + (v - xs[0])
        out = np.interp(v, xs, ys)
        lo, hi = v < xs[0], v > xs[-1]
        out[lo] = ys[0] + (v[lo] - xs[0]) * (ys[1] - ys[0]) / (xs[1] - xs[0])
        out[hi] = ys[-1] + (v[hi] - xs[-1]) * (ys[-1] - ys[-2]) / (xs[-1] - xs[-2])
        return out

    @classmethod
    def identity(cls) -> RewardNormalizer:
        """No normalisation."""
        return cls(0.0, 1.0)

    def warp(self, y: np.ndarray) -> np.ndarray:
        """The monotone warp ``w`` (reward units)."""
        y = np.asarray(y, dtype=np.float64)
        if self.method == "robust":
            return self.center + self.spread * soft_clip((y - self.center) / self.spread, self.clip)
        if self.method == "rank":
            return self._interp(np.atleast_1d(y), self.knots_y, self.knots_w).reshape(y.shape)
        return y

    def unwarp(self, w: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`warp`."""
        w = np.asarray(w, dtype=np.float64)
        if self.method == "robust":
            u = soft_clip_inverse((w - self.center) / self.spread, self.clip)
            return self.center + self.spread * u
        if self.method == "rank":
            return self._interp(np.atleast_1d(w), self.knots_w, self.knots_y).reshape(w.shape)
        return w

    def transform(self, y: np.ndarray) -> np.ndarray:
        """``y -> (w(y) - offset) / scale``."""
        return (self.warp(y) - self.offset) / self.scale

    def inverse(self, y_n: np.ndarray) -> np.ndarray:
        """``y_n -> w^-1(offset + scale * y_n)``."""
        return self.unwarp(self.offset + self.scale * np.asarray(y_n, dtype=np.float64))

    def model_to_original(self, model: Quadratic) -> Quadratic:
        """A model of normalised rewards -> a model of the warped rewards ``w(y)``.

        For ``"standardize"`` (``w`` the identity) the model of the original rewards.
        """
        R, r, r0 = model
        return Quadratic(self.scale * R, self.scale * r, self.scale * r0 + self.offset)


def _moments(v: np.ndarray) -> tuple[float, float]:
    """Mean and standard deviation of ``v`` (the deviation 1 where it vanishes)."""
    scale = float(np.std(v))
    if not np.isfinite(scale) or scale <= 1e-300:
        scale = 1.0
    return float(np.mean(v)), scale


class RewardTransform(Protocol):
    """A reward transform: ``fit(y)`` gives the :class:`RewardNormalizer` of the rewards ``y``."""

    name: str

    def fit(self, y: np.ndarray) -> RewardNormalizer: ...


@dataclass(frozen=True)
class Standardise:
    """``"standardize"``: the warp is the identity (plain standardisation)."""

    name: ClassVar[str] = "standardize"

    def fit(self, y: np.ndarray) -> RewardNormalizer:
        return RewardNormalizer(*_moments(y))


@dataclass(frozen=True)
class Robust:
    """``"robust"``: the bad tail compressed beyond ``clip`` robust deviations below the
    median (:func:`soft_clip`), then standardised."""

    clip: float = DEFAULT_CLIP
    name: ClassVar[str] = "robust"

    def fit(self, y: np.ndarray) -> RewardNormalizer:
        q25, q50, q75 = np.percentile(y, [25.0, 50.0, 75.0])
        spread = float(q75 - q25) / 1.349
        if not np.isfinite(spread) or spread <= 1e-300:
            spread = _moments(y)[1]
        base = RewardNormalizer(0.0, 1.0, self.name, float(q50), spread, float(self.clip))
        offset, scale = _moments(base.warp(y))
        return RewardNormalizer(offset, scale, self.name, base.center, spread, float(self.clip))


@dataclass(frozen=True)
class Rank:
    """``"rank"``: the normal scores of the rewards' ranks in the pool, then standardised."""

    name: ClassVar[str] = "rank"

    def fit(self, y: np.ndarray) -> RewardNormalizer:
        scores = ndtri((rankdata(y) - 0.5) / len(y))
        knots_y, first = np.unique(y, return_index=True)
        base = RewardNormalizer(0.0, 1.0, self.name, knots_y=knots_y, knots_w=scores[first])
        offset, scale = _moments(base.warp(y))
        return RewardNormalizer(offset, scale, self.name, knots_y=base.knots_y,
                                knots_w=base.knots_w)


_TRANSFORMS: dict[str, type] = {"standardize": Standardise, "robust": Robust, "rank": Rank}


def reward_transform(name: str, clip: float = DEFAULT_CLIP) -> RewardTransform:
    """The reward transform called ``name`` (of :data:`REWARD_TRANSFORMS`); ``clip`` is the
    ``"robust"`` transform's only."""
    if name not in _TRANSFORMS:
        raise ValueError(f"reward_transform: expected one of {', '.join(REWARD_TRANSFORMS)}, "
                         f"got {name!r}")
    return Robust(clip) if name == "robust" else _TRANSFORMS[name]()
