"""Least squares on the sample pool: ridge regression on any feature map (thesis 4.1.2, eq. 4.2).

:class:`PoolLS` is the fit template, written once: whiten the pool as the map needs it
(:meth:`more.maps.FeatureMap.whitening`) and normalise the rewards
(:class:`~more.preprocessing.Preprocessing`), let the map adapt to the samples
(the low-rank map's basis), solve ``beta = argmin |H beta - y|^2 + ridge |beta_{1:}|^2``
(:func:`more.estimators.ridge.ridge_fit`; the intercept is not penalised; with ``ridge = 0``
the ordinary least-squares solution ``(X^T X)^-1 X^T y``, which the thesis prints as ``X y``)
and map the model back to the original coordinates.  It waits until the pool holds the
map's ``D`` samples.  Its forms, by the map:

* :class:`LS` (``more-ls``): the full quadratic, ``D = 1 + d + d(d+1)/2``
  (:class:`~more.maps.full.FullMap`);
* :class:`LSDiagonal`, :class:`LSBlock` (``more-ls-block``): the diagonal and the block
  quadratic by joint (:class:`~more.maps.block.BlockMap`, block-diagonal whitening);
* :class:`LSLowRank` (``more-ls-lowrank``): ``diag(a) + U S U^T``, ``U`` the principal
  Hessian directions of the pool, recomputed at every fit
  (:class:`~more.maps.lowrank.LowRankMap`);
* :class:`LSGrowing` (``cas-more``): CAS-MORE's incrementally completed quadratic
  (Hüttenrauch and Neumann 2024): linear, then diagonal, then full as the pool grows.

(Locally weighted fits, ``locality``, were measured and removed:
``docs/lab/removed-options.md``.)
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from more._validate import non_negative, positive
from more.estimators.ridge import ridge_fit
from more.features import Quadratic
from more.maps import FeatureMap
from more.maps.block import DEFAULT_BLOCK, BlockMap, block_size_for
from more.maps.full import FullMap
from more.maps.lowrank import DEFAULT_RANK, LowRankMap, rank_for
from more.pool import SamplePool
from more.preprocessing import Preprocessing
from more.surrogate import Surrogate


class PoolLS(Surrogate):
    """Ridge regression on the pool on the features of :meth:`feature_map` (module doc)."""

    def __init__(self, preprocessing: Preprocessing | None = None, *, ridge: float = 1e-6):
        super().__init__(preprocessing)
        self.ridge = non_negative(ridge, "ridge")

    def feature_map(self, dim: int, n: int) -> FeatureMap:
        """The map of a fit on ``n`` samples at ``dim``."""
        return FullMap(dim)

    def min_samples(self, dim: int) -> int:
        return self.feature_map(dim, 0).n_features

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        fmap = self.feature_map(pool.dim, len(pool))
        Z, y, wh, norm = self.preprocessing.apply(pool, mean, cov, fmap.whitening)
        fmap = fmap.adapt(Z, y, wh, cov)
        beta = ridge_fit(fmap.features(Z), y, self.ridge)
        return self.preprocessing.to_original(fmap.to_quadratic(beta), wh, norm)


class LS(PoolLS):
    """Ridge regression on the full quadratic (eq. 4.2); needs ``D = 1 + d + d(d+1)/2``."""

    name = "ls"


class LSDiagonal(PoolLS):
    """Ridge regression on the diagonal quadratic ``[1, z, z_i^2]`` (``D = 1 + 2 d``), ``z``
    standardised by the covariance's diagonal (:func:`more.maps.block.block_whitening`)."""

    name = "ls-diag"

    def feature_map(self, dim: int, n: int) -> FeatureMap:
        return BlockMap(dim, 1)


class LSBlock(PoolLS):
    """Ridge regression on the block quadratic by joint: blocks of ``block_size``
    consecutive weights (a divisor of ``d``; ``min(block_size, d)``), whitened by the
    covariance's block-diagonal part (:mod:`more.maps.block`)."""

    name = "ls-block"

    def __init__(
        self, preprocessing: Preprocessing | None = None, *, ridge: float = 1e-6,
        block_size: int = DEFAULT_BLOCK,
    ) -> None:  # fmt: skip
        super().__init__(preprocessing, ridge=ridge)
        self.block_size = block_size

    def feature_map(self, dim: int, n: int) -> FeatureMap:
        return BlockMap(dim, block_size_for(self.block_size, dim))


class LSLowRank(PoolLS):
    """Ridge regression on ``diag(a) + U S U^T`` in the diagonal whitening, ``U`` the
    ``min(rank, d)`` principal Hessian directions of the pool (:mod:`more.maps.lowrank`);
    ``rank`` 0 is :class:`LSDiagonal`."""

    name = "ls-lowrank"

    def __init__(
        self, preprocessing: Preprocessing | None = None, *, ridge: float = 1e-6,
        rank: int = DEFAULT_RANK,
    ) -> None:  # fmt: skip
        super().__init__(preprocessing, ridge=ridge)
        rank_for(rank, 1)  # validates rank
        self.rank = rank

    def feature_map(self, dim: int, n: int) -> FeatureMap:
        return LowRankMap.of_rank(dim, self.rank)


class LSGrowing(PoolLS):
    """CAS-MORE's model (module doc): the richest of linear, diagonal and full quadratic whose
    features ``D`` the pool covers ``data_ratio`` times (1.1, as the authors' code), by ridge
    regression in its own whitening (:func:`more.maps.block.block_whitening`: full Cholesky
    for linear and full, the diagonal for diagonal).

    Departures from the authors' code, decided here: the samples are whitened by the search
    distribution, not by the pool's own mean and covariance (the pool's covariance is
    singular until it holds ``d + 1`` samples and mixes the distributions of several
    iterations), and the ridge shrinks towards 0 rather than towards a prior curvature.
    ``choices`` counts the models fitted.
    """

    name = "ls-growing"

    def __init__(
        self, preprocessing: Preprocessing | None = None, *, ridge: float = 1e-6,
        data_ratio: float = 1.1,
    ) -> None:  # fmt: skip
        super().__init__(preprocessing, ridge=ridge)
        self.data_ratio = positive(data_ratio, "data_ratio")
        self.choices: Counter[str] = Counter()

    def structure(self, dim: int, n: int) -> BlockMap | None:
        """The model for ``n`` samples, None while even the linear one lacks the data."""
        best = None
        for block in (0, 1, dim):
            st = BlockMap(dim, block)
            if n >= self.data_ratio * st.n_features:
                best = st
        return best

    def min_samples(self, dim: int) -> int:
        return math.ceil(self.data_ratio * BlockMap(dim, 0).n_features)

    def feature_map(self, dim: int, n: int) -> FeatureMap:
        st = self.structure(dim, n)
        if st is None:
            raise ValueError(f"ls-growing: {n} samples are too few for the linear model")
        self.choices[st.name] += 1
        return st
