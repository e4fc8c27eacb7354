"""Bayesian linear regression with supervised dimensionality reduction (original MORE).

Abdolmaleki et al. (2015) fit the quadratic model in random low-dimensional projections
of the parameters and average the models weighted by their evidence (thesis 2.4.2).  For
``k = 1..K`` a projection ``U_k`` (p x d, orthonormal rows, drawn at random) maps whitened
samples to ``u = U_k z``; Bayesian linear regression on ``phi(u)`` (prior
``N(0, alpha^-1 I)``, ``alpha = 1 / prior_var``, the name and meaning of the recursive
surrogates' prior, :class:`~more.estimators.rls.RLS`; noise variance ``sigma^2``,
``noise_var``) gives the posterior mean ``b_k`` and the
log marginal likelihood

    log p(y | U_k) = D_p/2 log alpha - n/2 log sigma^2 - n/2 log 2 pi
                     - |y - Phi b_k|^2 / (2 sigma^2) - alpha/2 |b_k|^2 - 1/2 log |A_k|,

with ``A_k = alpha I + Phi^T Phi / sigma^2`` (Bishop 2006, eq. 3.86).  The weights are
``w_k = softmax(log p(y | U_k))`` and the model is ``sum_k w_k g_k(U_k z)``, i.e.
``R_z = sum_k w_k U_k^T R_k U_k``, ``r_z = sum_k w_k U_k^T r_k``, ``r0 = sum_k w_k r0_k``.
With ``p = d`` each projection is a rotation and each model is the full quadratic fit.
Projections are redrawn every fit from the surrogate's own generator (``seed``).

The class defaults are one projection to ``p = d``, i.e. Bayesian ridge regression of the
full quadratic (the former ``more-blr``, which left the registry:
``docs/lab/removed-variants.md``); the registered ``more-blr-published`` sets the published
``p = ceil(d / 3)`` in 30 projections (:func:`default_projection_dim`).
"""

from __future__ import annotations

import numpy as np

from more._validate import integer, positive
from more.features import Quadratic, beta_to_quadratic, n_features, quadratic_features
from more.pool import SamplePool
from more.preprocessing import Preprocessing, to_original
from more.surrogate import Surrogate


def default_projection_dim(dim: int) -> int:
    """``p = min(d, max(2, ceil(d / 3)))``: the published projection size (more-blr-published)."""
    return min(dim, max(2, -(-dim // 3)))


class BLR(Surrogate):
    """Evidence-weighted average of Bayesian quadratic regressions in random projections."""

    name = "blr"

    def __init__(
        self,
        preprocessing: Preprocessing | None = None,
        *,
        projection_dim: int | None = None,
        n_projections: int = 1,
        prior_var: float = 1e3,
        noise_var: float = 0.1,
        seed: int | np.random.Generator | None = None,
    ) -> None:
        super().__init__(preprocessing)
        self.projection_dim = (
            None if projection_dim is None else integer(projection_dim, "projection_dim")
        )
        self.n_projections = integer(n_projections, "n_projections")
        self.prior_var = positive(prior_var, "prior_var")
        self.noise_var = positive(noise_var, "noise_var")
        self.rng = np.random.default_rng(seed)
        self.last_weights: np.ndarray | None = None

    def _p(self, dim: int) -> int:
        p = dim if self.projection_dim is None else self.projection_dim
        if p > dim:
            raise ValueError(f"projection_dim: expected at most dim={dim}, got {p}")
        return p

    def min_samples(self, dim: int) -> int:
        return n_features(self._p(dim))

    def projections(self, dim: int) -> np.ndarray:
        """``K`` random projections with orthonormal rows, shape (K, p, d)."""
        p = self._p(dim)
        G = self.rng.standard_normal((self.n_projections, dim, p))
        Qm, Rm = np.linalg.qr(G)  # (K, d, p), orthonormal columns
        Qm = Qm * np.sign(np.diagonal(Rm, axis1=1, axis2=2))[:, None, :]
        return np.swapaxes(Qm, 1, 2)

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        Z, y, wh, norm = self.preprocessing.apply(pool, mean, cov)
        d = pool.dim
        U = self.projections(d)  # (K, p, d)
        K, p, _ = U.shape
        n = len(y)
        Phi = np.stack([quadratic_features(Z @ Uk.T) for Uk in U])  # (K, n, Dp)
        Dp = Phi.shape[2]
        alpha, s2 = 1.0 / self.prior_var, self.noise_var  # prior precision, noise variance
        # Phi^T Phi as a batched matmul (BLAS); np.einsum here ran ~10x slower at d = 25
        A = np.matmul(Phi.transpose(0, 2, 1), Phi) / s2 + alpha * np.eye(Dp)
        L = np.linalg.cholesky(A)
        rhs = np.einsum("kni,n->ki", Phi, y) / s2
        b = np.linalg.solve(A, rhs[..., None])[..., 0]  # (K, Dp)
        resid = y[None, :] - np.einsum("kni,ki->kn", Phi, b)
        logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
        log_ev = (
            0.5 * Dp * np.log(alpha)
            - 0.5 * n * np.log(2.0 * np.pi * s2)
            - 0.5 * (resid**2).sum(axis=1) / s2
            - 0.5 * alpha * (b**2).sum(axis=1)
            - 0.5 * logdet
        )
        w = np.exp(log_ev - log_ev.max())
        w /= w.sum()
        self.last_weights = w
        Rz = np.zeros((d, d))
        rz = np.zeros(d)
        r0 = 0.0
        for wk, Uk, bk in zip(w, U, b, strict=True):
            Rk, rk, r0k = beta_to_quadratic(bk, p)
            Rz += wk * (Uk.T @ Rk @ Uk)
            rz += wk * (Uk.T @ rk)
            r0 += wk * r0k
        model = Quadratic(0.5 * (Rz + Rz.T), rz, float(r0))
        return self.preprocessing.done(to_original(model, wh, norm), pool)
