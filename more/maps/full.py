"""The full quadratic feature map (thesis 4.1.2, eq. 4.2) with its exact carry-over.

``phi(z) = [1, z, tril(z z^T)]``, ``D = 1 + d + d(d+1)/2`` (:mod:`more.features`), in the
full Cholesky whitening: the block map of :mod:`more.maps.block` with one block of ``d``
has the same features in the same order.  Its carry-over is the exact map of
:func:`more.features.affine_feature_map` under *any* affine change of coordinates (a
quadratic stays a quadratic), as a dense product below :data:`LARGE_BELIEF_DIM` and by
the substitution itself from it on, which RLS, KF and the full level of the recursive ladder use;
:class:`~more.maps.block.BlockMap` with ``b = d`` carries the same belief through the sparse
product instead (RLS on :class:`~more.maps.block.Block` at ``d <= block_size``, the
block level of ``more-rls-auto``), whose rounding differs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from more._validate import integer
from more.features import (
    Quadratic,
    affine_feature_map,
    apply_affine_feature_map,
    beta_to_quadratic,
    n_features,
    quadratic_features,
    quadratic_to_beta,
    work_buffer,
)
from more.maps import MapRule
from more.whitening import Whitening

if TYPE_CHECKING:  # annotations only
    from more.maps import Added, FeatureMap


LARGE_BELIEF_DIM = 27
"""The dimension from which the full map's belief is carried by the substitution instead of
the dense ``D x D`` product (:meth:`FullMap.carry`) and updated with its downdates deferred
(:meth:`more.kalman.KalmanState.update`). The substitution is the faster at every d measured
(20-50: 2.3-3.3 times; d = 25: 11.3 against 4.0 ms, d = 50: 168 against 71 ms on a 2-core
AMD EPYC, one BLAS thread: ``docs/results/bench-scaling.md``, 'The full model's carry-over by
substitution'), but its rounding differs: below this dimension every run stays the dense
product's, bit for bit (the main job, the pinned iterations at d = 10 and every archived
run at d <= 25), as every other rule of issue 37 acts at d > 26 only
(:mod:`more.registry.table`)."""


class Full(MapRule):
    """The rule of the full quadratic (:mod:`more.maps`): no options."""

    def at(self, dim: int, n: int = 0) -> FullMap:
        return FullMap(dim)


class FullMap:
    """The full quadratic at ``dim`` (module doc; one block of ``dim``)."""

    name = "full"

    def __init__(self, dim: int) -> None:
        self.dim = integer(dim, "dim")
        self.block = self.dim
        self.n_features = n_features(self.dim)
        self.large = self.dim >= LARGE_BELIEF_DIM  # substitution carry, deferred update
        self._work: dict[str, np.ndarray] = {}  # the carry's temporaries, kept (carry)

    def whitening(self, mean: np.ndarray, cov: np.ndarray) -> Whitening:
        """The full Cholesky whitening (thesis 4.2.2)."""
        return Whitening.from_distribution(mean, cov)

    def adapt(self, Z: np.ndarray, y: np.ndarray, wh: Whitening, cov: np.ndarray) -> FullMap:
        """The map is fixed: itself."""
        return self

    def features(self, Z: np.ndarray) -> np.ndarray:
        """Design matrix (eq. 4.2), rows ``[1, z, tril(z z^T)]``."""
        return quadratic_features(Z)

    def to_quadratic(self, beta: np.ndarray) -> Quadratic:
        return beta_to_quadratic(beta, self.dim)

    def prior_mean(self) -> np.ndarray:
        """``R = -I`` (concave: we maximise), ``r = 0``, ``r0 = 0``."""
        return quadratic_to_beta(Quadratic(-np.eye(self.dim), np.zeros(self.dim), 0.0))

    def carry(
        self, old: FeatureMap, m: np.ndarray, P: np.ndarray, A: np.ndarray, b: np.ndarray,
        scale: float, shift: float,
    ) -> tuple[np.ndarray, np.ndarray, Added]:
        """``T = scale M(A, b)`` (:func:`more.features.affine_feature_map`), exact: the dense
        product below :data:`LARGE_BELIEF_DIM`, the substitution column by column
        (:func:`more.features.apply_affine_feature_map`, ``M (M P)^T = M P M^T`` for the
        symmetric ``P``) from it on."""
        if not self.large:
            T = scale * affine_feature_map(A, b)
            m = T @ m
            m[0] += shift
            P = T @ P @ T.T
            return m, 0.5 * (P + P.T), None
        work, D = self._work, self.n_features
        m = scale * apply_affine_feature_map(A, b, m[:, None])[:, 0]
        m[0] += shift
        MP = apply_affine_feature_map(A, b, P, work_buffer(work, "MP", (D, D)), work)
        MPt = work_buffer(work, "MPt", (D, D))
        np.copyto(MPt, MP.T)
        P = apply_affine_feature_map(A, b, MPt, MP, work)  # M (M P)^T, into MP's memory
        P *= scale * scale
        return m, 0.5 * (P + P.T), None
