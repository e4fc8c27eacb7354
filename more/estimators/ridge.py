"""Ridge regression with an unpenalised intercept, and its leave-one-out error: the solves of
the pool-based estimators (:mod:`more.estimators.ls`, :mod:`more.estimators.auto`)."""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular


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


def ridge_fit_loo(H: np.ndarray, Y: np.ndarray, ridge: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`ridge_fit` for each column of ``Y`` (n, k), with the leave-one-out residuals.

    Ridge regression is a linear smoother, ``y_hat = S y`` with the hat matrix ``S = H A^-1
    H^T``, ``A = H^T H + ridge diag(0, 1, ..., 1)``, and for a fixed penalty the refit without
    sample ``i`` predicts ``y_i - e_(i)`` with ``e_(i) = (y_i - y_hat_i) / (1 - S_ii)`` (the
    closed form of :class:`RidgePath`).  One Cholesky factor ``A = L L^T`` gives the
    coefficients of every column and ``S_ii = |L^-1 h_i|^2``: about twice the work of
    :func:`ridge_fit`.  Returns ``beta`` (D, k) and the residuals (n, k); where ``A`` is not
    numerically positive definite or ``S_ii`` reaches 1 (a sample the fit interpolates
    whatever its reward), the residuals are ``inf`` and ``beta`` is :func:`ridge_fit`'s.
    """
    D = H.shape[1]
    A = H.T @ H
    A[np.diag_indices(D)] += ridge * np.r_[0.0, np.ones(D - 1)]
    try:
        factor = cho_factor(A, lower=True)
    except (np.linalg.LinAlgError, ValueError):  # not positive definite, or not finite
        beta = np.column_stack([ridge_fit(H, y, ridge) for y in Y.T])
        return beta, np.full(Y.shape, np.inf)
    beta = cho_solve(factor, H.T @ Y)
    leverage = np.sum(solve_triangular(factor[0], H.T, lower=True) ** 2, axis=0)  # S_ii
    one_minus = 1.0 - leverage
    if not np.all(np.isfinite(beta)) or np.any(one_minus <= 1e-10):
        beta = np.column_stack([ridge_fit(H, y, ridge) for y in Y.T])
        return beta, np.full(Y.shape, np.inf)
    return beta, (Y - H @ beta) / one_minus[:, None]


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

    def with_rewards(self, y: np.ndarray) -> RidgePath:
        """The path of the same design matrix for other rewards ``y``: the decomposition is
        shared, only the projections ``U^T yc`` are new."""
        other = object.__new__(RidgePath)
        other.__dict__.update(self.__dict__)
        other.y_mean = float(np.mean(y))
        other.yc = y - other.y_mean
        other.Uy = self.U.T @ other.yc
        return other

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
