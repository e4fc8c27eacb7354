"""The data preprocessing a surrogate fits on (thesis 2.6): whitening of the samples
(:mod:`more.whitening`) and a reward transform (:mod:`more.rewards`) chosen by a rule
(:mod:`more.transform_rules`).

:class:`Preprocessing` is what a surrogate takes, built from the options ``whiten``,
``normalize``, ``reward_transform`` and ``reward_clip``. A fit asks it for the data
(:meth:`Preprocessing.apply`: whitened samples and normalised rewards under one transform;
:meth:`Preprocessing.normalised`: the rewards under another, for a ``"select"`` fit's
second candidate without a second whitening), and maps the fitted model back
(:func:`to_original`) before it tells the rule which model it returns
(:meth:`Preprocessing.done`). Both transformations are invertible: a quadratic model
fitted in whitened coordinates maps back to the original ones exactly
(:meth:`~more.whitening.Whitening.model_to_original`); one fitted to normalised rewards
maps back to the (warped) reward scale through the affine part of the normalisation
(:meth:`~more.rewards.RewardNormalizer.model_to_original`; exact for plain
standardisation).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from more._validate import positive
from more.features import Quadratic
from more.rewards import DEFAULT_CLIP, RewardNormalizer
from more.transform_rules import TransformRule, make_rule
from more.whitening import Whitening

if TYPE_CHECKING:  # annotations only
    from more.pool import SamplePool


def to_original(model_z: Quadratic, wh: Whitening, norm: RewardNormalizer) -> Quadratic:
    """A model of normalised rewards in whitened coordinates -> the same in the original
    coordinates and (warped) reward scale."""
    return norm.model_to_original(wh.model_to_original(model_z))


class Preprocessing:
    """Whitening and reward normalisation with their options, and the transform rule.

    ``whiten``: samples in the whitened coordinates ``z = W (x - mu)`` of the current search
    distribution (thesis 2.6.1, 4.2.2; otherwise the original coordinates); ``normalize``:
    rewards through a :class:`~more.rewards.RewardNormalizer` fitted to the pool, the
    transform chosen by the rule of ``reward_transform`` (:func:`~more.transform_rules.
    make_rule`): ``"auto"`` (the default: ``"rank"`` while the surrogate predicts poorly,
    then ``"robust"``); ``"select"``: ``"rank"`` or ``"robust"`` at every fit by the
    surrogate's leave-one-out predictions (only a surrogate that fits the pool afresh,
    :attr:`more.surrogate.Surrogate.selects_transform`, takes it); or one transform,
    ``"rank"``, ``"robust"`` or ``"standardize"`` (:mod:`more.rewards`). ``reward_clip`` is
    the ``"robust"`` transform's only. :attr:`rule` holds the rule's state for one run.
    """

    def __init__(
        self,
        whiten: bool = True,
        normalize: bool = True,
        reward_transform: str = "auto",
        reward_clip: float = DEFAULT_CLIP,
    ) -> None:
        self.whiten = bool(whiten)
        self.normalize = bool(normalize)
        self.rule: TransformRule = make_rule(reward_transform)
        self.reward_transform = reward_transform
        self.reward_clip = positive(reward_clip, "reward_clip")

    @property
    def current_transform(self) -> str:
        """The transform in use (the rule's last choice)."""
        return self.rule.current

    def apply(
        self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray,
        whitening: Callable[[np.ndarray, np.ndarray], Whitening] = Whitening.from_distribution,
        method: str | None = None,
    ) -> tuple[np.ndarray, np.ndarray, Whitening, RewardNormalizer]:
        """Whitened samples, normalised rewards and the two (invertible) transformations;
        ``whitening(mean, cov)`` builds the whitening (the structured surrogates pass the
        block-diagonal one, :meth:`more.maps.FeatureMap.whitening`). ``method``: the reward
        transform, one of the rule's candidates for this fit (default: the rule's only
        candidate, :meth:`~more.transform_rules.TransformRule.candidates`)."""
        if method is None:
            candidates = self.rule.candidates(pool)
            if len(candidates) != 1:
                raise ValueError(f"reward_transform {self.rule.name!r}: a fit passes one of "
                                 f"{', '.join(candidates)}")
            (method,) = candidates
        wh = whitening(mean, cov) if self.whiten else Whitening.identity(pool.dim)
        y, norm = self.normalised(pool, method)
        return wh.transform(pool.X), y, wh, norm

    def normalised(self, pool: SamplePool, method: str) -> tuple[np.ndarray, RewardNormalizer]:
        """The pool's rewards under the transform ``method`` (with ``normalize``) and the
        normaliser: what :meth:`apply` gives beside the samples."""
        norm = (
            RewardNormalizer.fit(pool.y, method, self.reward_clip)
            if self.normalize
            else RewardNormalizer.identity()
        )
        return norm.transform(pool.y), norm

    def done(self, model: Quadratic, pool: SamplePool) -> Quadratic:
        """The fit on ``pool`` returns ``model`` (original coordinates): the rule is told
        (``"auto"`` judges the next batch with it); returns ``model``."""
        self.rule.observe(model, pool)
        return model
