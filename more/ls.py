"""Least-squares surrogate: ridge regression on the whole pool (thesis 4.1.2, eq. 4.2)."""

from __future__ import annotations

import numpy as np

from more._validate import non_negative
from more.features import Quadratic, beta_to_quadratic, n_features, quadratic_features
from more.pool import SamplePool
from more.preprocessing import Preprocessing
from more.surrogate import Surrogate


class LS(Surrogate):
    """Ridge regression ``beta = argmin sum_n (X_n beta - y_n)^2 + ridge |beta_{1:}|^2``.

    ``X`` is the design matrix of eq. 4.2 built from the whitened pool samples and ``y``
    the normalised rewards; the intercept is not penalised.  With ``ridge = 0`` this is
    the ordinary least-squares solution ``(X^T X)^-1 X^T y`` (the thesis prints
    ``X y`` where ``X^T y`` is meant).  Needs at least ``D = 1 + d + d(d+1)/2`` samples.
    (Locally weighted fits, ``locality``, were measured and removed:
    ``docs/lab/removed-options.md``.)
    """

    name = "ls"

    def __init__(self, preprocessing: Preprocessing | None = None, *, ridge: float = 1e-6):
        super().__init__(preprocessing)
        self.ridge = non_negative(ridge, "ridge")

    def min_samples(self, dim: int) -> int:
        return n_features(dim)

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        Z, y, wh, norm = self.preprocessing.apply(pool, mean, cov)
        H = quadratic_features(Z)
        D = H.shape[1]
        A = H.T @ H  # one array: numpy computes it with BLAS syrk
        A[np.diag_indices(D)] += self.ridge * np.r_[0.0, np.ones(D - 1)]
        try:
            beta = np.linalg.solve(A, H.T @ y)
        except np.linalg.LinAlgError:
            beta = np.linalg.lstsq(H, y, rcond=None)[0]
        if not np.all(np.isfinite(beta)):
            beta = np.linalg.lstsq(H, y, rcond=None)[0]
        return self.preprocessing.to_original(beta_to_quadratic(beta, pool.dim), wh, norm)
