"""The block feature map: linear, diagonal, block-diagonal by joint (and full, with a sparse carry).

A structured quadratic is ``f(z) = z^T R z + z^T r + r0`` with ``R`` restricted to a
block-diagonal pattern: ``d`` coordinates in consecutive blocks of ``b`` (the DMP's layout:
one block of ``basis`` weights per joint, ``dmp.core``).  The regression features are

    phi(z) = [1, z, tril_1(z z^T), ..., tril_K(z z^T)],   D = 1 + d + sum_k b_k (b_k + 1) / 2

(``tril_k``: the entries ``z_i z_j``, ``i >= j``, of block ``k``, in ``numpy.tril_indices``
order), so that

* ``b = 1`` is the **diagonal** quadratic, features ``[1, z, z_i^2]``, ``D = 1 + 2 d``;
* ``1 < b < d`` is the **block** quadratic, ``D = 1 + d + (d / b) b (b + 1) / 2``
  (``1 + 25 + 5 * 15 = 101`` at d = 25, b = 5, against 351 for the full one);
* ``b = d`` is the full quadratic of :mod:`more.features` (same features, same order;
  :class:`more.maps.full.FullMap` is that map with its own exact carry-over);
* ``b = 0`` is the **linear** model ``[1, z]`` (``D = 1 + d``), used by the auto ladder.

The coefficient of ``z_i^2`` is ``R_ii`` and that of ``z_i z_j`` (``i > j``) is ``2 R_ij``,
as in :mod:`more.features`.

**Coordinates.**  MORE fits in the whitened coordinates ``z = W (x - mu)`` of its search
distribution.  With the full Cholesky whitening a block (or diagonal) pattern in ``z`` is
not one in ``x`` once the covariance is full, and the pattern then means nothing about
the joints.  :func:`block_whitening` therefore whitens by the **block-diagonal part** of
the covariance, ``W = blockdiag(C_k^-1)``, ``C_k C_k^T = Sigma_kk``: ``W`` is block
diagonal, so a block model in ``z`` is a block model in ``x`` exactly (``R_x = W^T R_z
W``), and each block's samples are still white.  Two further reasons:

* while the search keeps a block-diagonal covariance (from ``sigma^2 I``, every update
  with a block model gives one: ``Sigma' ~ (eta Sigma^-1 - 2 R)^-1`` stays block diagonal),
  ``blockdiag(Sigma)`` is ``Sigma`` and this is the full Cholesky whitening: the structure
  in ``z`` that CAS-MORE uses for its diagonal model;
* the recursive surrogates carry their belief between iterations by the exact change of
  coordinates ``z_old = A z_new + c`` (:meth:`more.kalman.KalmanState.carry_to`); with
  block-diagonal ``W``'s, ``A = W_old W_new^-1`` is block diagonal and ``A^T Q A`` keeps
  ``Q``'s pattern, so the carry-over maps the structured family onto itself *exactly*
  (:meth:`BlockMap.affine_map`, :meth:`BlockMap.carry`): no projection and no restart of
  the recursion.

The MORE update itself (:mod:`more.core`) takes the model in ``x`` and is the same closed
form for every structure: the dual stays exact, the KL and entropy bounds hold.
"""

from __future__ import annotations

import math
from collections import Counter
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from scipy import sparse

from more._validate import integer
from more.features import Quadratic, affine_feature_map
from more.maps import MapRule
from more.whitening import Whitening

if TYPE_CHECKING:  # annotations only
    from more.maps import Added, FeatureMap

DEFAULT_BLOCK = 5
"""The preferred block size: the basis functions per joint of the 5 x 5 DMP (d = 25)."""


def default_block(dim: int) -> int:
    """The block size when none is given: the largest divisor of ``d`` not above
    :data:`DEFAULT_BLOCK`. That is 5 wherever 5 divides ``d`` (a DMP of 5 basis functions
    per joint, ``d = joints x 5``), ``d`` itself below 5 (the full quadratic, as
    ``min(5, d)``), and otherwise a block that fits the objective: 4 at ``d = 8``, 1 (the
    diagonal model) at a prime ``d`` such as 7; a test function has no joints."""
    d = integer(dim, "dim")
    return max(b for b in range(1, min(DEFAULT_BLOCK, d) + 1) if d % b == 0)


def block_size_for(block_size: int | None, dim: int) -> int:
    """``min(block_size, d)``, refused unless it divides ``d`` (a ValueError naming both);
    None: :func:`default_block`."""
    if block_size is None:
        return default_block(dim)
    b = integer(block_size, "block_size")
    b = min(b, dim)
    if dim % b:
        raise ValueError(
            f"block_size: expected a divisor of dim={dim} (the weights per joint of a DMP, "
            f"d = joints x basis), got {block_size}"
        )
    return b


class Linear(MapRule):
    """The rule of the linear model ``[1, z]`` (block 0; :mod:`more.maps`)."""

    name = "linear"

    def at(self, dim: int, n: int = 0) -> BlockMap:
        return BlockMap(dim, 0)


class Diagonal(MapRule):
    """The rule of the diagonal quadratic ``[1, z, z_i^2]`` (block 1; :mod:`more.maps`)."""

    name = "diag"

    def at(self, dim: int, n: int = 0) -> BlockMap:
        return BlockMap(dim, 1)


class Block(MapRule):
    """The rule of the block quadratic by joint: blocks of ``block_size`` consecutive
    weights (a divisor of ``d``; ``min(block_size, d)``; :func:`block_size_for`; None, the
    default: :func:`default_block`)."""

    name = "block"

    def __init__(self, *, block_size: int | None = None) -> None:
        self.block_size = block_size

    def at(self, dim: int, n: int = 0) -> BlockMap:
        return BlockMap(dim, block_size_for(self.block_size, dim))


class Growing(MapRule):
    """CAS-MORE's incrementally completed quadratic (Hüttenrauch and Neumann 2024): the
    richest of linear, diagonal and full whose features ``D`` the pool covers ``data_ratio``
    times (1.1, as the authors' code: a constant of the class), each in its own whitening
    (full Cholesky for linear and full, the diagonal for diagonal).  ``choices`` counts the
    maps taken."""

    name = "growing"
    data_ratio = 1.1

    def __init__(self) -> None:
        self.choices: Counter[str] = Counter()

    def structure(self, dim: int, n: int) -> BlockMap | None:
        """The map for ``n`` samples, None while even the linear one lacks the data."""
        best = None
        for block in (0, 1, dim):
            st = BlockMap(dim, block)
            if n >= self.data_ratio * st.n_features:
                best = st
        return best

    def at(self, dim: int, n: int = 0) -> BlockMap:
        st = self.structure(dim, n)
        if st is None:
            raise ValueError(f"ls-growing: {n} samples are too few for the linear model")
        self.choices[st.name] += 1
        return st

    def min_samples(self, dim: int) -> int:
        return math.ceil(self.data_ratio * BlockMap(dim, 0).n_features)


class BlockMap:
    """The feature map of a block quadratic with blocks of ``block`` consecutive coordinates
    (``block`` 0: linear; 1: diagonal; ``dim``: full; module doc)."""

    def __init__(self, dim: int, block: int) -> None:
        self.dim = integer(dim, "dim")
        self.block = int(block)
        if self.block < 0 or self.block > dim or (self.block and dim % self.block):
            raise ValueError(f"block: expected 0 or a divisor of dim={dim}, got {block}")
        d, b = self.dim, self.block
        if b == 0:
            self.I = self.J = np.zeros(0, dtype=np.intp)
        else:
            li, lj = np.tril_indices(b)
            starts = np.arange(0, d, b)
            self.I = (starts[:, None] + li[None, :]).ravel()
            self.J = (starts[:, None] + lj[None, :]).ravel()
        self.n_features = 1 + d + len(self.I)

    @property
    def name(self) -> str:
        if self.block == 0:
            return "linear"
        if self.block == 1:
            return "diagonal"
        return "full" if self.block == self.dim else f"block{self.block}"

    def whitening(self, mean: np.ndarray, cov: np.ndarray) -> Whitening:
        """:func:`block_whitening` by this map's blocks (module doc)."""
        return block_whitening(mean, cov, self.block)

    def adapt(self, Z: np.ndarray, y: np.ndarray, wh: Whitening, cov: np.ndarray) -> BlockMap:
        """The map is fixed by its blocks: itself."""
        return self

    def features(self, Z: np.ndarray) -> np.ndarray:
        """Design matrix (n, D): rows ``[1, z, z_I z_J]``."""
        Z = np.atleast_2d(Z)
        return np.hstack([np.ones((len(Z), 1)), Z, Z[:, self.I] * Z[:, self.J]])

    def to_quadratic(self, beta: np.ndarray) -> Quadratic:
        """Coefficients (D,) -> ``Quadratic(R, r, r0)`` (``R`` zero outside the blocks)."""
        d = self.dim
        R = np.zeros((d, d))
        R[self.I, self.J] = beta[1 + d :]
        R = 0.5 * (R + R.T)  # off-diagonal R_ij = q_ij / 2, diagonal R_ii = q_ii
        return Quadratic(R, np.array(beta[1 : 1 + d], dtype=np.float64), float(beta[0]))

    def to_beta(self, model: Quadratic) -> np.ndarray:
        """The coefficients of ``model``'s entries inside the blocks (the rest is dropped)."""
        R, r, r0 = model
        Rs = 0.5 * (R + R.T)
        q = np.where(self.I == self.J, 1.0, 2.0) * Rs[self.I, self.J]
        return np.concatenate([[r0], r, q])

    def prior_mean(self) -> np.ndarray:
        """``R = -I`` (concave: we maximise), ``r = 0``, ``r0 = 0``."""
        return self.to_beta(Quadratic(-np.eye(self.dim), np.zeros(self.dim), 0.0))

    @cached_property
    def _block_slices(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per block: its coordinates and the positions of its quadratic coefficients."""
        b, d = self.block, self.dim
        nq = b * (b + 1) // 2
        return [(np.arange(s, s + b), 1 + d + k * nq + np.arange(nq))
                for k, s in enumerate(range(0, d, b))]  # fmt: skip

    def affine_map(self, A: np.ndarray, c: np.ndarray) -> np.ndarray:
        """``M`` (D, D) with ``phi(A z + c) . beta == phi(z) . (M beta)`` for block-diagonal
        ``A`` (exact; :func:`more.features.affine_feature_map` per block, module doc)."""
        d = self.dim
        M = np.zeros((self.n_features, self.n_features))
        M[0, 0] = 1.0
        M[0, 1 : 1 + d] = c
        M[1 : 1 + d, 1 : 1 + d] = A.T
        if self.block == 0:
            return M
        for g, q in self._block_slices:
            Mk = affine_feature_map(A[np.ix_(g, g)], c[g])
            b = len(g)
            M[0, q] = Mk[0, 1 + b :]
            M[np.ix_(1 + g, q)] = Mk[1 : 1 + b, 1 + b :]
            M[np.ix_(q, q)] = Mk[1 + b :, 1 + b :]
        return M

    def carry(
        self, old: FeatureMap, m: np.ndarray, P: np.ndarray, A: np.ndarray, b: np.ndarray,
        scale: float, shift: float,
    ) -> tuple[np.ndarray, np.ndarray, Added]:
        """The exact carry-over, structure kept (``A`` block diagonal: module doc); ``T =
        scale M`` is sparse (a dense constant row, the rest block by block): ``O(nnz(T) D)``,
        not ``D^3``."""
        T = sparse.csr_array(scale * self.affine_map(A, b))
        m = T @ m
        m[0] += shift
        TP = T @ P
        P = (T @ TP.T).T
        return m, 0.5 * (P + P.T), None


def block_whitening(mean: np.ndarray, cov: np.ndarray, block: int) -> Whitening:
    """``z = W (x - mu)`` with ``W = blockdiag(C_k^-1)``, ``C_k C_k^T = Sigma_kk`` (module
    doc); ``block`` 0 or ``d``: the full Cholesky whitening of
    :meth:`more.whitening.Whitening.from_distribution`."""
    d = len(mean)
    if block in (0, d):
        return Whitening.from_distribution(mean, cov)
    mean = np.asarray(mean, dtype=np.float64)
    W, W_inv = np.zeros((d, d)), np.zeros((d, d))
    try:
        for s in range(0, d, block):
            g = slice(s, s + block)
            C = np.linalg.cholesky(cov[g, g])
            W_inv[g, g] = C
            W[g, g] = np.linalg.solve(C, np.eye(block))
        if not np.all(np.isfinite(W)):
            raise np.linalg.LinAlgError("non-finite whitening matrix")
        return Whitening(mean.copy(), W, W_inv, "block-cholesky")
    except np.linalg.LinAlgError:
        s = np.sqrt(np.clip(np.diag(cov), np.finfo(float).tiny, None))
        return Whitening(mean.copy(), np.diag(1.0 / s), np.diag(s), "standardise")
