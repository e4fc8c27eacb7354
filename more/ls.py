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

    ``w_n = 1``, or with ``locality`` the weights of :func:`more.surrogate.locality_weights`.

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
        locality: float | None = None,
    ):
        super().__init__(
            whiten=whiten,
            normalize=normalize,
            reward_transform=reward_transform,
            reward_clip=reward_clip,
        )
        self.ridge = non_negative(ridge, "ridge")
        self.locality = None if locality is None else positive(locality, "locality")

    def min_samples(self, dim: int) -> int:
        return n_features(dim)

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        Z, y, wh, norm = self._preprocess(pool, mean, cov)
        H = quadratic_features(Z)
        D = H.shape[1]
        w = locality_weights(Z, self.locality)
        if w is None:  # H^T H of one array: numpy's BLAS syrk, the same numbers as ever
            A, b = H.T @ H, H.T @ y
        else:
            A, b = (H * w[:, None]).T @ H, H.T @ (w * y)
        A[np.diag_indices(D)] += self.ridge * np.r_[0.0, np.ones(D - 1)]
        try:
            beta = np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            beta = np.linalg.lstsq(H, y, rcond=None)[0]
        if not np.all(np.isfinite(beta)):
            beta = np.linalg.lstsq(H, y, rcond=None)[0]
        return self._to_original(beta_to_quadratic(beta, pool.dim), wh, norm)
