"""Structured quadratic feature maps: linear, diagonal, block-diagonal by joint, full.

A structured quadratic is ``f(z) = z^T R z + z^T r + r0`` with ``R`` restricted to a
block-diagonal pattern: ``d`` coordinates in consecutive blocks of ``b`` (the DMP's layout:
one block of ``basis`` weights per joint, ``dmp.core``).  The regression features are

    phi(z) = [1, z, tril_1(z z^T), ..., tril_K(z z^T)],   D = 1 + d + sum_k b_k (b_k + 1) / 2

(``tril_k``: the entries ``z_i z_j``, ``i >= j``, of block ``k``, in ``numpy.tril_indices``
order), so that

* ``b = 1`` is the **diagonal** quadratic, features ``[1, z, z_i^2]``, ``D = 1 + 2 d``;
* ``1 < b < d`` is the **block** quadratic, ``D = 1 + d + (d / b) b (b + 1) / 2``
  (``1 + 25 + 5 * 15 = 101`` at d = 25, b = 5, against 351 for the full one);
* ``b = d`` is the full quadratic of :mod:`more.features` (same features, same order);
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
  coordinates ``z_old = A z_new + c`` (:mod:`more.kalman`); with block-diagonal ``W``'s,
  ``A = W_old W_new^-1`` is block diagonal and ``A^T Q A`` keeps ``Q``'s pattern, so the
  carry-over maps the structured family onto itself *exactly*
  (:meth:`BlockStructure.affine_map`): no projection and no restart of the recursion.

The MORE update itself (:mod:`more.core`) takes the model in ``x`` and is the same closed
form for every structure: the dual stays exact, the KL and entropy bounds hold.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import numpy as np

from more._validate import integer
from more.features import Quadratic, affine_feature_map
from more.pool import SamplePool
from more.preprocessing import Preprocessing, RewardNormalizer, Whitening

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


class BlockStructure:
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


def ladder_structures(
    models: tuple[str, ...], dim: int, block_size: int | None,
    keep: Callable[[BlockStructure, list[BlockStructure]], bool],
) -> list[BlockStructure]:
    """The feature maps of a ladder of ``models`` (names of ``"linear"``, ``"diagonal"``,
    ``"block"``, ``"full"``) at ``dim``, in that order; duplicates dropped (at d <= block
    the block model is the full one), and a structure left out where ``keep(structure,
    those so far)`` is false."""
    blocks = {"linear": 0, "diagonal": 1, "full": dim, "block": block_size_for(block_size, dim)}
    out: list[BlockStructure] = []
    for m in models:
        b = blocks[m]
        if any(s.block == b for s in out):
            continue
        st = BlockStructure(dim, b)
        if keep(st, out):
            out.append(st)
    return out


def block_whitening(mean: np.ndarray, cov: np.ndarray, block: int) -> Whitening:
    """``z = W (x - mu)`` with ``W = blockdiag(C_k^-1)``, ``C_k C_k^T = Sigma_kk`` (module
    doc); ``block`` 0 or ``d``: the full Cholesky whitening of
    :meth:`more.preprocessing.Whitening.from_distribution`."""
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


def structured_apply(
    pre: Preprocessing, pool: SamplePool, mean: np.ndarray, cov: np.ndarray, block: int
) -> tuple[np.ndarray, np.ndarray, Whitening, RewardNormalizer]:
    """:meth:`more.preprocessing.Preprocessing.apply` with :func:`block_whitening`."""
    return pre.apply(pool, mean, cov, lambda m, c: block_whitening(m, c, block))


# -- ridge regression with an unpenalised intercept, and its leave-one-out error -----------
def ridge_fit(H: np.ndarray, y: np.ndarray, ridge: float) -> np.ndarray:
    """``argmin |H beta - y|^2 + ridge |beta_{1:}|^2`` (column 0 of ``H`` the intercept)."""
    D = H.shape[1]
    A = H.T @ H
    A[np.diag_indices(D)] += ridge * np.r_[0.0, np.ones(D - 1)]
    try:
        beta = np.linalg.solve(A, H.T @ y)
    except np.linalg.LinAlgError:
        beta = np.full(D, np.nan)
    if not np.all(np.isfinite(beta)):
        beta = np.linalg.lstsq(H, y, rcond=None)[0]
    return beta


class RidgePath:
    """Ridge fits of one design matrix for any ridge, with closed-form leave-one-out errors.

    With the intercept unpenalised, the hat matrix of ``argmin |y - c - G w|^2 + lam |w|^2``
    is ``1/n 1 1^T + Gc (Gc^T Gc + lam I)^-1 Gc^T`` (``Gc``: ``G`` with its columns centred).
    From one eigendecomposition (of ``Gc^T Gc`` or of ``Gc Gc^T``, whichever is smaller)
    every ``lam`` costs ``O(n rank)``: the fitted values ``y_hat`` and ``h_ii``, and the
    leave-one-out residuals of ridge regression, exact for a fixed penalty,

        e_(i) = (y_i - y_hat_i) / (1 - h_ii)

    (the refit without sample ``i`` predicts ``y_i - e_(i)``; tested against refits).
    """

    def __init__(self, H: np.ndarray, y: np.ndarray) -> None:
        self.n = len(y)
        G = H[:, 1:]
        self.G_mean = G.mean(axis=0)
        self.y_mean = float(y.mean())
        Gc = G - self.G_mean
        yc = y - self.y_mean
        p = G.shape[1]
        if p == 0:
            self.s, self.U = np.zeros(0), np.zeros((self.n, 0))
        elif p <= self.n:
            s, V = np.linalg.eigh(Gc.T @ Gc)
            s = np.clip(s, 0.0, None)
            keep = s > 1e-12 * max(float(s[-1]), 1e-300)
            s, V = s[keep], V[:, keep]
            self.U = (Gc @ V) / np.sqrt(s)  # left singular vectors
            self.s = s
        else:
            s, U = np.linalg.eigh(Gc @ Gc.T)
            s = np.clip(s, 0.0, None)
            keep = s > 1e-12 * max(float(s[-1]) if len(s) else 0.0, 1e-300)
            self.s, self.U = s[keep], U[:, keep]
        self.Gc, self.yc = Gc, yc
        self.Uy = self.U.T @ yc

    def loo(self, ridge: float) -> tuple[float, np.ndarray]:
        """Mean squared leave-one-out residual and the residuals (n,) at ``ridge``."""
        shrink = self.s / (self.s + ridge)
        fitted = self.y_mean + self.U @ (shrink * self.Uy)
        h = 1.0 / self.n + (self.U**2) @ shrink
        one_minus = 1.0 - h
        if self.n < 2 or np.any(one_minus <= 1e-10):
            return np.inf, np.full(self.n, np.inf)
        e = (self.yc + self.y_mean - fitted) / one_minus
        return float(np.mean(e**2)), e

    def coefficients(self, ridge: float) -> np.ndarray:
        """``beta`` (D,) at ``ridge``: ``w = (Gc^T Gc + lam I)^-1 Gc^T yc``,
        ``c = y_mean - G_mean w``."""
        if len(self.s) == 0:
            return np.concatenate([[self.y_mean], np.zeros(len(self.G_mean))])
        # Gc = U sqrt(s) V^T  =>  w = V diag(sqrt(s) / (s + lam)) U^T yc
        #                         = Gc^T U diag(1 / (s + lam)) U^T yc
        w = self.Gc.T @ (self.U @ (self.Uy / (self.s + ridge)))
        return np.concatenate([[self.y_mean - float(self.G_mean @ w)], w])
