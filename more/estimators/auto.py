"""The automatic choice among feature maps: a ladder of maps (linear, diagonal, block, full),
the model chosen at every fit by out-of-sample error (issue 22).

* :class:`LSAuto` (``more-ls-auto``): ridge regression on every map of the ladder; the map
  *and* the ridge chosen by the closed-form leave-one-out error of ridge regression
  (:class:`more.estimators.ridge.RidgePath`), so that a fit is possible from the first
  batch (3 samples) and the full quadratic is taken only once it predicts left-out samples
  better than the structured ones.
* :class:`RLSAuto` (``more-rls-auto``): the recursive ladder, the model's complexity chosen
  by the filters' innovations; the rest of this page.

One recursive filter per level of the ladder, simplest first:

=========  ============================  ===========================================
level      features ``D`` (d = 25)       filter, whitening
=========  ============================  ===========================================
linear     ``1 + d`` (26)                :class:`~more.maps.block.BlockMap` (0),
                                         full Cholesky whitening
diagonal   ``1 + 2 d`` (51)              as RLS on :class:`~more.maps.block.Block` (1)
                                         (whitening by the covariance's diagonal)
block      ``1 + d + (d/b) b(b+1)/2``    as RLS on :class:`~more.maps.block.Block`
           (101)                         (block-diagonal whitening)
full       ``1 + d + d(d+1)/2`` (351)    as :class:`~more.estimators.rls.RLS` (exact
                                         :class:`~more.maps.full.FullMap`, full Cholesky
                                         whitening)
=========  ============================  ===========================================

Every level sees the same pool, processes it as its single-level surrogate does (carry the
belief to the new coordinates exactly, then the Kalman update over the whole pool, oldest
first), and so holds exactly the belief that surrogate would hold (tested).  Whitening:
the structured levels need the block-diagonal whitening for an exact, structure-keeping
carry-over (:mod:`more.maps.block`); the linear and the full level carry over exactly under
*any* affine change of coordinates (a linear function stays linear, a quadratic stays
quadratic: :func:`more.features.affine_feature_map`), so they take the full Cholesky
whitening of :class:`~more.estimators.rls.RLS`.  The full level is left out where its ``D`` exceeds
``max_full_features`` (default 400): it costs ``O(n D^2)`` per fit, ``D ~ d^2 / 2`` (18.7 ms
per ask+tell at d = 25, 479 ms at d = 50, ``docs/lab/structured-surrogates.md``), so with
the default it is on the ladder up to d = 26 (``D`` = 378; 406 at d = 27); above, the
default ladder is diagonal, block, whose ``D`` grows linearly in ``d`` (the cap is for the
full level only: a cap of 400 on every level would drop the block level at d = 100, ``D`` =
401).  The linear level is off the default ladder (below).

**The rule: prequential squared error of the filters' innovations** (the prequential
principle, Dawid 1984, "Statistical theory: the prequential approach", JRSS A 147: judge a
forecaster only by its forecasts of data it has not seen).  Before a level assimilates the
new batch (the samples no fit has used yet, ``pool.counts == 0``), its belief ``N(m, P)``,
already carried to the new coordinates and reward normalisation, predicts each new
normalised return ``y_n`` (features ``h_n``) with the mean ``h_n^T m``; the level scores
the batch's squared innovations

    e_k = sum_n (y_n - h_n^T m)^2

(the recursive counterpart of :class:`LSAuto`'s leave-one-out squared
error: every new sample is an out-of-sample test of every level).  The scores accumulate
with exponential forgetting, ``score_k = forgetting * score_{k-1} + e_k`` (default
``forgetting`` 0.9 per batch: an effective memory of about 10 batches, two pools), so that
the ladder can move back down when the search enters a region a simpler model describes
as well.  The level with the smallest score gives the model (ties: the simpler); all
levels assimilate every batch, whichever is chosen.

Two rules were measured and rejected (``docs/lab/rls-auto.md``, tuning instances): the
negative log predictive density ``-log N(y; H m, H P H^T + noise_var I)`` (the filter's
innovation likelihood) chose the diagonal level at every fit on viapoint, never the full
one: the full level's ``h^T P h`` (about 100 in normalised units after 1,000 episodes,
against a squared innovation of about 1.4) is the prior variance ``prior_var = 1`` of its
many unlearned coefficients, not its error, and the log-determinant term buried it; and the
linear level on the ladder: it predicts well far from the optimum and was chosen in about
half the fits, but it gives MORE no curvature (every eigenvalue clipped), the covariance
did not contract and no run reached 1 cm.  ``models`` still takes ``linear``.

**The reward normalisation changes between fits** (:class:`~more.rewards.RewardNormalizer`
is refitted to the pool, new batch included).  The batch is scored in the normalisation of
the fit that is about to use it, and the carried beliefs are mapped into it first
(:meth:`~more.kalman.KalmanState.carry_to`), so prediction and data share one scale.  The
normaliser depends on the new returns, but in the same way for every level: at one fit all
levels are scored in one scale, and their order does not depend on it (a common factor
``1 / scale^2``).  Across fits the scale changes (the pool's spread shrinks as the search
converges); the normalised error is then a relative one, each batch's error measured against
the pool's spread at that time, which keeps a batch far from the optimum from dominating the
accumulated score.  The robust warp's non-linear part is the same for every level too.  The
whitening does not enter the score: it predicts returns, whatever coordinates the samples
are given in.

``choices`` counts the levels whose models were taken (as ``LSAuto.choices``);
``last_scores`` holds each level's accumulated score after the last fit.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable

import numpy as np

from more._validate import in_unit_interval, integer, positive
from more.estimators.ridge import RidgePath
from more.estimators.rls import RLS
from more.features import Quadratic
from more.kalman import filter_options
from more.maps import FeatureMap, Given
from more.maps.block import BlockMap, block_size_for
from more.maps.full import FullMap
from more.pool import SamplePool
from more.preprocessing import Preprocessing, to_original
from more.surrogate import Surrogate
from more.transform_rules import loo_agreement

Rung = BlockMap | FullMap
"""A map of the ladder: a block map (linear, diagonal, block) or the full one."""

LADDER = ("linear", "diagonal", "block", "full")
"""The models of :class:`LSAuto`, simplest first."""


def ladder_models(models: str) -> tuple[str, ...]:
    """The option ``models`` (comma-separated names of :data:`LADDER`) as a tuple in the
    ladder's order; a ``ValueError`` naming ``models`` otherwise."""
    names = [m.strip() for m in str(models).split(",") if m.strip()]
    bad = [m for m in names if m not in LADDER]
    if not names or bad:
        raise ValueError(
            f"models: expected comma-separated names of {', '.join(LADDER)}, got {models!r}"
        )
    return tuple(m for m in LADDER if m in names)

DEFAULT_RIDGES = (1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0)
"""The ridges :class:`LSAuto` chooses from, per sample: ``lam = n t`` (the Gram matrix of
``n`` whitened samples has eigenvalues of order ``n``)."""


class LSAuto(Surrogate):
    """The model and its ridge chosen at every fit by leave-one-out error (module doc).

    ``models``: the ladder, comma-separated names of :data:`LADDER`; a model with more
    features than the pool can hold (``pool_size``, known at the first fit) is left out,
    as it never has the evidence (the full quadratic at d = 50 with the default pool).
    ``ridges``: the per-sample ridges ``t`` (``lam = n t``).  Every candidate is fitted in
    its own whitening (:func:`more.maps.block.block_whitening`: full Cholesky for linear
    and full, the block-diagonal part for block, the diagonal for diagonal); the LOO errors
    compare predictions of the same normalised rewards.  Ties go to the simpler model.
    ``choices`` counts the models chosen; ``last_choice`` is ``(model, t, loo_mse)``.
    With the ``"select"`` reward transform the choice is made under each of
    :data:`~more.transform_rules.SELECT_TRANSFORMS` (one decomposition per map serves both) and
    the transform chosen by the leave-one-out ranking of its best model
    (:func:`~more.transform_rules.select_transform`; ``last_agreement``): the errors of the two
    are in different units, their rankings are not.
    """

    name = "ls-auto"
    selects_transform = True

    def __init__(
        self,
        preprocessing: Preprocessing | None = None,
        *,
        models: str = ",".join(LADDER),
        ridges: float | list[float] = DEFAULT_RIDGES,
        block_size: int | None = None,
    ) -> None:
        super().__init__(preprocessing)
        self.models = ladder_models(models)
        ridges = [ridges] if np.ndim(ridges) == 0 else list(ridges)
        self.ridges = tuple(positive(t, "ridges") for t in ridges)
        if not self.ridges:
            raise ValueError("ridges: expected at least one positive number, got none")
        self.block_size = block_size
        self.choices: Counter[str] = Counter()
        self.last_choice: tuple[str, float, float] | None = None
        self.last_agreement: dict[str, float] = {}

    def ladder(self, dim: int, capacity: int | None = None) -> list[Rung]:
        """The ladder's feature maps at ``dim`` (duplicates dropped: at d <= block the block
        model is the full one), those with more features than ``capacity`` left out."""
        def keep(st: Rung, out: list[Rung]) -> bool:
            return capacity is None or st.n_features <= capacity or not out

        return ladder_maps(self.models, dim, self.block_size, keep)

    def min_samples(self, dim: int) -> int:
        self.ladder(dim)  # validates block_size against d
        return 3

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        n = len(pool)
        pre = self.preprocessing
        methods = pre.rule.candidates(pool)
        best: dict[str, tuple] = {m: (math.inf, None, None) for m in methods}
        for st in self.ladder(pool.dim, pool.max_size):
            path = None
            for method in methods:
                if path is None:  # one whitening and decomposition per map, whatever the rewards
                    Z, y, wh, norm = pre.apply(pool, mean, cov, st.whitening, method)
                    path = RidgePath(st.features(Z), y)
                else:
                    y, norm = pre.normalised(pool, method)
                    path = path.with_rewards(y)
                for t in self.ridges:
                    mse, e = path.loo(n * t)
                    if mse < best[method][0]:  # strict: ties go to the simpler model, smaller ridge
                        best[method] = (mse, (st, t, path, wh, norm), (y, e))
        if any(b[1] is None for b in best.values()):
            raise ValueError(f"ls-auto: no model has a finite leave-one-out error on {n} samples")
        method = methods[0]
        if len(methods) > 1:  # the warp by its best model's LOO ranking
            self.last_agreement = {m: loo_agreement(*best[m][2]) for m in methods}
            method = pre.rule.choose(self.last_agreement)
        best_mse, (st, t, path, wh, norm), _ = best[method]
        self.last_choice = (st.name, t, best_mse)
        self.choices[st.name] += 1
        beta = path.coefficients(n * t)
        return pre.done(to_original(st.to_quadratic(beta), wh, norm), pool)


def ladder_maps(
    models: tuple[str, ...], dim: int, block_size: int | None,
    keep: Callable[[Rung, list[Rung]], bool],
) -> list[Rung]:
    """The feature maps of a ladder of ``models`` (names of ``"linear"``, ``"diagonal"``,
    ``"block"``, ``"full"``) at ``dim``, in that order (the full one with its exact carry-over,
    :class:`~more.maps.full.FullMap`); duplicates dropped (at d <= block
    the block model is the full one), and a structure left out where ``keep(structure,
    those so far)`` is false."""
    blocks = {"linear": 0, "diagonal": 1, "full": dim, "block": block_size_for(block_size, dim)}
    out: list[Rung] = []
    for m in models:
        b = blocks[m]
        if any(s.block == b for s in out):
            continue
        st = FullMap(dim) if b == dim else BlockMap(dim, b)
        if keep(st, out):
            out.append(st)
    return out


DEFAULT_MODELS = "diagonal,block,full"
"""The default ladder: :data:`LADDER` without the linear model (module doc)."""

DEFAULT_FORGETTING = 0.9
"""The factor per batch by which a level's accumulated score forgets (module doc)."""

DEFAULT_MAX_FULL_FEATURES = 400
"""The most coefficients the full level may have: up to d = 26 (module doc)."""


def squared_innovations(H: np.ndarray, y: np.ndarray, m: np.ndarray) -> float:
    """``|y - H m|^2``: the squared innovations of a batch under the belief's mean ``m``
    (module doc)."""
    v = y - H @ m
    return float(v @ v)


class Level(RLS):
    """One level of the ladder: RLS on one map (as its single-level surrogate) that scores
    each new batch from the carried belief before it assimilates the pool (module doc)."""

    def __init__(
        self, preprocessing: Preprocessing, fmap: FeatureMap, *, drift: float,
        noise_var: float, prior_var: float, prior_curvature: float, forgetting: float,
    ) -> None:  # fmt: skip
        super().__init__(preprocessing, Given(fmap), drift=drift, noise_var=noise_var,
                         prior_var=prior_var, prior_curvature=prior_curvature)  # fmt: skip
        self.map, self.name, self.forgetting = fmap, fmap.name, forgetting
        self.score = 0.0
        self.model: Quadratic | None = None

    def reset(self) -> None:
        super().reset()
        self.score = 0.0
        self.model = None

    def assimilate(self, pool: SamplePool, H: np.ndarray, y: np.ndarray) -> None:
        new = pool.counts == 0
        assert self.state.m is not None
        self.score = self.forgetting * self.score + squared_innovations(H[new], y[new],
                                                                        self.state.m)
        super().assimilate(pool, H, y)

    def fit_with(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray,
                 method: str) -> Quadratic:
        self.model = super().fit_with(pool, mean, cov, method)
        return self.model


class RLSAuto(Surrogate):
    """RLS on every level of a ladder (linear, diagonal, block, full), the model of the level
    with the smallest accumulated squared innovations taken at every fit (module doc).

    ``drift``, ``noise_var``, ``prior_var``, ``prior_curvature``: as
    :class:`~more.estimators.rls.RLS`, for every level;
    ``models``: the ladder, comma-separated names of :data:`LADDER`
    (default :data:`DEFAULT_MODELS`);
    ``block_size``: the block level's block (a divisor of ``d``; ``min(block_size, d)``;
    default :func:`~more.maps.block.default_block`);
    ``forgetting``: the scores' factor per batch, in (0, 1]; ``max_full_features``: the full
    level is left out where it has more coefficients (unless it is the only level).
    """

    name = "rls-auto"

    def __init__(
        self,
        preprocessing: Preprocessing | None = None,
        *,
        drift: float = 1e-4,
        noise_var: float = 1.0,
        prior_var: float = 1.0,
        prior_curvature: float = 1.0,
        models: str = DEFAULT_MODELS,
        block_size: int | None = None,
        forgetting: float = DEFAULT_FORGETTING,
        max_full_features: int = DEFAULT_MAX_FULL_FEATURES,
    ) -> None:
        super().__init__(preprocessing)
        self.drift, self.noise_var, self.prior_var, self.prior_curvature = filter_options(
            drift, noise_var, prior_var, prior_curvature)
        self.models = ladder_models(models)
        self.block_size = block_size
        self.forgetting = in_unit_interval(forgetting, "forgetting")
        if self.forgetting == 0.0:
            raise ValueError("forgetting: expected a number in (0, 1], got 0")
        self.max_full_features = integer(max_full_features, "max_full_features")
        self.levels: list[Level] = []
        self.choices: Counter[str] = Counter()
        self.last_choice: str | None = None
        self.last_scores: dict[str, float] = {}

    def ladder(self, dim: int) -> list[Rung]:
        """The ladder's feature maps at ``dim``, simplest first (duplicates dropped: at d <=
        block the block level is the full one; the full one above ``max_full_features`` left
        out unless it is the only one)."""
        def keep(st: Rung, out: list[Rung]) -> bool:
            return not (st.block == dim and out and st.n_features > self.max_full_features)

        return ladder_maps(self.models, dim, self.block_size, keep)

    def min_samples(self, dim: int) -> int:
        self.ladder(dim)  # validates block_size against d
        return 1

    def reset(self) -> None:
        """Forget every level's belief and score; the next fit starts from the priors."""
        for level in self.levels:
            level.reset()

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        if not self.levels:
            self.levels = [Level(self.preprocessing, st, drift=self.drift,
                                 noise_var=self.noise_var, prior_var=self.prior_var,
                                 prior_curvature=self.prior_curvature,
                                 forgetting=self.forgetting)
                           for st in self.ladder(pool.dim)]  # fmt: skip
        # one transform for every level, judged once (the rule is the ladder's, handed to
        # each level's fit); the richest level's model judges the next batch
        (method,) = self.preprocessing.rule.candidates(pool)
        best: Level | None = None
        for level in self.levels:
            level.fit_with(pool, mean, cov, method)
            if best is None or level.score < best.score:  # strict: ties go to the simpler
                best = level
        assert best is not None and best.model is not None
        self.preprocessing.done(self.levels[-1].model, pool)
        self.last_scores = {level.name: level.score for level in self.levels}
        self.last_choice = best.name
        self.choices[best.name] += 1
        return best.model
