"""Pool-free Kalman-filter surrogates: the thesis's future work (6.2) as small classes.

Thesis 6.2 lists "remove sample pool", "usage of state transition model (kalman filter
prediction step)" and "learning the model noise".  Chapter 4.2 uses only the update
step of the Kalman filter (eq. 2.8) with ``A = I`` and re-processes a pool of old
samples at every fit (4.2.1 calls this "theoretically unsound").  Here:

* :class:`KF` (``more-kf``): **every sample enters the filter once** (the samples of
  the current batch, ``pool.counts == 0``; the pool only hands the batch over and
  supplies the reward normalisation).  Old information is forgotten by the random-walk
  drift ``Q_n = drift I`` per processed sample (Alg. 1's "adding the model noise"),
  not by refitting a pool.  Between iterations the **prediction step** (eq. 2.7)

      m^- = T m + c,      P^- = T P T^T + kl_noise * KL(q_new || q_old) I,

  is the state transition of the model's coefficients when the search distribution
  moves: the whitened coordinates ``z = W (x - mu)`` and the reward normalisation
  ``(y - o) / s`` of the new iteration are affine in the old ones, so a quadratic in the
  old coordinates is *exactly* a quadratic in the new ones, and its coefficients map
  linearly, ``T = (s_old / s_new) M(A, b)`` (:func:`more.features.affine_feature_map`,
  ``z_old = A z_new + b``), ``c = (o_old - o_new) / s_new e_0``.  This is the thesis's
  missing "good state transition model" (4.2: "As we did not find a good state
  transition model we only use the update step").  The process noise grows with the
  KL divergence of the step, because the farther the distribution moves the less the
  local quadratic of the old region says about the new one.  (``more-rls`` applies the
  same map, :meth:`more.rls.RLS._carry_over`, without process noise.)
* :class:`AdaptiveNoiseKF` (``more-kf-noise``): the measurement noise ``sigma^2`` is
  learned from the data by the variational-Bayes adaptive Kalman filter of Sarkka and
  Nummenmaa (2009, "Recursive noise adaptive Kalman filtering by variational Bayesian
  approximations", IEEE TAC 54(3)), one fixed-point iteration per sample: an
  inverse-gamma belief ``IG(a, b)`` over ``sigma^2`` (in normalised reward units)
  with forgetting ``a^- = rho a``, ``b^- = rho b``; ``a = a^- + 1/2``; the Kalman update
  with ``sigma^2 = b^- / a``; then ``b = b^- + ((y - h m)^2 + h P h^T) / 2`` with the
  posterior ``m, P``.  The estimate is ``b / a``.  Thesis 6.1 reports that the RLS
  surrogate "did not work with ... noisy objective functions": with ``sigma^2`` fixed
  at 1 the filter cannot tell a noisy reward from a curvature it has to follow.  The
  noise belief is kept in normalised reward units and is *not* rescaled when the
  normalisation changes: ``sigma^2`` mixes true noise (constant in raw units) and the
  misfit of the quadratic (which shrinks with the search region), and rescaling by
  ``(s_old / s_new)^2`` made the estimate grow geometrically while the distribution
  contracted on a noise-free sphere (the evidence of four samples per iteration could
  not keep up); the forgetting ``rho`` lets the estimate track the ratio instead.

Thesis typos corrected here as in :mod:`more.rls`: eq. 2.8 prints ``P_k^T`` in ``S_k``
where ``P_k^-`` is meant; the prior model is ``R = -I`` (we maximise).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.blas import dger as _dger

from more._validate import in_unit_interval, non_negative, positive
from more.features import Quadratic, beta_to_quadratic, quadratic_features
from more.pool import SamplePool
from more.preprocessing import DEFAULT_CLIP, RewardNormalizer, Whitening
from more.rls import RLS


def whitened_step_kl(old: Whitening, new: Whitening) -> float:
    """``KL(N(mu_new, Sigma_new) || N(mu_old, Sigma_old))`` from the two whitenings.

    In the old whitened coordinates the new distribution is ``N(b, A A^T)`` with
    ``A = W_old W_new^-1`` and ``b = W_old (mu_new - mu_old)``, and the old one is
    ``N(0, I)``: ``KL = 1/2 (|A|_F^2 + |b|^2 - d - 2 log|det A|)``.
    """
    A = old.W @ new.W_inv
    b = old.W @ (new.mu - old.mu)
    logdet = float(np.linalg.slogdet(A)[1])
    return max(0.0, 0.5 * (float(np.sum(A * A)) + float(b @ b) - len(b) - 2.0 * logdet))


class KF(RLS):
    """Pool-free Kalman filter over the quadratic's coefficients, with a prediction step."""

    name = "kf"

    def __init__(
        self,
        *,
        drift: float = 1e-3,
        kl_noise: float = 0.1,
        noise_var: float = 1.0,
        prior_var: float = 1.0,
        whiten: bool = True,
        normalize: bool = True,
        reward_transform: str = "standardize",
        reward_clip: float = DEFAULT_CLIP,
    ) -> None:
        super().__init__(
            drift=drift,
            noise_var=noise_var,
            prior_var=prior_var,
            use_pool=False,
            carry_state=True,
            whiten=whiten,
            normalize=normalize,
            reward_transform=reward_transform,
            reward_clip=reward_clip,
        )
        self.kl_noise = non_negative(kl_noise, "kl_noise")
        self.last_step_kl = 0.0

    def predict(self, wh: Whitening, norm: RewardNormalizer) -> None:
        """Prediction step (eq. 2.7): exact map to the new coordinates plus KL-scaled noise."""
        assert self._wh is not None
        self.last_step_kl = whitened_step_kl(self._wh, wh)
        self._carry_over(wh, norm)
        if self.kl_noise > 0.0 and self.last_step_kl > 0.0:
            self.P[np.diag_indices_from(self.P)] += self.kl_noise * self.last_step_kl

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        Z, y, wh, norm = self._preprocess(pool, mean, cov)
        if self.m is None:
            self.m, self.P = self.prior(pool.dim)
        else:
            self.predict(wh, norm)
        rows = np.flatnonzero(np.asarray(pool.counts) == 0)  # each sample enters once
        self.update(quadratic_features(Z[rows]), y[rows], np.full(len(rows), self.drift))
        self._wh, self._norm = wh, norm
        return self._to_original(beta_to_quadratic(self.m, pool.dim), wh, norm)


class AdaptiveNoiseKF(KF):
    """:class:`KF` whose measurement noise is learned online (variational Bayes, see module)."""

    name = "kf-noise"

    def __init__(
        self,
        *,
        noise_forgetting: float = 0.99,
        noise_prior_count: float = 2.0,
        **kf_options,
    ) -> None:
        super().__init__(**kf_options)
        self.noise_forgetting = in_unit_interval(noise_forgetting, "noise_forgetting")
        if self.noise_forgetting == 0.0:
            raise ValueError("noise_forgetting: expected a number in (0, 1], got 0")
        self.noise_prior_count = positive(noise_prior_count, "noise_prior_count")
        self.noise_a = 0.5 * self.noise_prior_count
        self.noise_b = self.noise_a * self.noise_var

    @property
    def noise_estimate(self) -> float:
        """``b / a``: the learned measurement-noise variance (normalised reward units)."""
        return self.noise_b / self.noise_a

    def reset(self) -> None:
        super().reset()
        self.noise_a = 0.5 * self.noise_prior_count
        self.noise_b = self.noise_a * self.noise_var

    def update(self, H: np.ndarray, y: np.ndarray, q: np.ndarray) -> None:
        """Alg. 1 with the VB noise update of Sarkka and Nummenmaa (2009) per sample."""
        m, rho = self.m, self.noise_forgetting
        a, b = self.noise_a, self.noise_b
        P = np.ascontiguousarray(self.P)
        Pt = P.T
        diag = np.diag_indices_from(P)
        for h, yn, qn in zip(H, y, q, strict=True):
            if qn > 0.0:
                P[diag] += qn
            a_pred, b_pred = rho * a, rho * b
            a = a_pred + 0.5
            s2 = max(b_pred / a, 1e-300)
            Ph = P @ h
            hPh = float(h @ Ph)
            S = hPh + s2
            v = yn - float(h @ m)
            K = Ph / S
            m += K * v
            _dger(-1.0, Ph, K, a=Pt, overwrite_a=True)
            # posterior residual y - h m = v s2 / S and h P h^T = hPh s2 / S
            b = b_pred + 0.5 * ((v * s2 / S) ** 2 + hPh * s2 / S)
        self.P = 0.5 * (P + P.T)
        self.noise_a, self.noise_b = a, b
        if not math.isfinite(b):
            raise FloatingPointError("kf-noise: non-finite noise estimate")
