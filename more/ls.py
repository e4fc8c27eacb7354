"""Least-squares surrogate: ridge regression on the whole pool (thesis 4.1.2, eq. 4.2)."""

from __future__ import annotations

import numpy as np

from more._validate import non_negative, positive
from more.features import Quadratic, beta_to_quadratic, n_features, quadratic_features
from more.pool import SamplePool
from more.preprocessing import DEFAULT_CLIP
from more.surrogate import Surrogate, locality_weights


class LS(Surrogate):
    """Ridge regression ``beta = argmin sum_n w_n (X_n beta - y_n)^2 + ridge |beta_{1:}|^2``.

    ``w_n = 1``, or with ``locality`` the weights of :func:`more.surrogate.locality_weights`;
    ``locality="loo"`` picks the bandwidth of every fit from :data:`LOO_BANDWIDTHS` by
    leave-one-out error (:meth:`_loo_locality`; the choice is in ``chosen_locality``).
    Each fit then costs four (``docs/more-tuning.md``, "A local fit").

    ``X`` is the design matrix of eq. 4.2 built from the whitened pool samples and ``y``
    the normalised rewards; the intercept is not penalised.  With ``ridge = 0`` this is
    the ordinary least-squares solution ``(X^T X)^-1 X^T y`` (the thesis prints
    ``X y`` where ``X^T y`` is meant).  Needs at least ``D = 1 + d + d(d+1)/2`` samples.
    """

    name = "ls"

    def __init__(
        self,
        *,
        ridge: float = 1e-6,
        whiten: bool = True,
        normalize: bool = True,
        reward_transform: str = "standardize",
        reward_clip: float = DEFAULT_CLIP,
        locality: float | str | None = None,
    ):
        super().__init__(
            whiten=whiten,
            normalize=normalize,
            reward_transform=reward_transform,
            reward_clip=reward_clip,
        )
        self.ridge = non_negative(ridge, "ridge")
        if isinstance(locality, str) and locality != "loo":
            raise ValueError(f'locality: expected a positive number, "loo" or None, '
                             f"got {locality!r}")
        self.locality = (None if locality is None else
                         "loo" if locality == "loo" else positive(locality, "locality"))
        self.chosen_locality: float | None = None

    def min_samples(self, dim: int) -> int:
        return n_features(dim)

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        Z, y, wh, norm = self._preprocess(pool, mean, cov)
        H = quadratic_features(Z)
        locality = self.locality
        if locality == "loo":
            locality = self._loo_locality(Z, H, y)
        w = locality_weights(Z, locality)
        A = ridge_gram(H, w, self.ridge)
        b = H.T @ y if w is None else H.T @ (w * y)
        try:
            beta = np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            beta = np.linalg.lstsq(H, y, rcond=None)[0]
        if not np.all(np.isfinite(beta)):
            beta = np.linalg.lstsq(H, y, rcond=None)[0]
        return self._to_original(beta_to_quadratic(beta, pool.dim), wh, norm)

    LOO_BANDWIDTHS = (0.3, 0.5, 1.0, None)
    """The bandwidths ``locality="loo"`` chooses from (None: every sample counts fully)."""

    def _loo_locality(self, Z: np.ndarray, H: np.ndarray, y: np.ndarray) -> float | None:
        """The bandwidth whose weighted fit predicts left-out samples best near the mean.

        The score of a bandwidth is ``sum_i v_i e_i^2`` over its leave-one-out residuals
        (:func:`loo_residuals`), with ``v`` the narrowest bandwidth's weights: the error
        where the update trusts the model.  Under noise a wide fit averages it out and
        wins; where the objective is quadratic only near the mean, a narrow one wins.
        """
        weights = [np.ones(len(y)) if h is None else locality_weights(Z, h)
                   for h in self.LOO_BANDWIDTHS]
        judge = weights[0]
        best, best_score = None, np.inf
        for h, w in zip(self.LOO_BANDWIDTHS, weights, strict=True):
            e = loo_residuals(H, y, w, max(self.ridge, 1e-10))
            if e is None:
                continue
            score = float(judge @ e**2)
            if score < best_score:
                best, best_score = h, score
        self.chosen_locality = best
        return best


def loo_residuals(H: np.ndarray, y: np.ndarray, w: np.ndarray,
                  ridge: float) -> np.ndarray | None:
    """Leave-one-out residuals of the weighted ridge fit, without refitting n times.

    With ``A = H^T W H + ridge I'`` (``I'``: the identity without the intercept) the fit
    left without sample ``i`` predicts it with residual ``e_i / (1 - h_ii)``, ``e`` the
    residuals of the full fit and ``h_ii = w_i H_i A^-1 H_i^T`` its leverage (the
    Sherman-Morrison identity; Hastie, Tibshirani and Friedman 2009, eq. 7.52, for the
    unweighted case).  None when ``A`` is singular.
    """
    A = ridge_gram(H, w, ridge)
    try:
        A_inv_Ht = np.linalg.solve(A, H.T)
    except np.linalg.LinAlgError:
        return None
    beta = A_inv_Ht @ (w * y)
    leverage = w * np.einsum("ij,ji->i", H, A_inv_Ht)
    return (y - H @ beta) / np.maximum(1.0 - leverage, 1e-6)  # guard: leverage near 1


def ridge_gram(H: np.ndarray, w: np.ndarray | None, ridge: float) -> np.ndarray:
    """``H^T W H + ridge I'`` (``I'``: the identity without the intercept; W = I for None).

    Without weights it is ``H^T H`` of one array, which numpy computes with BLAS syrk:
    the same numbers as before weights existed, so that earlier runs repeat exactly.
    """
    D = H.shape[1]
    A = H.T @ H if w is None else (H * w[:, None]).T @ H
    A[np.diag_indices(D)] += ridge * np.r_[0.0, np.ones(D - 1)]
    return A
