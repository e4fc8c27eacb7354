"""The low-rank-plus-diagonal feature map: its features, its basis (principal Hessian
directions), its carry-over.

In the whitened coordinates ``z`` of the search distribution the model is

    f(z) = c + g^T z + sum_i a_i z_i^2 + (U^T z)^T S (U^T z),   R_z = diag(a) + U S U^T,

with ``U`` a ``d x k`` orthonormal basis and ``S`` symmetric ``k x k``.  For a given ``U``
it is linear in its coefficients, with the features

    phi(z) = [1, z, z_i^2, tril(p p^T)],   p = U^T z,   D = 1 + 2 d + k (k + 1) / 2

(``tril`` in ``numpy.tril_indices`` order; the coefficient of ``p_a^2`` is ``S_aa``, that
of ``p_a p_b``, ``a > b``, is ``2 S_ab``, the convention of :mod:`more.features`), so the
ridge fit and the Kalman update apply unchanged.  ``k = 0`` is the diagonal quadratic of
:mod:`more.maps.block` (same features, same order).  ``D`` at d = 25 / 100 / 200 with
``k = 5``: 66 / 216 / 416 (full quadratic: 351 / 5,151 / 20,301).

Decisions (issue 22; the measurements in ``docs/lab/lowrank-surrogate.md``):

* **Coordinates: the diagonal whitening** (:func:`more.maps.block.block_whitening` with
  block 1, as the diagonal variants), ``z = D^-1 (x - mu)``, ``D = diag(Sigma)^1/2``.
  ``diag(a)`` in ``z`` is then diagonal in ``x`` (``R_x = D^-1 R_z D^-1``), so ``a`` is
  the curvature of each weight, whatever the covariance; and the change of coordinates
  between iterations, ``z_old = A z_new + b``, has a diagonal ``A``, so the constant,
  linear and diagonal coefficients carry over exactly, as in a block map.  The
  full Cholesky whitening would make ``diag(a)`` a diagonal in rotated coordinates that
  change with every update and whose carry-over is not closed.  The price: once the
  covariance is correlated (the low-rank part makes it so) the samples are not white in
  ``z``: ``z ~ N(0, Sigma_z)`` with ``Sigma_z = D^-1 Sigma D^-1`` the correlation matrix;
  the direction estimate below accounts for that.
* **The basis ``U``: principal Hessian directions** (Li 1992, "On principal Hessian
  directions for data visualization and dimension reduction", JASA 87).  For ``z ~ N(0,
  Sigma_z)`` Stein's lemma gives ``E[(y - E y) (z z^T - Sigma_z)] = Sigma_z E[Hess f]
  Sigma_z``.  :func:`phd_directions` uses Li's residual form (r-pHd): ``e`` the residuals
  of the least-squares *linear* fit of ``y`` on ``[1, z]``, ``H = Sigma_z^-1 (1/n sum_i
  e_i z_i z_i^T) Sigma_z^-1``.  The residuals take out the linear trend, which for a
  symmetric centred ``z`` contributes nothing but here leaks in: the pool holds the
  samples of the last few distributions (older means and covariances), expressed in the
  current whitening, so they are *not* ``N(0, Sigma_z)``; the estimate is a heuristic for
  the directions, not an unbiased Hessian.  ``U`` = the eigenvectors of the largest
  ``|eigenvalues|`` of the **off-diagonal part** of ``H`` (the diagonal is ``a``'s job),
  refined as in principal-axis factoring (the iterated principal factor method of factor
  analysis): the unknown diagonal of the rank-``k`` part is refilled from the current
  estimate and the top ``k`` re-extracted, :data:`PHD_REFINE_STEPS` times, by subspace
  iteration.  Zeroing the diagonal alone tilts the directions (a planted rank-2
  coupling at d = 12: largest principal angle 21 degrees; after 9 refills 0.9 degrees).
  It is recomputed at every fit, from the same whitened samples and normalised rewards
  the regression uses (its cost, ``O(n d^2 + d^3)``, is measured in the lab page).
* **Rank** ``k = min(rank, d)``, a constant, so that ``D`` grows like ``2 d``: default
  :data:`DEFAULT_RANK` = 5 for the pool-based form and :data:`RECURSIVE_RANK` = 15 for
  the recursive one, chosen on viapoint tuning instances 2-7 (seed 0; the lab page): the
  pool-based form was as fast at ranks 5, 10 and 15 (aRT at 1 cm 2,448 / 2,460 / 2,540),
  the recursive one needed more (rank 5: 1 of 6 runs missed 1 cm; ranks 10 / 15 / 20:
  3,369 / 2,750 / 2,612; these at ``05d321d``, before the dense carry-over, which
  changed rounding only and moved single runs by up to 20 %).  Why is not settled: a
  refreshed basis keeps only part of the last one (mean kept fraction ``1 - nu``: 0.37
  at rank 5, 0.58 at rank 15), but keeping the basis for 4 fits (exact carry-over in
  between) was worse at both ranks; the recursive form's pool (five batches, 65 samples
  at d = 25, against 99 for the pool-based form) may give pHd too few samples to find a
  small subspace.  Rank 15 costs more (5.7 / 26.9 / 113 ms of CPU per ask+tell at d = 25
  / 100 / 200; rank 5 measured 4.2 / 16.6 / 69.1 ms, with the sparse carry-over).
  ``ceil(sqrt(d))`` is 5 at d = 25 too; a constant keeps the cost at d = 200 down.
* **The recursive carry-over** (:func:`carry_map`).  ``U`` changes between fits, so the
  exact map of :mod:`more.maps.full` does not apply to the subspace part.  The old model,
  re-expressed in the new ``z`` (``A`` diagonal), is ``diag(A^2 a) + U~ S U~^T`` with
  ``U~ = A U``; its constant and linear coefficients (the low-rank part's contributions
  included) are carried exactly; the subspace part is projected onto the new basis,
  ``S' = G S G^T``, ``G = U'^T U~`` (the Frobenius projection ``P Q P``, ``P = U' U'^T``);
  and ``a'`` takes the diagonal of what the projection drops, so that the diagonal of
  ``R`` is carried exactly too.  The map is linear in the coefficients (``m' = M m``,
  ``P' = M P M^T``); where ``span U~ = span U'`` it is exact (tested).  For what the new
  subspace adds, the belief's variance is raised towards the prior: ``prior_var nu_ab``
  on the diagonal of ``P`` for ``s'_ab``, ``nu_ab = 1 - |P~ u'_a|^2 |P~ u'_b|^2`` (``P~``
  the projector onto ``span U~``): 0 for an unchanged direction, 1 for a new one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from more._validate import integer
from more.features import Quadratic
from more.maps import MapRule
from more.maps.block import block_whitening
from more.whitening import Whitening

if TYPE_CHECKING:  # annotations only
    from more.maps import Added, FeatureMap

DEFAULT_RANK = 5
"""The default rank ``k`` of the pool-based form, ``more-ls-lowrank`` (module doc)."""

RECURSIVE_RANK = 15
"""The default rank ``k`` of the recursive form, ``more-rls-lowrank`` (module doc)."""


PHD_REFINE_STEPS = 20
"""Refinement steps of :func:`phd_directions` (principal-axis factoring, module doc)."""


def rank_for(rank: int, dim: int) -> int:
    """``min(rank, d)``; ``rank`` must be an integer >= 0 (a ValueError naming ``rank``)."""
    return min(integer(rank, "rank", minimum=0), dim)


class LowRank(MapRule):
    """The rule of ``diag(a) + U S U^T`` of rank ``min(rank, d)`` (module doc; ``rank`` 0:
    the diagonal quadratic)."""

    name = "lowrank"

    def __init__(self, *, rank: int = DEFAULT_RANK) -> None:
        rank_for(rank, 1)  # validates rank
        self.rank = rank

    def at(self, dim: int, n: int = 0) -> LowRankMap:
        return LowRankMap.of_rank(dim, self.rank)


class LowRankMap:
    """The features of ``diag(a) + U S U^T`` for an orthonormal basis ``U`` (d, k); the basis
    is the pool's principal Hessian directions, found anew at every fit (:meth:`adapt`; a
    map made with a zero basis, :meth:`of_rank`, is what a surrogate holds before it)."""

    def __init__(self, basis: np.ndarray) -> None:
        self.U = np.asarray(basis, dtype=np.float64)
        self.dim, self.rank = self.U.shape
        self.I, self.J = np.tril_indices(self.rank)
        self.n_features = 1 + 2 * self.dim + len(self.I)

    @classmethod
    def of_rank(cls, dim: int, rank: int) -> LowRankMap:
        """The map at ``dim`` of rank ``min(rank, d)`` before its first fit (zero basis)."""
        return cls(np.zeros((dim, rank_for(rank, dim))))

    @property
    def name(self) -> str:
        return f"lowrank{self.rank}"

    def whitening(self, mean: np.ndarray, cov: np.ndarray) -> Whitening:
        """The diagonal whitening (module doc)."""
        return block_whitening(mean, cov, 1)

    def adapt(self, Z: np.ndarray, y: np.ndarray, wh: Whitening, cov: np.ndarray) -> LowRankMap:
        """The map on the principal Hessian directions of these samples (module doc)."""
        cov_z = wh.W @ cov @ wh.W.T
        return LowRankMap(phd_directions(Z, y, cov_z, self.rank))

    def features(self, Z: np.ndarray) -> np.ndarray:
        """Design matrix (n, D): rows ``[1, z, z^2, p_I p_J]``, ``p = U^T z``."""
        Z = np.atleast_2d(Z)
        P = Z @ self.U
        return np.hstack([np.ones((len(Z), 1)), Z, Z * Z, P[:, self.I] * P[:, self.J]])

    def split(self, beta: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """``beta`` -> ``(c, g, a, S)``."""
        d, k = self.dim, self.rank
        S = np.zeros((k, k))
        S[self.I, self.J] = beta[1 + 2 * d :]
        S = 0.5 * (S + S.T)  # off-diagonal S_ab = s_ab / 2, diagonal S_aa = s_aa
        return float(beta[0]), beta[1 : 1 + d], beta[1 + d : 1 + 2 * d], S

    def to_quadratic(self, beta: np.ndarray) -> Quadratic:
        """Coefficients (D,) -> ``Quadratic(diag(a) + U S U^T, g, c)``."""
        c, g, a, S = self.split(beta)
        R = np.diag(a) + self.U @ S @ self.U.T
        return Quadratic(0.5 * (R + R.T), np.array(g, dtype=np.float64), c)

    def prior_mean(self) -> np.ndarray:
        """``R = -I`` (concave: we maximise) as ``a = -1``, ``S = 0``; ``g = 0``, ``c = 0``."""
        d = self.dim
        return np.concatenate([np.zeros(1 + d), -np.ones(d), np.zeros(len(self.I))])

    def carry(
        self, old: FeatureMap, m: np.ndarray, P: np.ndarray, A: np.ndarray, b: np.ndarray,
        scale: float, shift: float,
    ) -> tuple[np.ndarray, np.ndarray, Added]:
        """From ``old``'s basis to this one (:func:`carry_map`; ``A`` diagonal: both
        whitenings are diagonal): ``m' = T m``, ``P' = T P T^T``, and the fractions ``nu``
        of the prior variance for the subspace coefficients the new basis adds."""
        M, nu = carry_map(old, self, np.diag(A).copy(), b)
        # T dense: its subspace columns are full (nnz 23-71 % at d = 200-25, rank 15), and
        # dense T P T^T was 2-6x faster than the sparse product there
        T = scale * M
        m = T @ m
        m[0] += shift
        P = T @ P @ T.T
        return m, 0.5 * (P + P.T), (np.arange(1 + 2 * self.dim, self.n_features), nu)


def phd_hessian(Z: np.ndarray, y: np.ndarray, cov_z: np.ndarray) -> np.ndarray:
    """Li's residual pHd estimate of the mean Hessian (d, d) (module doc): ``e`` the
    residuals of the linear least-squares fit ``y ~ [1, z]``, ``H = Sigma_z^-1 (1/n sum_i
    e_i z_i z_i^T) Sigma_z^-1`` (Stein's lemma for ``z ~ N(0, Sigma_z)``)."""
    Z = np.atleast_2d(np.asarray(Z, dtype=np.float64))
    n, d = Z.shape
    L = np.hstack([np.ones((n, 1)), Z])
    e = y - L @ np.linalg.lstsq(L, y, rcond=None)[0]
    M = (Z * e[:, None]).T @ Z / max(n, 1)
    try:
        C = np.linalg.cholesky(cov_z)
        Ci = np.linalg.solve(C, np.eye(d))
        H = Ci.T @ (Ci @ M @ Ci.T) @ Ci  # Sigma^-1 M Sigma^-1 with Sigma^-1 = C^-T C^-1
    except np.linalg.LinAlgError:
        H = M
    return 0.5 * (H + H.T)


def offdiagonal_directions(H: np.ndarray, rank: int) -> np.ndarray:
    """The ``rank`` leading directions (d, rank) of the off-diagonal part of ``H``: the
    eigenvectors of the largest ``|eigenvalues|`` with the diagonal set to 0, refined by
    principal-axis factoring (module doc), largest first."""
    d = len(H)
    if rank == 0:
        return np.zeros((d, 0))
    H = np.array(H, dtype=np.float64)
    H[np.diag_indices(d)] = 0.0
    lam, V = np.linalg.eigh(H)
    order = np.argsort(-np.abs(lam), kind="stable")[:rank]
    lam, V = lam[order], V[:, order]
    # Principal-axis factoring: the diagonal of the rank-k part is unknown (set to 0 above,
    # which tilts the eigenvectors); refill it from the current rank-k estimate and
    # re-extract, by subspace iteration with Rayleigh-Ritz (O(d^2 k) a step).
    for _ in range(PHD_REFINE_STEPS):
        Hf = H.copy()
        Hf[np.diag_indices(d)] = (V * V) @ lam
        Q = np.linalg.qr(Hf @ V)[0]
        lam, W = np.linalg.eigh(Q.T @ Hf @ Q)
        order = np.argsort(-np.abs(lam), kind="stable")
        lam, V = lam[order], Q @ W[:, order]
    return np.ascontiguousarray(V)


def phd_directions(Z: np.ndarray, y: np.ndarray, cov_z: np.ndarray, rank: int) -> np.ndarray:
    """The ``rank`` principal Hessian directions (d, rank) of the off-diagonal curvature:
    :func:`offdiagonal_directions` of :func:`phd_hessian`."""
    if rank == 0:
        return np.zeros((np.shape(Z)[1], 0))
    return offdiagonal_directions(phd_hessian(Z, y, cov_z), rank)


def carry_map(
    old: LowRankMap, new: LowRankMap, alpha: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``M`` (D_new, D_old) and the prior-variance fractions ``nu`` (k_new (k_new + 1) / 2,)
    for ``z_old = diag(alpha) z_new + b`` (module doc): ``beta' = M beta`` keeps the
    constant, the linear term and the diagonal of ``R`` exactly and projects the subspace
    part onto ``new.U``."""
    d, k, kn = old.dim, old.rank, new.rank
    D_old, D_new = old.n_features, new.n_features
    M = np.zeros((D_new, D_old))
    g_, a_ = slice(1, 1 + d), slice(1 + d, 1 + 2 * d)
    rows = np.arange(d)
    # constant: c' = c + g^T b + sum a_i b_i^2 + w^T S w  (w = U^T b)
    M[0, 0] = 1.0
    M[0, g_] = b
    M[0, a_] = b * b
    # linear: g' = A g + 2 A (a o b) + 2 A U S w
    M[1 + rows, 1 + rows] = alpha
    M[1 + rows, 1 + d + rows] = 2.0 * alpha * b
    # diagonal: a' = alpha^2 a + diag(U~ S U~^T) - diag(U' S' U'^T)
    M[1 + d + rows, 1 + d + rows] = alpha * alpha
    Ut = alpha[:, None] * old.U  # U~ = A U: the old basis in the new coordinates
    G = new.U.T @ Ut  # (kn, k)
    nu = np.ones(len(new.I))
    if k == 0:
        return M, nu
    p, q = old.I, old.J  # old coefficient s_pq, the matrix sym(e_p e_q^T)
    w = old.U.T @ b
    s_ = slice(1 + 2 * d, D_old)
    M[0, s_] = w[p] * w[q]
    M[g_, s_] = alpha[:, None] * (old.U[:, p] * w[q] + old.U[:, q] * w[p])
    Gh = new.U @ G  # the projection of U~ onto span U'
    M[a_, s_] = Ut[:, p] * Ut[:, q] - Gh[:, p] * Gh[:, q]
    if kn:
        a, c = new.I, new.J  # new coefficient s'_ac = (1 or 1/2) (G_ap G_cq + G_aq G_cp)
        scale = np.where(a == c, 0.5, 1.0)[:, None]
        M[1 + 2 * d :, s_] = scale * (G[a][:, p] * G[c][:, q] + G[a][:, q] * G[c][:, p])
        Q, _ = np.linalg.qr(Ut)  # an orthonormal basis of span U~ (alpha > 0: full rank)
        kept = np.sum((Q.T @ new.U) ** 2, axis=0)  # |P~ u'_a|^2
        nu = np.clip(1.0 - kept[a] * kept[c], 0.0, 1.0)
    return M, nu
