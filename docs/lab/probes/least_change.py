"""Lab probe (issue 37): MORE with a least-change recursive quadratic.

Each fit carries the previous model's mean exactly into the new whitened and normalised
coordinates (no covariance), then solves the penalised least-squares problem

    min_beta  |y - H beta|^2 / noise_var + (beta - m)^T L^-1 (beta - m)

in its dual form, beta = m + L H^T (H L H^T + noise_var I)^-1 (y - H m), with L diagonal:
``free_var`` on the constant and linear coefficients (nearly unpenalised), ``prior_var``
on the diagonal Hessian coefficients and ``2 prior_var`` on the off-diagonal ones (their
coefficient is 2 R_ij, so this penalises the Frobenius norm of the change of R; Powell
2004's least-change update, with the pool's residual as a soft constraint).
"""

from __future__ import annotations

import numpy as np

from more.estimators.rls import RLS
from more.features import affine_feature_map, tril_indices
from more.maps.full import Full
from more.registry.table import _rls, more_variant


class LeastChangeRLS(RLS):
    kind = "rls-lc"

    def __init__(self, preprocessing=None, maps=None, *, prior_var: float = 1.0,
                 noise_var: float = 1.0, free_var: float = 1e4, shrink: float = 0.0,
                 drift: float = 0.0) -> None:
        super().__init__(preprocessing, maps, drift=drift, noise_var=noise_var,
                         prior_var=prior_var)
        self.free_var, self.shrink = float(free_var), float(shrink)

    def fit_with(self, pool, mean, cov, method):
        state = self.state
        fmap = self.maps.at(pool.dim) if state.map is None else state.map
        Z, y, wh, norm = self.preprocessing.apply(pool, mean, cov, fmap.whitening, method)
        d = pool.dim
        if state.empty:
            state.map, state.prior_var = fmap, self.prior_var
            m = fmap.prior_mean()
        else:
            old_wh, old_norm = state.wh, state.norm
            A = old_wh.W @ wh.W_inv
            b = old_wh.W @ (wh.mu - old_wh.mu)
            T = (old_norm.scale / norm.scale) * affine_feature_map(A, b)
            m = T @ state.m
            m[0] += (old_norm.offset - norm.offset) / norm.scale
            if self.shrink > 0:
                m = (1 - self.shrink) * m + self.shrink * fmap.prior_mean()
        H = fmap.features(Z)
        i, j = tril_indices(d)
        L = np.concatenate([np.full(1 + d, self.free_var),
                            np.where(i == j, 1.0, 2.0) * self.prior_var])
        HL = H * L
        S = HL @ H.T
        S[np.diag_indices_from(S)] += self.noise_var
        resid = y - H @ m
        alpha = np.linalg.solve(S, resid)
        state.m = m + HL.T @ alpha
        state.P = np.zeros((1, 1))
        return state.settle(wh, norm)


make = more_variant("more-rls-lc", "lab probe: MORE with a least-change recursive quadratic",
                    LeastChangeRLS, Full, _rls)
