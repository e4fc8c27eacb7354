"""The full quadratic feature map (thesis 4.1.2, eq. 4.2) with its dense carry-over.

``phi(z) = [1, z, tril(z z^T)]``, ``D = 1 + d + d(d+1)/2``: the block map of
:mod:`more.maps.block` with one block of ``d`` (same features, same order, the full
Cholesky whitening).  Its carry-over is the dense exact map of
:func:`more.features.affine_feature_map` under *any* affine change of coordinates (a
quadratic stays a quadratic), which RLS, KF and the full level of the recursive ladder use;
:class:`~more.maps.block.BlockMap` with ``b = d`` carries the same belief through the sparse
product instead (``more-rls-block`` at ``d <= block_size``), whose rounding differs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from more.features import affine_feature_map
from more.maps import MapRule
from more.maps.block import BlockMap

if TYPE_CHECKING:  # annotations only
    from more.maps import Added, FeatureMap


class Full(MapRule):
    """The rule of the full quadratic (:mod:`more.maps`): no options."""

    def at(self, dim: int, n: int = 0) -> FullMap:
        return FullMap(dim)


class FullMap(BlockMap):
    """The full quadratic at ``dim`` (module doc)."""

    def __init__(self, dim: int) -> None:
        super().__init__(dim, dim)

    def carry(
        self, old: FeatureMap, m: np.ndarray, P: np.ndarray, A: np.ndarray, b: np.ndarray,
        scale: float, shift: float,
    ) -> tuple[np.ndarray, np.ndarray, Added]:
        """``T = scale M(A, b)`` dense (:func:`more.features.affine_feature_map`), exact."""
        T = scale * affine_feature_map(A, b)
        m = T @ m
        m[0] += shift
        P = T @ P @ T.T
        return m, 0.5 * (P + P.T), None
