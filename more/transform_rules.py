"""The choice of a fit's reward transform (:mod:`more.rewards`), one object per rule:
:class:`FixedRule` (a transform named by the option ``reward_transform``),
:class:`AutoRule` (``"auto"``) and :class:`SelectRule` (``"select"``); :func:`make_rule`
builds one from the option. The rule is owned by the surrogate's
:class:`~more.preprocessing.Preprocessing` and holds its own state for a run (a restart
keeps it: the landscape is the same).

A surrogate's fit asks :meth:`TransformRule.candidates` for the transforms to fit under
(one, or :data:`SELECT_TRANSFORMS` for ``"select"``), tells :meth:`TransformRule.choose`
the leave-one-out agreement of each candidate's fit where there are several, and hands
:meth:`TransformRule.observe` the model it returns (with which ``"auto"`` judges the next
batch). :class:`~more.estimators.auto.RLSAuto` asks once per fit and gives its levels the
transform explicitly.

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
reaches the bar in the late phase, near the optimum (``docs/lab/warp-rule.md``, section
'The selected transform for the pool-fitted variants').
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np
from scipy.stats import spearmanr

from more.features import Quadratic
from more.rewards import REWARD_TRANSFORMS

if TYPE_CHECKING:  # annotations only
    from more.pool import SamplePool

AUTO_SWITCH = 0.7
"""The ``"auto"`` rule leaves the rank scores once the models rank the new batches this well
(running Spearman correlation, :class:`AutoRule`)."""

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



class TransformRule(Protocol):
    """What a surrogate's fit asks of its rule (module doc).

    Attributes:
        name: the option's value (``"auto"``, ``"select"`` or a transform's name).
        refits: whether a fit tries several transforms (only a surrogate that fits the pool
            afresh can: :attr:`more.surrogate.Surrogate.selects_transform`).
        current: the transform in use (the last chosen).
    """

    name: str
    refits: bool
    current: str

    def candidates(self, pool: SamplePool) -> tuple[str, ...]: ...

    def choose(self, agreement: dict[str, float]) -> str: ...

    def observe(self, model: Quadratic, pool: SamplePool) -> None: ...


class FixedRule:
    """One transform at every fit."""

    refits = False

    def __init__(self, transform: str) -> None:
        self.name = self.current = transform

    def candidates(self, pool: SamplePool) -> tuple[str, ...]:
        return (self.current,)

    def choose(self, agreement: dict[str, float]) -> str:
        return self.current

    def observe(self, model: Quadratic, pool: SamplePool) -> None:
        pass


class SelectRule:
    """``"select"``: both :data:`SELECT_TRANSFORMS` at every fit, the one of
    :func:`select_transform` kept (module doc)."""

    name, refits = "select", True

    def __init__(self) -> None:
        self.current = SELECT_TRANSFORMS[0]

    def candidates(self, pool: SamplePool) -> tuple[str, ...]:
        return SELECT_TRANSFORMS

    def choose(self, agreement: dict[str, float]) -> str:
        self.current = select_transform(agreement)
        return self.current

    def observe(self, model: Quadratic, pool: SamplePool) -> None:
        pass


class AutoRule:
    """The ``"auto"`` rule (the recursive surrogates' default): the rank scores while the
    surrogate's models predict poorly.

    The rank scores steer like selection where the returns span decades and a
    quadratic model of them is poor, as in the reaching tasks; where the model
    predicts, the returns are what a quadratic fits and the ranks only bend them.  The
    rule was chosen with the log warp in the first phase (issue 31; on the sphere the
    log warp alone cost 2-16 times the evaluations, ``docs/lab/warp-rule.md``) and
    kept, thresholds unchanged, when the rank scores replaced it (section
    'The rank scores in the first phase' there).
    The first fit takes the rank scores; before each later fit the last model predicts
    the pool's unused (newest) samples, and once the Spearman correlation of prediction and
    return, in a running mean of weight :data:`AUTO_MEMORY` per batch, reaches
    :data:`AUTO_SWITCH`, ``"robust"`` for the rest of the run: the warp changes once
    at most, because a recursive surrogate's carried belief is in the warp's scale
    (starting robust and switching to the log warp cost hole 2.7 times the episodes to
    10 cm).
    """

    name, refits = "auto", False

    def __init__(self) -> None:
        self.current = "rank"
        self.agreement: float | None = None  # the running rank correlation
        self._model: Quadratic | None = None  # the last fit's model, to judge the next batch
        self._model_batch: int | None = None  # ... the newest batch of the pool it was fitted on
        self._judged: int | None = None  # the batch judged last
        self._settled = False  # robust for good

    def candidates(self, pool: SamplePool) -> tuple[str, ...]:
        """The transform of this fit: the newest batch judged first (once, and never by a
        model fitted on it)."""
        new = pool.counts == 0
        batch = pool.newest_batch
        if (not self._settled and self._model is not None and new.sum() >= 3
                and batch not in (self._judged, self._model_batch)):
            self._judged = batch
            rho = float(spearmanr(self._model(pool.X[new]), pool.y[new]).statistic)
            rho = rho if np.isfinite(rho) else 0.0  # constant predictions or returns
            self.agreement = rho if self.agreement is None else (
                (1.0 - AUTO_MEMORY) * self.agreement + AUTO_MEMORY * rho)
            self._settled = self.agreement >= AUTO_SWITCH
            self.current = "robust" if self._settled else "rank"
        return (self.current,)

    def choose(self, agreement: dict[str, float]) -> str:
        return self.current

    def observe(self, model: Quadratic, pool: SamplePool) -> None:
        self._model, self._model_batch = model, pool.newest_batch


def make_rule(reward_transform: str) -> TransformRule:
    """The rule of the option ``reward_transform``: ``"auto"``, ``"select"`` or a transform
    of :data:`~more.rewards.REWARD_TRANSFORMS` (ValueError naming them otherwise)."""
    if reward_transform == "auto":
        return AutoRule()
    if reward_transform == "select":
        return SelectRule()
    if reward_transform not in REWARD_TRANSFORMS:
        raise ValueError(f"reward_transform: expected one of {', '.join(REWARD_TRANSFORMS)}, "
                         f"auto, select, got {reward_transform!r}")
    return FixedRule(reward_transform)
