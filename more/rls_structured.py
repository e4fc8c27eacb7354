"""Recursive structured surrogates: :class:`more.rls.RLS` on a diagonal or block quadratic.

The belief ``N(m, P)`` lives over the ``D`` structured coefficients
(:class:`more.structured.BlockStructure`: ``D = 1 + 2 d`` diagonal, ``1 + d + (d/b)
b(b+1)/2`` block) and is refined by the shared Kalman update
(:meth:`more.kalman.KalmanState.update`) over the pool, oldest first, as RLS does; its
cost per sample is ``O(D^2)`` instead of ``O(d^4)``.

Carry-over between iterations.  The exact carry-over of RLS (``m' = T m + c``, ``P' = T P
T^T``) does *not* preserve a structure in the coordinates of the full Cholesky whitening:
``A^T Q A`` is full for a full ``A``.  Here the samples are whitened by the block-diagonal
part of the covariance (:func:`more.structured.block_whitening`), so ``A = W_old W_new^-1``
is block diagonal and the same exact change of coordinates maps a structured belief onto a
structured belief (:meth:`more.structured.BlockStructure.affine_map`): the belief is
carried over exactly, neither projected nor restarted from the pool.

:class:`RLSLowRank` (``more-rls-lowrank``): RLS on the low-rank-plus-diagonal quadratic
of :mod:`more.lowrank`.  Its basis ``U`` (principal Hessian directions) is recomputed at
every fit, so its carry-over (:class:`LowRankKalmanState`) is exact for the constant, the
linear term and the diagonal of ``R``, and projects the subspace part onto the new basis
(:func:`more.lowrank.carry_map`; exact when the subspace is unchanged).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from scipy import sparse

from more.features import Quadratic
from more.kalman import KalmanState
from more.lowrank import RECURSIVE_RANK, LowRankStructure, carry_map, phd_directions, rank_for
from more.pool import SamplePool
from more.preprocessing import Preprocessing, RewardNormalizer, Whitening
from more.rls import RLS
from more.structured import BlockStructure, block_size_for, structured_apply


class StructuredKalmanState(KalmanState):
    """:class:`more.kalman.KalmanState` over a structure's coefficients (module doc)."""

    def __init__(self) -> None:
        super().__init__()
        self.structure: BlockStructure | None = None

    def clear(self) -> None:
        super().clear()
        self.structure = None

    def start_structured(self, structure: BlockStructure, prior_var: float) -> None:
        """The prior ``R = -I`` restricted to the structure, ``P0 = prior_var I``."""
        self.structure = structure
        self.m = structure.prior_mean()
        self.P = prior_var * np.eye(structure.n_features)

    def carry_to(self, wh: Whitening, norm: RewardNormalizer) -> None:
        """Re-express ``N(m, P)`` in the new coordinates: exact, structure kept."""
        old_wh, old_norm, st = self.wh, self.norm, self.structure
        assert old_wh is not None and old_norm is not None and st is not None
        A = old_wh.W @ wh.W_inv  # block diagonal (module doc)
        b = old_wh.W @ (wh.mu - old_wh.mu)
        # T is sparse (a dense constant row, the rest block by block): O(nnz(T) D), not D^3
        T = sparse.csr_array((old_norm.scale / norm.scale) * st.affine_map(A, b))
        self.m = T @ self.m
        self.m[0] += (old_norm.offset - norm.offset) / norm.scale
        TP = T @ self.P
        P = (T @ TP.T).T
        self.P = np.ascontiguousarray(0.5 * (P + P.T))

    def settle(self, wh: Whitening, norm: RewardNormalizer, pre: Preprocessing) -> Quadratic:
        """After a fit: keep the coordinates, give the structured model in the original ones."""
        assert self.structure is not None and self.m is not None
        self.wh, self.norm = wh, norm
        return pre.to_original(self.structure.to_quadratic(self.m), wh, norm)


class _RLSStructured(RLS, ABC):
    """RLS (thesis Alg. 1-2, :class:`more.rls.RLS`: its options, its reset) on the features
    of a structure of blocks of :meth:`_block` weights."""

    state_type = StructuredKalmanState

    @abstractmethod
    def _block(self, dim: int) -> int:
        """The block size at ``dim`` (0 linear, 1 diagonal, ``dim`` full)."""

    def min_samples(self, dim: int) -> int:
        self._block(dim)  # validates block_size against d
        return 1

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        state = self.state
        if state.empty:
            state.start_structured(BlockStructure(pool.dim, self._block(pool.dim)), self.prior_var)
        st = state.structure
        assert st is not None
        Z, y, wh, norm = structured_apply(self.preprocessing, pool, mean, cov, st.block)
        if state.wh is not None:
            state.carry_to(wh, norm)
        state.update(st.features(Z), y, self.drift, self.noise_var)
        return state.settle(wh, norm, self.preprocessing)


class RLSDiagonal(_RLSStructured):
    """RLS on the diagonal quadratic ``[1, z, z_i^2]`` (``D = 1 + 2 d``)."""

    name = "rls-diag"

    def _block(self, dim: int) -> int:
        return 1


class RLSBlock(_RLSStructured):
    """RLS on the block quadratic by joint: blocks of ``block_size`` consecutive weights
    (a divisor of ``d``; ``min(block_size, d)``; default
    :func:`~more.structured.default_block`)."""

    name = "rls-block"

    def __init__(
        self,
        preprocessing: Preprocessing | None = None,
        *,
        drift: float = 1e-4,
        noise_var: float = 1.0,
        prior_var: float = 1.0,
        block_size: int | None = None,
    ) -> None:
        super().__init__(preprocessing, drift=drift, noise_var=noise_var, prior_var=prior_var)
        self.block_size = block_size

    def _block(self, dim: int) -> int:
        return block_size_for(self.block_size, dim)


class LowRankKalmanState(StructuredKalmanState):
    """:class:`StructuredKalmanState` over the coefficients of a
    :class:`more.lowrank.LowRankStructure`, whose basis may change between fits: the prior
    (:meth:`start_structured`) and :meth:`settle` are the same, the carry-over projects."""

    def carry_to(
        self, wh: Whitening, norm: RewardNormalizer, structure: LowRankStructure,
        prior_var: float,
    ) -> None:  # fmt: skip
        """Re-express ``N(m, P)`` in the new coordinates and on ``structure``'s basis
        (:func:`more.lowrank.carry_map`): ``m' = T m``, ``P' = T P T^T`` plus ``prior_var
        nu`` on the variances of the subspace coefficients the new basis adds."""
        old_wh, old_norm, old = self.wh, self.norm, self.structure
        assert old_wh is not None and old_norm is not None and old is not None
        A = old_wh.W @ wh.W_inv  # diagonal: both whitenings are diagonal
        b = old_wh.W @ (wh.mu - old_wh.mu)
        M, nu = carry_map(old, structure, np.diag(A).copy(), b)
        # T dense: its subspace columns are full (nnz 23-71 % at d = 200-25, rank 15), and
        # dense T P T^T was 2-6x faster than the sparse product there
        T = (old_norm.scale / norm.scale) * M
        self.m = T @ self.m
        self.m[0] += (old_norm.offset - norm.offset) / norm.scale
        P = T @ self.P @ T.T
        P = 0.5 * (P + P.T)
        s = np.arange(1 + 2 * structure.dim, structure.n_features)
        P[s, s] += prior_var * nu
        self.P = np.ascontiguousarray(P)
        self.structure, self.wh, self.norm = structure, wh, norm


class RLSLowRank(RLS):
    """RLS on ``diag(a) + U S U^T`` in the diagonal whitening, ``U`` the ``min(rank, d)``
    principal Hessian directions of the pool, recomputed at every fit
    (:mod:`more.lowrank`); ``rank`` 0 is :class:`RLSDiagonal`."""

    name = "rls-lowrank"
    state_type = LowRankKalmanState

    def __init__(
        self,
        preprocessing: Preprocessing | None = None,
        *,
        drift: float = 1e-4,
        noise_var: float = 1.0,
        prior_var: float = 1.0,
        rank: int = RECURSIVE_RANK,
    ) -> None:
        super().__init__(preprocessing, drift=drift, noise_var=noise_var, prior_var=prior_var)
        rank_for(rank, 1)  # validates rank
        self.rank = rank

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        state = self.state
        Z, y, wh, norm = structured_apply(self.preprocessing, pool, mean, cov, 1)
        cov_z = wh.W @ cov @ wh.W.T
        st = LowRankStructure(phd_directions(Z, y, cov_z, rank_for(self.rank, pool.dim)))
        if state.empty:
            state.start_structured(st, self.prior_var)
        else:
            state.carry_to(wh, norm, st, self.prior_var)
        state.update(st.features(Z), y, self.drift, self.noise_var)
        return state.settle(wh, norm, self.preprocessing)
