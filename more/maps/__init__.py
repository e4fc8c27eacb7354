"""Feature maps: what a surrogate's coefficients mean (issue 29: MORE = map x estimator x update).

A :class:`FeatureMap` at dimension ``d`` owns

* its features ``phi(z)`` (:meth:`~FeatureMap.features`, a design matrix of ``n_features``
  columns, column 0 the intercept) and the whitening it is fitted in
  (:meth:`~FeatureMap.whitening`: a block map needs the covariance's block-diagonal part
  for its pattern to mean the same in ``x``, :mod:`more.maps.block`);
* its map back to a :class:`~more.features.Quadratic` (:meth:`~FeatureMap.to_quadratic`)
  and the prior mean ``R = -I`` in its coefficients (:meth:`~FeatureMap.prior_mean`);
* its carry-over between coordinate systems (:meth:`~FeatureMap.carry`): the recursive
  estimators' belief ``N(m, P)``, expressed in the whitened and normalised coordinates of
  the fit that left it, re-expressed in those of the next fit, ``z_old = A z_new + b``;
* :meth:`~FeatureMap.adapt`: the map a fit on these samples uses (itself, except for the
  low-rank map, whose basis is the samples' principal Hessian directions).

An estimator takes a :class:`MapRule`, the map's options: which map a fit at ``d`` on ``n``
samples starts from (:meth:`MapRule.at`) and the fewest samples a fit on the pool needs
(:meth:`MapRule.min_samples`).  The rules, with their options (the registry reads them from
the signatures): :class:`~more.maps.full.Full`; :class:`~more.maps.block.Linear`,
:class:`~more.maps.block.Diagonal`, :class:`~more.maps.block.Block` (``block_size``);
:class:`~more.maps.lowrank.LowRank` (``rank``); :class:`~more.maps.block.Growing`
(CAS-MORE's linear, diagonal, full as the pool grows).

The implementations: :class:`~more.maps.full.FullMap` (the full quadratic, exact
carry-over), :class:`~more.maps.block.BlockMap` (blocks of ``b`` consecutive coordinates:
``b = 1`` diagonal, ``b = 0`` linear; sparse exact carry-over) and
:class:`~more.maps.lowrank.LowRankMap` (diagonal plus a low-rank part on a basis that
changes between fits; its carry-over projects and returns the variance it adds).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:  # annotations only
    from more.features import Quadratic
    from more.whitening import Whitening

Added = tuple[np.ndarray, np.ndarray] | None
"""What a carry-over adds to the belief's variance: coefficient indices and fractions
``nu`` of the prior variance (None: nothing)."""


class FeatureMap(Protocol):
    """The features of a quadratic model and what its coefficients mean (module doc)."""

    dim: int
    n_features: int

    @property
    def name(self) -> str: ...

    def whitening(self, mean: np.ndarray, cov: np.ndarray) -> Whitening:
        """The whitening ``z = W (x - mu)`` this map is fitted in."""
        ...

    def adapt(self, Z: np.ndarray, y: np.ndarray, wh: Whitening, cov: np.ndarray) -> FeatureMap:
        """The map a fit on whitened samples ``Z``, normalised rewards ``y`` uses."""
        ...

    def features(self, Z: np.ndarray) -> np.ndarray:
        """Design matrix (n, ``n_features``)."""
        ...

    def to_quadratic(self, beta: np.ndarray) -> Quadratic:
        """Coefficients (``n_features``,) -> ``Quadratic(R, r, r0)``."""
        ...

    def prior_mean(self) -> np.ndarray:
        """The coefficients of ``R = -I``, ``r = 0``, ``r0 = 0`` (concave: we maximise)."""
        ...

    def carry(
        self, old: FeatureMap, m: np.ndarray, P: np.ndarray, A: np.ndarray, b: np.ndarray,
        scale: float, shift: float,
    ) -> tuple[np.ndarray, np.ndarray, Added]:
        """``N(m, P)`` over ``old``'s coefficients, for ``z_old = A z + b`` and rewards
        ``y_old = scale y + shift``-normalised (:mod:`more.kalman`), as a belief over this
        map's: ``m' = T m + shift e_0``, ``P' = T P T^T`` and what it adds to the variance."""
        ...


class MapRule(ABC):
    """Which feature map a fit uses, and its options (module doc); ``name`` is the suffix
    of the surrogate's name (``ls-block``; empty for the full quadratic)."""

    name = ""

    @abstractmethod
    def at(self, dim: int, n: int = 0) -> FeatureMap:
        """The map a fit at ``dim`` on ``n`` pool samples starts from (a ValueError naming
        the option where the dimension refuses it)."""

    def min_samples(self, dim: int) -> int:
        """The fewest pool samples a fit on the pool needs: the map's ``n_features``."""
        return self.at(dim).n_features


class Given(MapRule):
    """A map fixed in advance: a level of a ladder (:mod:`more.estimators.auto`)."""

    def __init__(self, fmap: FeatureMap) -> None:
        self.map = fmap
        self.name = fmap.name

    def at(self, dim: int, n: int = 0) -> FeatureMap:
        return self.map
