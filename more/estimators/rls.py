"""Recursive least squares with a drift model on a sample pool (thesis chapter 4, Alg. 1-2),
on any feature map.

The map's coefficients follow a Gaussian random walk and are tracked with the Kalman
filter's update step (:class:`more.kalman.KalmanState`, eq. 2.8 with ``A = I``).
:meth:`RLS.fit` is the template, written once (start, carry, update): whiten as the map
needs it, let the map adapt (the low-rank basis), start from the prior or carry the belief
to the new coordinates (:meth:`more.kalman.KalmanState.carry_to`: exact for the full and
the block maps, a projection for the low-rank one; :meth:`RLS.predict`, where
:class:`more.estimators.kf.KF` adds its process noise), update over :meth:`RLS.rows`
and map the belief's mean back to the original coordinates.  The choices the thesis leaves
open, made here:

* Drift ``Q_n = q I`` per processed sample, in the whitened and normalised coordinates.
* Sample pool (thesis 4.2.1): every fit processes the whole pool, oldest first and newest
  last, on top of the state carried over from the previous fit.
* Warm start: the first fit processes everything in the pool from the prior.

The registered forms, by the map rule (:mod:`more.maps`): ``more-rls`` (the full quadratic)
and ``more-rls-lowrank`` (:class:`~more.maps.lowrank.LowRank`: exact for the
constant, the linear term and the diagonal of ``R``, the subspace part projected).  Under
the block-diagonal whitening a block belief is carried exactly, neither projected nor
restarted (:mod:`more.maps.block`), at ``O(D^2)`` per sample instead of ``O(d^4)``: the
block levels of ``more-rls-auto``'s ladder (:class:`~more.maps.block.Block`, ``block_size`` 1
the diagonal quadratic; ``more-rls-block`` and ``more-rls-diag``, RLS on one block map,
left the registry: ``docs/lab/removed-variants.md``).

The thesis's "more model noise for older samples" (4.2.1, formula missing), the pure
recursion without a pool and the restart from the prior at every fit were switches of
RLS (``age_weight``, ``use_pool``, ``carry_state``); measured and removed
(``docs/lab/removed-options.md``).
"""

from __future__ import annotations

import numpy as np

from more.features import Quadratic
from more.kalman import KalmanState, filter_options
from more.maps import FeatureMap, MapRule
from more.maps.full import Full
from more.pool import SamplePool
from more.preprocessing import Preprocessing
from more.rewards import RewardNormalizer
from more.surrogate import Surrogate
from more.whitening import Whitening


class RLS(Surrogate):
    """Recursive least squares (Kalman update, identity transition) over the sample pool: a
    Kalman belief over the coefficients of ``maps``' feature map (default the full
    quadratic), refined at every fit (module doc).

    ``drift``: ``Q_n = drift I`` per processed sample; ``noise_var``: the measurement noise;
    ``prior_var``: ``P0 = prior_var I``; ``prior_curvature`` (``kappa >= 0``): the prior
    mean's quadratic ``R0 = -kappa I`` in the whitened coordinates, the thesis's 1 by
    default, 0 the flat prior (the registry's choice by dimension and why:
    :func:`more.registry.table.recursive_prior_curvature`).
    """

    kind = "rls"

    def __init__(
        self, preprocessing: Preprocessing | None = None, maps: MapRule | None = None, *,
        drift: float = 1e-4, noise_var: float = 1.0, prior_var: float = 1.0,
        prior_curvature: float = 1.0,
    ) -> None:  # fmt: skip
        super().__init__(preprocessing)
        self.maps = Full() if maps is None else maps
        self.name = "-".join(filter(None, (self.kind, self.maps.name)))
        self.drift, self.noise_var, self.prior_var, self.prior_curvature = filter_options(
            drift, noise_var, prior_var, prior_curvature)
        self.state = KalmanState()

    def min_samples(self, dim: int) -> int:
        self.maps.at(dim)  # validates the map's options against d
        return 1

    def reset(self) -> None:
        """Forget the carried state; the next fit starts from the prior."""
        self.state.clear()

    def predict(self, wh: Whitening, norm: RewardNormalizer, fmap: FeatureMap) -> None:
        """Between fits: the belief carried to the new coordinates (and map)."""
        self.state.carry_to(wh, norm, fmap)

    def rows(self, pool: SamplePool) -> np.ndarray | slice:
        """The pool's samples a fit processes: all of them, oldest first."""
        return slice(None)

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        (method,) = self.preprocessing.rule.candidates(pool)
        return self.preprocessing.done(self.fit_with(pool, mean, cov, method), pool)

    def fit_with(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray,
                 method: str) -> Quadratic:
        """The fit under the reward transform ``method`` (the rule is not asked or told:
        :class:`~more.estimators.auto.RLSAuto` asks it once for all its levels)."""
        state = self.state
        fmap = self.maps.at(pool.dim) if state.map is None else state.map
        Z, y, wh, norm = self.preprocessing.apply(pool, mean, cov, fmap.whitening, method)
        fmap = fmap.adapt(Z, y, wh, cov)
        if state.empty:
            state.start(fmap, self.prior_var, self.prior_curvature)
        else:
            self.predict(wh, norm, fmap)
        rows = self.rows(pool)
        self.assimilate(pool, fmap.features(Z[rows]), y[rows])
        return state.settle(wh, norm)

    def assimilate(self, pool: SamplePool, H: np.ndarray, y: np.ndarray) -> None:
        """The Kalman update over the rows of ``H`` (the features of :meth:`rows`)."""
        self.state.update(H, y, self.drift, self.noise_var)


