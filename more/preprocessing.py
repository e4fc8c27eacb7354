"""Data preprocessing: whitening of samples and normalisation of rewards (thesis 2.6).

Both transformations are invertible.  A quadratic model fitted in whitened coordinates
maps back to the original ones exactly (:meth:`Whitening.model_to_original`); one
fitted to normalised rewards maps back to the (warped) reward scale through the affine
part of the normalisation (:meth:`RewardNormalizer.model_to_original`; exact for plain
standardisation).

Reward transform (``reward_transform``, default ``"auto"``, :class:`Preprocessing`).
Thesis 2.6 names the "high range of objective values, and sharp bumps in reward from
penalties (e.g. collisions)" as the key difficulty.  On the via-point task returns span
-7e5 (arm at rest) to about -1, and a collision costs 1e4: after plain standardisation a
few penalised samples carry almost all the variance of the pool, the least-squares
quadratic fits *them*, and the bulk of the samples, where the optimum is, has a spread
of ~0.01 in normalised units.  The ``"robust"`` transform compresses the bad tail
logarithmically (:func:`soft_clip` below the pool's median minus ``clip`` robust
standard deviations) and then standardises.  5 robust deviations
(:data:`DEFAULT_CLIP`) is the smallest clip that left Rosenbrock unchanged
(``docs/lab/more-tuning.md``, "Registry defaults").  The ``"rank"`` transform (issue 31)
replaces each reward of the pool by the normal score of its rank, ``Phi^-1((r - 1/2) / n)``
(ties share their mean rank; the scores interpolated linearly between the pool's rewards,
so that the warp is a strictly increasing function), then standardises: the quadratic is
fitted to what CMA-ES's selection sees, the order of the samples, on a normal scale.  The
reaching returns span five decades (sums of squared distances) and collisions add cliffs
of 1e4: a linear fit to the returns steers worse than CMA-ES's selection of the best samples
(``docs/lab/early-phase.md``), and a fit to the scores of their ranks steers as selection
does while keeping a model (on the tuning instances, episodes to 1 cm 0.65-0.85 times
those of the log warp it replaced; held out, on hole 0.26-0.63 times, on viapoint
0.78 times for more-rls; ``docs/lab/warp-rule.md`` section 7).  Where the returns are
what a quadratic fits (the smooth test functions) the ranks only bend them: the
pool-fitted variants take up to 2.6 times the robust transform's evaluations on the
sphere and the ellipsoid.  ``"auto"`` (the
default, :meth:`Preprocessing.auto_transform`) takes the rank scores until the
surrogate's last model ranks the new batches well, then ``"robust"`` for the rest of the
run; the rule and the measurements behind it are in ``docs/lab/warp-rule.md``.  The log
warp that ``"auto"`` used before (issues 22 and 31, compression from the pool's best reward
down) was measured and removed (``docs/lab/removed-options.md``).

``"select"`` (issue 31, the default of the surrogates fitted afresh on the pool by least
squares: more-ls, more-ls-block, more-ls-lowrank, more-ls-auto) makes the same choice at
every fit, by cross-validation instead of a running record: the surrogate fits both
:data:`SELECT_TRANSFORMS` and keeps ``"robust"`` where its leave-one-out predictions rank
the pool at least :data:`AUTO_SWITCH` well (Spearman) and better than the rank scores'
do (:func:`select_transform`), else the rank scores.  A pool-fitted surrogate carries no
belief from fit to fit, so its warp may change at every fit; a recursive one cannot
refit the pool under another warp and keeps ``"auto"``.  On the smooth test functions the
robust fit's predictions are exact and it is chosen from the first fit; on the tuning
instances of hole the robust fit never reached the bar (its correlation stayed within
-0.2-0.35 in the run traced) and the rank scores were kept throughout; on viapoint the robust fit
reaches the bar in the late phase, near the optimum (``docs/lab/warp-rule.md`` section 9).

:class:`Preprocessing` is what a surrogate takes: the two transformations with their
options, applied to a pool (:meth:`Preprocessing.apply`) and undone on a fitted model
(:meth:`Preprocessing.to_original`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.special import ndtri
from scipy.stats import rankdata, spearmanr

from more._validate import positive
from more.features import Quadratic

if TYPE_CHECKING:  # annotations only
    from more.pool import SamplePool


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

    @property
    def log_det_W_inv(self) -> float:
        """``log |det W^-1|`` (entropy changes by this amount from z- to x-coordinates)."""
        return float(np.linalg.slogdet(self.W_inv)[1])


REWARD_TRANSFORMS = ("standardize", "robust", "rank")
"""Names of the reward preprocessings of :meth:`RewardNormalizer.fit` (``method``)."""

DEFAULT_CLIP = 5.0
"""Where the ``"robust"`` transform starts compressing, in robust standard deviations."""

AUTO_SWITCH = 0.7
"""The ``"auto"`` rule leaves the rank scores once the models rank the new batches this well
(running Spearman correlation, :meth:`Preprocessing.auto_transform`)."""

AUTO_MEMORY = 0.3
"""Weight of the newest batch in the ``"auto"`` rule's running correlation."""

SELECT_TRANSFORMS = ("rank", "robust")
"""The reward transforms a ``"select"`` fit tries, the default first (:func:`select_transform`)."""


def select_transform(agreement: dict[str, float]) -> str:
    """The ``"select"`` rule (module doc): ``"robust"`` where its fit's leave-one-out
    predictions rank the pool at least :data:`AUTO_SWITCH` well (``agreement``: Spearman
    correlation of prediction and reward per transform, :func:`loo_agreement`) and better
    than the rank scores' fit, else ``"rank"``.  The bar is the ``"auto"`` rule's: below
    it neither model predicts, and the rank scores steer as selection does."""
    robust, rank = agreement["robust"], agreement["rank"]
    return "robust" if robust >= AUTO_SWITCH and robust > rank else "rank"


def loo_agreement(y: np.ndarray, residuals: np.ndarray) -> float:
    """Spearman correlation of the leave-one-out predictions ``y - residuals`` with ``y``
    (``-inf`` where a residual is not finite or the correlation undefined)."""
    if not np.all(np.isfinite(residuals)):
        return -np.inf
    rho = float(spearmanr(y - residuals, y).statistic)
    return rho if np.isfinite(rho) else -np.inf


def soft_clip(u: np.ndarray, c: float) -> np.ndarray:
    """Identity on ``u >= -c``, logarithmic below: ``-c - log(1 - c - u)`` for ``u < -c``.

    One-sided (we maximise: only the *bad* tail, e.g. collision penalties, is
    compressed; the best samples keep their values).  Strictly increasing, continuous
    with a continuous first derivative (slope 1 at ``u = -c``), and invertible
    (:func:`soft_clip_inverse`).
    """
    u = np.asarray(u, dtype=np.float64)
    return np.where(u >= -c, u, -c - np.log1p(np.maximum(-c - u, 0.0)))


def soft_clip_inverse(v: np.ndarray, c: float) -> np.ndarray:
    """Inverse of :func:`soft_clip`."""
    v = np.asarray(v, dtype=np.float64)
    return np.where(v >= -c, v, -c - np.expm1(np.maximum(-c - v, 0.0)))


@dataclass(frozen=True)
class RewardNormalizer:
    """Reward preprocessing ``y_n = (w(y) - offset) / scale`` (thesis 2.6, "normalization").

    A monotone *warp* ``w`` in reward units followed by standardisation: ``offset`` and
    ``scale`` are the mean and standard deviation of the warped pool rewards (``scale`` 1
    when they are all equal).  ``method`` (see :meth:`fit`) picks the warp, built from
    the pool's median ``center`` and robust spread ``spread`` (interquartile range /
    1.349, the standard deviation for normal rewards; the standard deviation when the IQR
    vanishes):

    * ``"standardize"``: ``w`` the identity (plain standardisation).
    * ``"robust"``: ``w(y) = center + spread * soft_clip((y - center) / spread, clip)``,
      the identity for ``y >= center - clip * spread`` and logarithmic below
      (:func:`soft_clip`): rewards far *below* the median, such as collision penalties,
      are compressed, so a penalty of 1e4 counts like ``clip + log(1e4 / spread)``
      robust deviations and a handful of them no longer dominates the least-squares fit
      of a quadratic; the upper tail (the samples we climb towards) is untouched.

    * ``"rank"``: ``w`` the pool's normal scores of ranks, ``Phi^-1((r_i - 1/2) / n)`` at
      the pool's rewards ``y_i`` (``r_i`` the rank, ties their mean rank; Hazen's
      plotting position, the choice of the field's rank-based weights being as arbitrary),
      linear between them and, beyond the pool's range, continued with the slope of the
      outermost segment, so that the warp is defined and strictly increasing everywhere
      (``knots_y``, ``knots_w``).  It depends on the pool only through the order of its
      rewards.

    Every ``w`` is strictly increasing on distinct rewards and invertible
    (:meth:`inverse`).  ``RewardNormalizer.identity()`` leaves rewards unchanged.
    :meth:`model_to_original` and the RLS carry-over use the affine part ``offset``,
    ``scale`` only: exact for ``"standardize"`` and, for ``"robust"``, wherever the warp
    is the identity; MORE's update depends on the model only up to a positive affine
    change of the reward, so the warp's shape is what matters.
    """

    offset: float
    scale: float
    method: str = "standardize"
    center: float = 0.0
    spread: float = 1.0
    clip: float = DEFAULT_CLIP
    knots_y: np.ndarray | None = field(default=None, compare=False, repr=False)
    knots_w: np.ndarray | None = field(default=None, compare=False, repr=False)

    @staticmethod
    def _moments(v: np.ndarray) -> tuple[float, float]:
        scale = float(np.std(v))
        if not np.isfinite(scale) or scale <= 1e-300:
            scale = 1.0
        return float(np.mean(v)), scale

    @classmethod
    def fit(cls, y: np.ndarray, method: str, clip: float = DEFAULT_CLIP) -> RewardNormalizer:
        """The transform ``method`` fitted to the (pool's) rewards ``y``."""
        y = np.asarray(y, dtype=np.float64)
        if method == "standardize":
            return cls(*cls._moments(y))
        if method not in REWARD_TRANSFORMS:
            raise ValueError(
                f"reward_transform: expected one of {', '.join(REWARD_TRANSFORMS)}, got {method!r}"
            )
        if method == "rank":
            return cls._rank(y)
        q25, q50, q75 = np.percentile(y, [25.0, 50.0, 75.0])
        spread = float(q75 - q25) / 1.349
        if not np.isfinite(spread) or spread <= 1e-300:
            spread = cls._moments(y)[1]
        base = cls(0.0, 1.0, method, float(q50), spread, float(clip))
        offset, scale = cls._moments(base.warp(y))
        return cls(offset, scale, method, base.center, spread, float(clip))

    @classmethod
    def _rank(cls, y: np.ndarray) -> RewardNormalizer:
        """The ``"rank"`` transform of the rewards ``y`` (class doc)."""
        scores = ndtri((rankdata(y) - 0.5) / len(y))
        knots_y, first = np.unique(y, return_index=True)
        base = cls(0.0, 1.0, "rank", knots_y=knots_y, knots_w=scores[first])
        offset, scale = cls._moments(base.warp(y))
        return cls(offset, scale, "rank", knots_y=base.knots_y, knots_w=base.knots_w)

    @staticmethod
    def _interp(v: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """The piecewise-linear function through ``(xs, ys)`` (increasing), continued
        linearly beyond both ends with the outermost slopes (slope 1 with one knot)."""
        if len(xs) == 1:
            return ys[0] + (v - xs[0])
        out = np.interp(v, xs, ys)
        lo, hi = v < xs[0], v > xs[-1]
        out[lo] = ys[0] + (v[lo] - xs[0]) * (ys[1] - ys[0]) / (xs[1] - xs[0])
        out[hi] = ys[-1] + (v[hi] - xs[-1]) * (ys[-1] - ys[-2]) / (xs[-1] - xs[-2])
        return out

    @classmethod
    def identity(cls) -> RewardNormalizer:
        """No normalisation."""
        return cls(0.0, 1.0)

    def warp(self, y: np.ndarray) -> np.ndarray:
        """The monotone warp ``w`` (reward units)."""
        y = np.asarray(y, dtype=np.float64)
        if self.method == "robust":
            return self.center + self.spread * soft_clip((y - self.center) / self.spread, self.clip)
        if self.method == "rank":
            return self._interp(np.atleast_1d(y), self.knots_y, self.knots_w).reshape(y.shape)
        return y

    def unwarp(self, w: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`warp`."""
        w = np.asarray(w, dtype=np.float64)
        if self.method == "robust":
            u = soft_clip_inverse((w - self.center) / self.spread, self.clip)
            return self.center + self.spread * u
        if self.method == "rank":
            return self._interp(np.atleast_1d(w), self.knots_w, self.knots_y).reshape(w.shape)
        return w

    def transform(self, y: np.ndarray) -> np.ndarray:
        """``y -> (w(y) - offset) / scale``."""
        return (self.warp(y) - self.offset) / self.scale

    def inverse(self, y_n: np.ndarray) -> np.ndarray:
        """``y_n -> w^-1(offset + scale * y_n)``."""
        return self.unwarp(self.offset + self.scale * np.asarray(y_n, dtype=np.float64))

    def model_to_original(self, model: Quadratic) -> Quadratic:
        """A model of normalised rewards -> a model of the warped rewards ``w(y)``.

        For ``"standardize"`` (``w`` the identity) the model of the original rewards.
        """
        R, r, r0 = model
        return Quadratic(self.scale * R, self.scale * r, self.scale * r0 + self.offset)


class Preprocessing:
    """The data preprocessing a surrogate fits on (thesis 2.6): whitening and normalisation.

    ``whiten``: samples in the whitened coordinates ``z = W (x - mu)`` of the current search
    distribution (thesis 2.6.1, 4.2.2; otherwise the original coordinates); ``normalize``:
    rewards through :class:`RewardNormalizer` with ``reward_transform`` fitted to the pool:
    ``"auto"`` (the default: ``"rank"`` while the surrogate predicts poorly, else
    ``"robust"``, :meth:`auto_transform`); ``"rank"``: the normal scores of the rewards'
    ranks in the pool, then standardised; ``"robust"``: the bad tail compressed beyond
    ``reward_clip`` robust standard deviations, then standardised; ``"standardize"``:
    standardised only; ``"select"``: ``"rank"`` or ``"robust"`` chosen at every fit by the
    surrogate's leave-one-out predictions (:func:`select_transform`; only a surrogate that
    fits the pool afresh, :attr:`more.surrogate.Surrogate.selects_transform`, takes it).
    ``reward_clip`` is the ``"robust"`` transform's only.  With ``"auto"`` the object
    holds the rule's state for one run (a restart keeps it: the landscape is the same).
    """

    def __init__(
        self,
        whiten: bool = True,
        normalize: bool = True,
        reward_transform: str = "auto",
        reward_clip: float = DEFAULT_CLIP,
    ) -> None:
        self.whiten = bool(whiten)
        self.normalize = bool(normalize)
        if reward_transform not in (*REWARD_TRANSFORMS, "auto", "select"):
            raise ValueError(
                f"reward_transform: expected one of {', '.join(REWARD_TRANSFORMS)}, auto, "
                f"select, got {reward_transform!r}"
            )
        self.reward_transform = reward_transform
        self.reward_clip = positive(reward_clip, "reward_clip")
        self.current_transform = (
            "rank" if reward_transform in ("auto", "select") else reward_transform)
        self.agreement: float | None = None  # "auto": running rank correlation
        self._last_model: Quadratic | None = None
        self._judged: int | None = None  # the batch the rule judged last
        self._fitting: int | None = None  # the newest batch of the pool being fitted
        self._model_batch: int | None = None  # ... and of the pool the last model came from
        self._settled = False  # "auto": robust for good

    def auto_transform(self, pool: SamplePool) -> str:
        """The ``"auto"`` rule: the rank scores while the surrogate's models predict poorly.

        The rank scores steer like selection where the returns span decades and a
        quadratic model of them is poor, as in the reaching tasks; where the model
        predicts, the returns are what a quadratic fits and the ranks only bend them.  The
        rule was chosen with the log warp in the first phase (issue 31; on the sphere the
        log warp alone cost 2-16 times the evaluations, ``docs/lab/warp-rule.md``) and
        kept, thresholds unchanged, when the rank scores replaced it (section 7 there).
        The first fit takes the rank scores; before each later fit the last model predicts
        the pool's unused (newest) samples, and once the Spearman correlation of prediction and
        return, in a running mean of weight :data:`AUTO_MEMORY` per batch, reaches
        :data:`AUTO_SWITCH`, ``"robust"`` for the rest of the run: the warp changes once
        at most, because a recursive surrogate's carried belief is in the warp's scale
        (starting robust and switching to the log warp cost hole 2.7 times the episodes to
        10 cm).
        """
        new = pool.counts == 0
        batch = hash(pool.y[new].tobytes())
        self._fitting = batch
        # each batch judged once (RLSAuto applies once per level), never by a model fitted on it
        if (not self._settled and self._last_model is not None and new.sum() >= 3
                and batch not in (self._judged, self._model_batch)):
            self._judged = batch
            rho = float(spearmanr(self._last_model(pool.X[new]), pool.y[new]).statistic)
            rho = rho if np.isfinite(rho) else 0.0  # constant predictions or returns
            self.agreement = rho if self.agreement is None else (
                (1.0 - AUTO_MEMORY) * self.agreement + AUTO_MEMORY * rho)
            self._settled = self.agreement >= AUTO_SWITCH
            self.current_transform = "robust" if self._settled else "rank"
        return self.current_transform

    def apply(
        self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray,
        whitening: Callable[[np.ndarray, np.ndarray], Whitening] = Whitening.from_distribution,
        method: str | None = None,
    ) -> tuple[np.ndarray, np.ndarray, Whitening, RewardNormalizer]:
        """Whitened samples, normalised rewards and the two (invertible) transformations;
        ``whitening(mean, cov)`` builds the whitening (the structured surrogates pass the
        block-diagonal one, :meth:`more.maps.FeatureMap.whitening`).  ``method``: a reward
        transform of :data:`SELECT_TRANSFORMS`, which a ``"select"`` fit passes for each of
        its candidates; otherwise that of ``reward_transform`` (and ``"auto"``'s rule)."""
        d = pool.dim
        if self.whiten:
            wh = whitening(mean, cov)
        else:
            wh = Whitening(np.zeros(d), np.eye(d), np.eye(d), "none")
        if self.reward_transform == "select":
            if method not in SELECT_TRANSFORMS:
                raise ValueError(f"reward_transform 'select': a fit passes one of "
                                 f"{', '.join(SELECT_TRANSFORMS)}, got {method!r}")
        elif self.reward_transform == "auto":
            method = self.auto_transform(pool)
        else:
            method = self.reward_transform
        y, norm = self.normalised(pool, method)
        return wh.transform(pool.X), y, wh, norm

    def normalised(self, pool: SamplePool, method: str) -> tuple[np.ndarray, RewardNormalizer]:
        """The pool's rewards under the transform ``method`` (with ``normalize``) and the
        normaliser: what :meth:`apply` gives beside the samples, for a ``"select"`` fit's
        second candidate without a second whitening."""
        norm = (
            RewardNormalizer.fit(pool.y, method, self.reward_clip)
            if self.normalize
            else RewardNormalizer.identity()
        )
        return norm.transform(pool.y), norm

    def chose(self, method: str) -> None:
        """A ``"select"`` fit took the transform ``method`` (kept in ``current_transform``)."""
        self.current_transform = method

    def to_original(self, model_z: Quadratic, wh: Whitening, norm: RewardNormalizer) -> Quadratic:
        """A model of normalised rewards in whitened coordinates -> original ones (with
        ``"auto"`` also kept, to predict the next batch: :meth:`auto_transform`)."""
        model = norm.model_to_original(wh.model_to_original(model_z))
        if self.reward_transform == "auto":
            self._last_model, self._model_batch = model, self._fitting
        return model
