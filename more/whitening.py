"""Whitening of samples (thesis 2.6.1, 4.2.2): the affine coordinates ``z = W (x - mu)``
of the current search distribution, in which the surrogates are fitted and the updates
are solved, and the exact maps of a quadratic model between them and the original ones.

It is the coordinate system that :mod:`more.maps`, :mod:`more.updates`, :mod:`more.kalman`
and :mod:`more.core` stand on, so it depends on nothing of theirs (only on
:class:`more.features.Quadratic`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from more.features import Quadratic


@dataclass(frozen=True)
class Whitening:
    """Affine map ``z = W (x - mu)`` with ``W^T W = Sigma^-1`` (eq. 2.9 and the condition below it).

    ``method`` is ``"cholesky"`` or ``"standardise"``.  Cholesky whitening (thesis 4.2.2)
    factorises the precision, ``L L^T = Sigma^-1`` and takes ``W = L^T``.  We factorise
    ``Sigma = C C^T`` instead and take ``W = C^-1``: it satisfies the same condition
    ``W^T W = Sigma^-1`` (the rotational freedom noted in 2.6.1), never forms
    ``Sigma^-1`` and gives ``W^-1 = C`` for free.  When the factorisation fails the
    fallback standardises, ``W = diag(Sigma)^-1/2`` (unit variances, correlations kept).
    """

    mu: np.ndarray
    W: np.ndarray
    W_inv: np.ndarray
    method: str

    @classmethod
    def from_distribution(cls, mu: np.ndarray, cov: np.ndarray) -> Whitening:
        """Whitening w.r.t. ``N(mu, cov)``; Cholesky of the precision, else standardisation."""
        mu = np.asarray(mu, dtype=np.float64)
        cov = np.asarray(cov, dtype=np.float64)
        try:
            # Sigma = C C^T (C lower)  =>  W = C^-1 has W^T W = C^-T C^-1 = Sigma^-1.
            C = np.linalg.cholesky(cov)
            W = np.linalg.solve(C, np.eye(len(mu)))
            if not (np.all(np.isfinite(W)) and np.all(np.diag(C) > 0)):
                raise np.linalg.LinAlgError("non-finite whitening matrix")
            return cls(mu.copy(), W, C, "cholesky")
        except np.linalg.LinAlgError:
            s = np.sqrt(np.clip(np.diag(cov), np.finfo(float).tiny, None))
            return cls(mu.copy(), np.diag(1.0 / s), np.diag(s), "standardise")

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Rows ``x`` -> rows ``z = W (x - mu)``."""
        return (np.atleast_2d(X) - self.mu) @ self.W.T

    def inverse(self, Z: np.ndarray) -> np.ndarray:
        """Rows ``z`` -> rows ``x = mu + W^-1 z``."""
        return np.atleast_2d(Z) @ self.W_inv.T + self.mu

    def model_to_original(self, model: Quadratic) -> Quadratic:
        """``g(z)`` quadratic in z -> the same function of x, ``f(x) = g(W (x - mu))``."""
        Rz, rz, rz0 = model
        R = self.W.T @ Rz @ self.W
        R = 0.5 * (R + R.T)
        Wmu = self.W @ self.mu
        r = self.W.T @ rz - 2.0 * R @ self.mu
        r0 = float(self.mu @ R @ self.mu - rz @ Wmu + rz0)
        return Quadratic(R, r, r0)

    def model_to_whitened(self, model: Quadratic) -> Quadratic:
        """``f(x)`` quadratic in x -> the same function of z, ``g(z) = f(mu + W^-1 z)``."""
        R, r, r0 = model
        Rz = self.W_inv.T @ R @ self.W_inv
        Rz = 0.5 * (Rz + Rz.T)
        rz = self.W_inv.T @ (r + 2.0 * R @ self.mu)
        rz0 = float(self.mu @ R @ self.mu + r @ self.mu + r0)
        return Quadratic(Rz, rz, rz0)

    @classmethod
    def identity(cls, dim: int) -> Whitening:
        """No whitening: the original coordinates (``method`` ``"none"``)."""
        return cls(np.zeros(dim), np.eye(dim), np.eye(dim), "none")

    @property
    def log_det_W_inv(self) -> float:
        """``log |det W^-1|`` (entropy changes by this amount from z- to x-coordinates)."""
        return float(np.linalg.slogdet(self.W_inv)[1])
