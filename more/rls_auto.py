"""The recursive ladder (``more-rls-auto``): the model's complexity chosen by the filters'
innovations (issue 22).

One recursive filter per level of the ladder, simplest first:

=========  ============================  ===========================================
level      features ``D`` (d = 25)       filter, whitening
=========  ============================  ===========================================
linear     ``1 + d`` (26)                :class:`~more.rls_structured.StructuredKalmanState`,
                                         full Cholesky whitening
diagonal   ``1 + 2 d`` (51)              as :class:`~more.rls_structured.RLSDiagonal`
                                         (whitening by the covariance's diagonal)
block      ``1 + d + (d/b) b(b+1)/2``    as :class:`~more.rls_structured.RLSBlock`
           (101)                         (block-diagonal whitening)
full       ``1 + d + d(d+1)/2`` (351)    as :class:`more.rls.RLS` (dense
                                         :class:`~more.kalman.KalmanState`, full Cholesky
                                         whitening)
=========  ============================  ===========================================

Every level sees the same pool, processes it as its single-level surrogate does (carry the
belief to the new coordinates exactly, then the Kalman update over the whole pool, oldest
first), and so holds exactly the belief that surrogate would hold (tested).  Whitening:
the structured levels need the block-diagonal whitening for an exact, structure-keeping
carry-over (:mod:`more.structured`); the linear and the full level carry over exactly under
*any* affine change of coordinates (a linear function stays linear, a quadratic stays
quadratic: :func:`more.features.affine_feature_map`), so they take the full Cholesky
whitening of :class:`more.rls.RLS`.  The full level is left out where its ``D`` exceeds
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

(the recursive counterpart of :class:`~more.ls_structured.LSAuto`'s leave-one-out squared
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

**The reward normalisation changes between fits** (:class:`~more.preprocessing.RewardNormalizer`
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

from collections import Counter

import numpy as np

from more._validate import in_unit_interval, integer, non_negative, positive
from more.features import Quadratic
from more.kalman import KalmanState
from more.ls_structured import ladder_models
from more.pool import SamplePool
from more.preprocessing import Preprocessing
from more.rls_structured import StructuredKalmanState
from more.structured import BlockStructure, ladder_structures, structured_apply
from more.surrogate import Surrogate

DEFAULT_MODELS = "diagonal,block,full"
"""The default ladder: :data:`more.ls_structured.LADDER` without the linear model (module doc)."""

DEFAULT_FORGETTING = 0.9
"""The factor per batch by which a level's accumulated score forgets (module doc)."""

DEFAULT_MAX_FULL_FEATURES = 400
"""The most coefficients the full level may have: up to d = 26 (module doc)."""


def squared_innovations(H: np.ndarray, y: np.ndarray, m: np.ndarray) -> float:
    """``|y - H m|^2``: the squared innovations of a batch under the belief's mean ``m``
    (module doc)."""
    v = y - H @ m
    return float(v @ v)


class Level:
    """One level of the ladder: its feature map, its Kalman belief and its score."""

    def __init__(self, structure: BlockStructure) -> None:
        self.structure = structure
        self.full = structure.block == structure.dim
        # the full level is RLS's dense state (its carry-over: affine_feature_map); the others
        # carry the structure (exact under their block-diagonal whitening)
        self.state: KalmanState = KalmanState() if self.full else StructuredKalmanState()
        self.score = 0.0
        self.model: Quadratic | None = None

    @property
    def name(self) -> str:
        return self.structure.name

    def clear(self) -> None:
        self.state.clear()
        self.score = 0.0
        self.model = None

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray, pre: Preprocessing,
            *, drift: float, noise_var: float, prior_var: float,
            forgetting: float) -> None:  # fmt: skip
        """Score the new batch from the carried belief, then assimilate the pool."""
        st, state = self.structure, self.state
        Z, y, wh, norm = structured_apply(pre, pool, mean, cov, st.block)
        if state.empty:
            if isinstance(state, StructuredKalmanState):
                state.start_structured(st, prior_var)
            else:
                state.start(st.dim, prior_var)
        else:
            state.carry_to(wh, norm)
        H = st.features(Z)
        new = pool.counts == 0
        assert state.m is not None and state.P is not None
        self.score = forgetting * self.score + squared_innovations(H[new], y[new], state.m)
        state.update(H, y, drift, noise_var)
        self.model = state.settle(wh, norm, pre)


class RLSAuto(Surrogate):
    """RLS on every level of a ladder (linear, diagonal, block, full), the model of the level
    with the smallest accumulated squared innovations taken at every fit (module doc).

    ``drift``, ``noise_var``, ``prior_var``: as :class:`more.rls.RLS`, for every level;
    ``models``: the ladder, comma-separated names of :data:`more.ls_structured.LADDER`
    (default :data:`DEFAULT_MODELS`);
    ``block_size``: the block level's block (a divisor of ``d``; ``min(block_size, d)``;
    default :func:`~more.structured.default_block`);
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
        models: str = DEFAULT_MODELS,
        block_size: int | None = None,
        forgetting: float = DEFAULT_FORGETTING,
        max_full_features: int = DEFAULT_MAX_FULL_FEATURES,
    ) -> None:
        super().__init__(preprocessing)
        self.drift = non_negative(drift, "drift")
        self.noise_var = positive(noise_var, "noise_var")
        self.prior_var = positive(prior_var, "prior_var")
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

    def structures(self, dim: int) -> list[BlockStructure]:
        """The ladder's feature maps at ``dim``, simplest first (duplicates dropped: at d <=
        block the block level is the full one; the full one above ``max_full_features`` left
        out unless it is the only one)."""
        def keep(st: BlockStructure, out: list[BlockStructure]) -> bool:
            return not (st.block == dim and out and st.n_features > self.max_full_features)

        return ladder_structures(self.models, dim, self.block_size, keep)

    def min_samples(self, dim: int) -> int:
        self.structures(dim)  # validates block_size against d
        return 1

    def reset(self) -> None:
        """Forget every level's belief and score; the next fit starts from the priors."""
        for level in self.levels:
            level.clear()

    def fit(self, pool: SamplePool, mean: np.ndarray, cov: np.ndarray) -> Quadratic:
        if not self.levels:
            self.levels = [Level(st) for st in self.structures(pool.dim)]
        best: Level | None = None
        for level in self.levels:
            level.fit(pool, mean, cov, self.preprocessing, drift=self.drift,
                      noise_var=self.noise_var, prior_var=self.prior_var,
                      forgetting=self.forgetting)  # fmt: skip
            if best is None or level.score < best.score:  # strict: ties go to the simpler
                best = level
        assert best is not None and best.model is not None
        self.last_scores = {level.name: level.score for level in self.levels}
        self.last_choice = best.name
        self.choices[best.name] += 1
        return best.model
