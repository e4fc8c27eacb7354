"""The Kalman state the recursive surrogates share (thesis chapter 4, Algorithm 1).

The coefficients ``beta`` of the quadratic (features ``phi(z) = [1, z, tril(z z^T)]``)
carry a Gaussian belief ``N(m, P)`` that the Kalman filter's update step (eq. 2.8, with
identity transition ``A = I`` and prediction ``P^- = P + Q``) refines one sample at a
time:

    P_n^-  = P_{n-1} + Q_n
    S_n    = X_n P_n^- X_n^T + sigma^2          (eq. 2.8 prints P_k^T; P_k^- is right)
    K_n    = P_n^- X_n^T / S_n
    m_n    = m_{n-1} + K_n (y_n - X_n m_{n-1})
    P_n    = P_n^- - K_n S_n K_n^T

:class:`KalmanState` holds the belief, the coordinates it is expressed in (the whitening
and reward normalisation of the fit that left it) and the operations on it:

* :meth:`KalmanState.start`: the prior ``m0``, the coefficients of ``R = -kappa I`` on the
  belief's feature map (:mod:`more.maps`): we *maximise*, so the prior model is concave
  (the thesis's ``R = I``, ``kappa = 1``, is the minimisation convention; ``kappa`` is
  the estimators' ``prior_curvature``); ``P0 = delta I``;
* :meth:`KalmanState.carry_to`: the whitened coordinates ``z = W (x - mu)`` and the
  reward normalisation ``y_n = (y - o) / s`` change every iteration.  Both are affine, so
  the belief over the old coefficients maps *exactly* to a belief over the new ones:
  ``m' = T m + c``, ``P' = T P T^T`` with ``T = (s_old / s_new) M`` where ``M``
  re-expresses a quadratic in old coordinates as one in new coordinates (the feature
  map's :meth:`~more.maps.FeatureMap.carry`: exact for the full quadratic, sparse for a
  block one, a projection for the low-rank one, whose basis changes) and ``c = (o_old -
  o_new) / s_new e_0``.
  With a warping reward transform (``"rank"``, ``"robust"``) only its affine part is mapped;
  the drift absorbs the change of the warp between iterations;
* :meth:`KalmanState.update`: Algorithm 1 over the rows of a design matrix, with drift
  ``Q_n = q I`` per sample and a fixed measurement noise.  The updates stay sequential (with drift
  ``Q_n > 0`` a block update is *not* equivalent); the rank-one downdate of ``P`` is done
  in place with BLAS ``dger`` (a d = 25 ask+tell went from ~20 ms to ~12 ms). For the full
  map from :data:`more.maps.full.LARGE_BELIEF_DIM` on, the same sequential recursion keeps
  its downdates aside and writes ``P`` once per fit (:meth:`KalmanState._update_deferred`:
  at d = 50 60 -> 25 ms per fit of 75 rows).

Used by the recursive estimators (:mod:`more.estimators.rls`, :mod:`more.estimators.kf`,
:mod:`more.estimators.auto`),
which differ only in which samples they process and what happens to the belief between fits.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.linalg.blas import dger as _dger

from more._validate import non_negative, positive
from more.features import Quadratic
from more.maps.full import FullMap
from more.preprocessing import to_original
from more.rewards import RewardNormalizer
from more.whitening import Whitening

if TYPE_CHECKING:  # annotations only
    from more.maps import FeatureMap


def filter_options(
    drift: float, noise_var: float, prior_var: float, prior_curvature: float
) -> tuple[float, float, float, float]:
    """The options every recursive estimator shares, validated: ``drift >= 0`` (``Q_n =
    drift I`` per sample), ``noise_var > 0`` (the measurement noise), ``prior_var > 0``
    (``P0 = prior_var I``), ``prior_curvature >= 0`` (the prior mean ``R0 = -kappa I``); a
    ValueError naming the option otherwise."""
    return (non_negative(drift, "drift"), positive(noise_var, "noise_var"),
            positive(prior_var, "prior_var"), non_negative(prior_curvature, "prior_curvature"))


class KalmanState:
    """The belief ``N(m, P)`` over a feature map's coefficients, and its coordinates."""

    def __init__(self) -> None:
        self.m: np.ndarray | None = None
        self.P: np.ndarray | None = None
        self.map: FeatureMap | None = None
        self.prior_var = 1.0
        self.wh: Whitening | None = None
        self.norm: RewardNormalizer | None = None

    @property
    def empty(self) -> bool:
        return self.m is None

    def clear(self) -> None:
        """Forget the belief; the next fit starts from the prior."""
        self.m = self.P = self.map = self.wh = self.norm = None

    def start(self, fmap: FeatureMap, prior_var: float, prior_curvature: float = 1.0) -> None:
        """Begin from the prior: ``m0`` the map's ``R = -I`` times ``prior_curvature`` (the
        thesis's 1; 0 the flat prior), ``P0 = prior_var I``."""
        self.map, self.prior_var = fmap, prior_var
        self.m = prior_curvature * fmap.prior_mean()
        self.P = prior_var * np.eye(fmap.n_features)

    def carry_to(
        self, wh: Whitening, norm: RewardNormalizer, fmap: FeatureMap | None = None
    ) -> None:
        """Re-express ``N(m, P)`` in the new whitened/normalised coordinates, on ``fmap``
        (default: the map it is on; module doc): the map's :meth:`~more.maps.FeatureMap.carry`,
        and ``prior_var nu`` on the variances it names."""
        old_wh, old_norm, old = self.wh, self.norm, self.map
        assert old_wh is not None and old_norm is not None and old is not None
        new = old if fmap is None else fmap
        # z_old = W_old (x - mu_old) with x = mu + W^-1 z  =>  z_old = A z + b
        A = old_wh.W @ wh.W_inv
        b = old_wh.W @ (wh.mu - old_wh.mu)
        self.m, P, added = new.carry(old, self.m, self.P, A, b, old_norm.scale / norm.scale,
                                     (old_norm.offset - norm.offset) / norm.scale)
        if added is not None:
            s, nu = added
            P[s, s] += self.prior_var * nu
        self.P = np.ascontiguousarray(P)
        self.map = new

    def settle(self, wh: Whitening, norm: RewardNormalizer) -> Quadratic:
        """After a fit: keep the coordinates the belief is now in, give the model it means
        in the original coordinates and reward scale."""
        assert self.map is not None and self.m is not None
        self.wh, self.norm = wh, norm
        return to_original(self.map.to_quadratic(self.m), wh, norm)

    def update(self, H: np.ndarray, y: np.ndarray, drift: float, noise_var: float) -> None:
        """Algorithm 1 over the rows of ``H`` (design matrix) and ``y``: drift ``drift I``
        before each row, measurement noise ``noise_var``."""
        if isinstance(self.map, FullMap) and self.map.large:
            self._update_deferred(H, y, drift, noise_var)  # below: the pinned runs' update
        else:
            self._update_sequential(H, y, drift, noise_var)

    def _update_sequential(self, H: np.ndarray, y: np.ndarray, drift: float,
                           noise_var: float) -> None:
        """:meth:`update` row by row, the covariance downdated in place per row."""
        m = self.m
        P = np.ascontiguousarray(self.P)
        Pt = P.T  # Fortran-ordered view of the same memory, for BLAS's in-place rank-1 update
        diag = np.diag_indices_from(P)
        for h, yn in zip(H, y, strict=True):
            if drift > 0.0:
                P[diag] += drift  # P_n^- = P_{n-1} + Q_n
            Ph = P @ h
            hPh = float(h @ Ph)
            S = hPh + noise_var
            v = yn - float(h @ m)
            K = Ph / S
            m += K * v
            # P -= K Ph^T (= P^- h h^T P^- / S), in place: dger on P^T, the same matrix
            # up to rounding since K Ph^T is symmetric; 10x faster than np.outer at D=351
            _dger(-1.0, Ph, K, a=Pt, overwrite_a=True)
        self.P = 0.5 * (P + P.T)

    def _update_deferred(self, H: np.ndarray, y: np.ndarray, drift: float,
                         noise_var: float) -> None:
        """:meth:`update`'s recursion with the covariance's downdates deferred: after ``n``
        rows ``P_n = P_0 + n q I - U_n^T U_n`` with ``U_n``'s rows ``u_i = P_i^- h_i /
        sqrt(S_i)``, so ``P_n^- h = P_0 h + (n + 1) q h - U_n^T (U_n h)`` and ``P_0 H^T`` is
        one product: two passes over ``P`` per fit instead of three per row (the same
        recursion, another rounding)."""
        m = self.m
        P0 = self.P
        k = len(y)
        G = H @ P0  # row n: (P_0 h_n)^T, P_0 symmetric
        U = np.empty_like(G)  # row n: u_n^T
        for n, (h, yn) in enumerate(zip(H, y, strict=True)):
            Ph = G[n] + ((n + 1) * drift) * h  # P_n^- h (eq. 2.8), less the downdates:
            Ph -= (U[:n] @ h) @ U[:n]  # exact zeros at n = 0
            S = float(h @ Ph) + noise_var
            v = yn - float(h @ m)
            m += Ph * (v / S)
            U[n] = Ph / np.sqrt(S)
        P = P0 - U.T @ U
        P[np.diag_indices_from(P)] += k * drift
        self.P = 0.5 * (P + P.T)
