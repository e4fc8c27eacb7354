"""Recursive least squares with a drift model (thesis chapter 4, Algorithm 1).

The surrogate's coefficients ``beta`` (of ``phi(z) = [1, z, tril(z z^T)]``) follow a
Gaussian random walk and are tracked with the Kalman filter's update step (eq. 2.8 with
identity transition ``A = I``, prediction ``P^- = P + Q``):

    P_n^-  = P_{n-1} + Q_n
    S_n    = X_n P_n^- X_n^T + sigma^2          (eq. 2.8 prints P_k^T; P_k^- is right)
    K_n    = P_n^- X_n^T / S_n
    m_n    = m_{n-1} + K_n (y_n - X_n m_{n-1})
    P_n    = P_n^- - K_n S_n K_n^T

Choices the thesis leaves open, made here:

* Prior ``m0 = (0, 0, tril(-I))``, i.e. ``R = -I``: we *maximise*, so the prior model is
  concave (the thesis's ``R = I`` is the minimisation convention).  ``P0 = delta I``.
* Drift ``Q_n = q I`` per processed sample, in the whitened and normalised coordinates.
* Older samples get more model noise (thesis 4.2.1; the formula is missing from the
  text): a sample that earlier fits have used ``c`` times is processed with
  ``Q_n = q (1 + age_weight * c)``, so a new sample (``c = 0``) gets ``q``.
* Sample pool (``use_pool=True``): every fit processes the whole pool, oldest first and
  newest last, on top of the state carried over from the previous fit.  With
  ``use_pool=False`` only samples no fit has used yet are processed (pure recursion).
* Carrying the state between iterations: the whitened coordinates ``z = W (x - mu)`` and
  the reward normalisation ``y_n = (y - o) / s`` change every iteration.  Both are affine,
  so the belief ``N(m, P)`` over the old coefficients maps *exactly* to a belief over the
  new ones: ``m' = T m + c``, ``P' = T P T^T`` with ``T = (s_old / s_new) M`` where ``M``
  re-expresses a quadratic in old coordinates as one in new coordinates
  (:func:`more.features.affine_feature_map`) and ``c = (o_old - o_new) / s_new e_0``.
  ``carry_state=False`` instead restarts from the prior at every fit.  With a
  nonlinear reward transform (``reward_transform="robust"``, the registry default) only
  its affine part (``offset``, ``scale`` of the warped rewards) is mapped; the warp
  itself changes only for the compressed bad tail, and the drift absorbs the rest.
* Cost: the updates stay sequential (with drift ``Q_n > 0`` a block/information-form
  update of the pool is *not* equivalent); the rank-one downdate of ``P`` is done in place
  with BLAS ``dger``, which brought a d = 25 ask+tell from ~20 ms to ~12 ms.
* ``locality`` (off by default): a sample weighted ``w`` by
  :func:`more.surrogate.locality_weights` is processed with measurement noise
  ``sigma^2 / w``, the filter's form of locally weighted regression.
* Warm start: the first fit processes everything in the pool; the MORE optimiser's
  ``warm_start`` option makes the first iteration draw a larger batch.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.blas import dger as _dger

from more._validate import non_negative, positive
from more.features import (
    Quadratic,
    affine_feature_map,
    beta_to_quadratic,
    n_features,
    quadratic_features,
    quadratic_to_beta,
)
from more.pool import SamplePool
from more.preprocessing import DEFAULT_CLIP, RewardNormalizer, Whitening
from more.surrogate import Surrogate, locality_weights


class RLS(Surrogate):
    """Recursive least squares (Kalman update, identity transition) surrogate."""

    name = "rls"

    def __init__(
        self,
        *,
        drift: float = 1e-4,
        noise_var: float = 1.0,
        prior_var: float = 1.0,
        age_weight: float = 0.0,
        use_pool: bool = True,
        carry_state: bool = True,
        whiten: bool = True,
        normalize: bool = True,
        reward_transform: str = "standardize",
        reward_clip: float = DEFAULT_CLIP,
        locality: float | None = None,
    ) -> None:
        super().__init__(
            whiten=whiten,
            normalize=normalize,
            reward_transform=reward_transform,
            reward_clip=reward_clip,
        )
        self.drift = non_negative(drift, "drift")
        self.noise_var = positive(noise_var, "noise_var")
        self.prior_var = positive(prior_var, "prior_var")
        self.age_weight = non_negative(age_weight, "age_weight")
        self.locality = None if locality is None else positive(locality, "locality")
        self.use_pool = bool(use_pool)
        self.carry_state = bool(carry_state)
        self.m: np.ndarray | None = None
        self.P: np.ndarray | None = None
        self._wh: Whitening | None = None
        self._norm: RewardNormalizer | None = None

    def min_samples(self, dim: int) -> int:
        return 1

    def reset(self) -> None:
        """Forget the carried state; the next fit starts from the prior."""
        self.m = self.P = self._wh = self._norm = None

    def prior(self, dim: int) -> tuple[np.ndarray, np.ndarray]:
        """``m0`` (model ``-z^T z``) and ``P0 = delta I``."""
        m0 = quadratic_to_beta(Quadratic(-np.eye(dim), np.zeros(dim), 0.0))
        return m0, self.prior_var * np.eye(n_features(dim))

    def _carry_over(self, wh: Whitening, norm: RewardNormalizer) -> None:
        """Re-express ``N(m, P)`` in the new whitened/normalised coordinates (exactly)."""
        old_wh, old_norm = self._wh, self._norm
        assert old_wh is not None and old_norm is not None
        # z_old = W_old (x - mu_old) with x = mu + W^-1 z  =>  z_old = A z + b
        A = old_wh.W @ wh.W_inv
        b = old_wh.W @ (wh.mu - old_wh.mu)
        T = (old_norm.scale / norm.scale) * affine_feature_map(A, b)
        self.m = T @ self.m
        self.m[0] += (old_norm.offset - norm.offset) / norm.scale
        P = T @ self.P @ T.T
        self.P = 0.5 * (P + P.T)

    def update(self, H: np.ndarray, y: np.ndarray, q: np.ndarray,
               noise: np.ndarray | None = None) -> None:
        """Algorithm 1 over the rows of ``H`` (design matrix), with drift ``q_n I`` each and
        measurement noise ``noise_n`` (default ``noise_var`` for every row)."""
        m = self.m
        noise = np.full(len(y), self.noise_var) if noise is None else noise
        P = np.ascontiguousarray(self.P)
        Pt = P.T  # Fortran-ordered view of the same memory, for BLAS's in-place rank-1 update
        diag = np.diag_indices_from(P)
        for h, yn, qn, s2 in zip(H, y, q, noise, strict=True):
            if qn > 0.0:
                P[diag] += qn  # P_n^- = P_{n-1} + Q_n
            Ph = P @ h
            S = float(h @ Ph) + s2
            K = Ph / S
            m += K * (yn - float(h @ m))
            # P -= K Ph^T (= P^- h h^T P^- / S), in place: dger on P^T, the same matrix
            # up to rounding since K Ph^T is symmetric; 10x faster than np.outer at D=351
            _dger(-1.0, Ph, K, a=Pt, overwrite_a=True)
        self.P = 0.5 * (P + P.T)

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        Z, y, wh, norm = self._preprocess(pool, mean, cov)
        counts = np.asarray(pool.counts)
        fresh = self.m is None or not self.carry_state
        if fresh:
            self.m, self.P = self.prior(pool.dim)
            rows = np.arange(len(y))  # warm start: the whole pool
        else:
            self._carry_over(wh, norm)
            rows = np.arange(len(y)) if self.use_pool else np.flatnonzero(counts == 0)
        q = self.drift * (1.0 + self.age_weight * counts[rows])
        w = locality_weights(Z[rows], self.locality)
        noise = None if w is None else self.noise_var / np.maximum(w, 1e-300)
        self.update(quadratic_features(Z[rows]), y[rows], q, noise)
        self._wh, self._norm = wh, norm
        return self._to_original(beta_to_quadratic(self.m, pool.dim), wh, norm)
