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
  linearly, ``T = (s_old / s_new) M(A, b)`` (:meth:`more.maps.full.FullMap.carry`,
  ``z_old = A z_new + b``), ``c = (o_old - o_new) / s_new e_0``.  This is the thesis's
  missing "good state transition model" (4.2: "As we did not find a good state
  transition model we only use the update step").  The process noise grows with the
  KL divergence of the step, because the farther the distribution moves the less the
  local quadratic of the old region says about the new one.  (``more-rls`` applies the
  same map, :meth:`more.kalman.KalmanState.carry_to`, without process noise.)
The filter itself (eq. 2.8 and its typos corrected) is :class:`more.kalman.KalmanState`;
:class:`KF` is :class:`more.estimators.rls.RLS` (the template, its options) with the
prediction step and each sample once.  A learned measurement noise (the variational-Bayes
filter of Sarkka and Nummenmaa 2009, registered as ``more-kf-noise``) left the registry
with its numbers (``docs/lab/removed-variants.md``).
"""

from __future__ import annotations

import numpy as np

from more._validate import non_negative
from more.estimators.rls import RLS
from more.maps import FeatureMap, MapRule
from more.pool import SamplePool
from more.preprocessing import Preprocessing
from more.rewards import RewardNormalizer
from more.whitening import Whitening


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
    """Pool-free Kalman filter over the quadratic's coefficients, with a prediction step
    (module doc); the measurement noise is ``noise_var``."""

    kind = "kf"

    def __init__(
        self,
        preprocessing: Preprocessing | None = None,
        maps: MapRule | None = None,
        *,
        drift: float = 1e-3,
        kl_noise: float = 0.1,
        noise_var: float = 1.0,
        prior_var: float = 1.0,
        prior_curvature: float = 1.0,
    ) -> None:
        super().__init__(preprocessing, maps, drift=drift, noise_var=noise_var,
                         prior_var=prior_var, prior_curvature=prior_curvature)  # fmt: skip
        self.kl_noise = non_negative(kl_noise, "kl_noise")
        self.last_step_kl = 0.0

    def predict(
        self, wh: Whitening, norm: RewardNormalizer, fmap: FeatureMap | None = None
    ) -> None:
        """Prediction step (eq. 2.7): exact map to the new coordinates plus KL-scaled noise."""
        state = self.state
        assert state.wh is not None
        self.last_step_kl = whitened_step_kl(state.wh, wh)
        state.carry_to(wh, norm, fmap)
        if self.kl_noise > 0.0 and self.last_step_kl > 0.0:
            state.P[np.diag_indices_from(state.P)] += self.kl_noise * self.last_step_kl

    def rows(self, pool: SamplePool) -> np.ndarray:
        """Each sample enters once: the batch no fit has used (``pool.counts == 0``)."""
        return np.flatnonzero(np.asarray(pool.counts) == 0)

