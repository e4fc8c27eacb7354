"""The built-in optimisers as rows of data (:data:`OPTIMIZERS`) and their departures.

A baseline row is ``restartable(name, description, class, cost=...)`` (the class in the
one restart wrapper) or ``plain(name, description, class, requires=...)``; a MORE row is
``more_variant(name, description, estimator, maps, departures, split=...)``: MORE =
estimator x feature map x update: the estimator (:mod:`more.estimators`), the map rule
(:mod:`more.maps`; None where the estimator chooses among maps itself or projects, as the
auto ladders and BLR), the update rule (MORE's joint update, or CAS-MORE's split one) and
the function of the dimension that gives the row's departures from its parts' signature
defaults, whose docstring says why.  A departure that depends on what the surrogate needs
asks the surrogate (:func:`pool_of`), so that a change of the surrogate carries over.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from more.baselines.bobyqa import BOBYQA
from more.baselines.cma import CMAES
from more.baselines.lq_cmaes import LQCMAES
from more.baselines.nes import SNES, XNES
from more.baselines.ngopt import NGOpt
from more.baselines.pibb import PIBB
from more.baselines.power import PoWER
from more.baselines.random_search import RandomSearch
from more.baselines.reps import REPS
from more.baselines.turbo import TuRBO
from more.core import MORE
from more.estimators.auto import LSAuto, RLSAuto
from more.estimators.blr import BLR, default_projection_dim
from more.estimators.kf import KF
from more.estimators.ls import LS
from more.estimators.rls import RLS
from more.maps import MapRule
from more.maps.block import Block, Growing
from more.maps.by_dim import FULL_MAX_DIM, FullOrLowRank
from more.maps.full import Full
from more.maps.lowrank import RECURSIVE_RANK, LowRank
from more.preprocessing import Preprocessing
from more.registry.options import Optimizer, OptimizerSpec, _composed, _Part, plain, restartable
from more.restarts import Restarts
from more.sampling import default_samples
from more.updates.joint import JointUpdate
from more.updates.schedules import PathSchedule, default_gamma
from more.updates.split import SplitUpdate


def more_variant(
    name: str, description: str, surrogate: type, maps: type[MapRule] | None = None,
    defaults: Callable[[int], dict[str, Any]] | None = None, *, split: bool = False,
) -> OptimizerSpec:
    """MORE with a ``surrogate`` (an estimator) on the feature maps of ``maps`` (a map rule,
    or None: the estimator's own), the path schedule and IPOP restarts (module doc).

    ``split``: CAS-MORE's split update (:class:`~more.updates.split.SplitUpdate`, its
    options) instead of MORE's joint one (:class:`~more.updates.joint.JointUpdate` with a
    :class:`~more.updates.schedules.PathSchedule`, the schedule's options).

    The surrogate gets a :class:`~more.preprocessing.Preprocessing` first; where it takes
    a ``seed`` (BLR's projections) it gets its own generator, derived from the one seed.
    ``defaults``: this variant's departures from the signatures, plus the restart growth of
    every MORE variant (:data:`MORE_RESTART_GROWTH`).
    """
    core = _Part(MORE, ("surrogate", "update"))
    schedule, pre = _Part(SplitUpdate if split else PathSchedule), _Part(Preprocessing)
    model = _Part(surrogate, ("preprocessing", "maps"))
    rule = None if maps is None else _Part(maps)
    restarts = _Part(Restarts, ("search",))
    own_seed = "seed" in inspect.signature(surrogate).parameters

    def build(dim: int, mean: Any, sigma: float, seed: Any, **opts: Any) -> Optimizer:
        sur = model.take(opts)
        if own_seed:  # the projections get their own stream, derived from the one seed
            child = None if seed is None else np.random.SeedSequence(seed).spawn(1)[0]
            sur["seed"] = None if child is None else np.random.default_rng(child)
        on = () if rule is None else (rule.factory(**rule.take(opts)),)  # the map rule
        update = (SplitUpdate(**schedule.take(opts)) if split
                  else JointUpdate(PathSchedule(**schedule.take(opts))))
        search = MORE(
            dim, mean, sigma, seed, surrogate=surrogate(Preprocessing(**pre.take(opts)), *on,
                                                        **sur),
            update=update, **core.take(opts),
        )  # fmt: skip
        return Restarts(search, **restarts.take(opts))

    def variant_defaults(d: int) -> dict[str, Any]:
        return {"restart_growth": MORE_RESTART_GROWTH, **(defaults(d) if defaults else {})}

    parts = (core, schedule, pre, model, *(() if rule is None else (rule,)), restarts)
    return _composed(name, description, parts, build, variant_defaults, cost=MORE_COST)


# -- the built-ins and their departures from the signatures -------------------------------
MORE_COST = 3.0
"""A MORE variant's time per episode relative to CMA-ES's (surrogate fit and dual), for
scheduling; ``ngopt``'s meta-models cost about 20 (:attr:`OptimizerSpec.cost`)."""

MORE_RESTART_GROWTH = 1.5
"""Batch growth of every MORE variant's IPOP restart.  IPOP (Auger and Hansen 2005)
doubles the population (``Restarts``' default, kept by ``cmaes``); with 1.5 the restarted
Rosenbrock runs on tuning seeds cost less and none went back to the local minimum, with 1
one did (``docs/lab/more-tuning.md``)."""

RECURSIVE_EPSILON = 0.3
"""KL bound of the five recursive rows (``more-rls``, ``-opt``, ``-lowrank``, ``-auto`` and
``more-kf``; MORE's default is 0.5) at d <= 26: at 0.5 via-point runs stalled; 0.3 is the
smallest bound tried that kept Rosenbrock within 3 % (``docs/lab/more-tuning.md``; tuned at
d = 8 and 25 with the thesis's prior).  Above d = 26, :data:`LARGE_DIM_EPSILON`."""

LARGE_DIM_EPSILON = 1.2
"""KL bound of the five recursive rows above d = 26 (:func:`recursive_epsilon`; 2.4 was
slower on viapoint-10x5 and lost a viapoint-20x5 run, ``docs/lab/step-control.md``)."""


RECURSIVE_TUNED_MAX_DIM = 26
"""The largest d at which the recursive variants' batch and pace are the ones tuned at
d = 8 and 25 (:func:`recursive_samples`: there half the dimension is at most CMA-ES's
batch; :func:`recursive_gamma`); above, both depart, tuned at d = 50 and 100."""


def recursive_samples(d: int) -> int:
    """``min(max(4, ceil(d / 2)), 4 + floor(3 ln d))``: half the dimension, at least 4 and at
    most CMA-ES's batch (:func:`~more.sampling.default_samples`).

    The recursive surrogates keep what earlier samples taught them, so they need fewer new
    samples per update than a pool-refitted model: at d <= 26 the batch is ``max(4,
    ceil(d / 2))``, tuned at d = 8 and 25 (``docs/lab/more-tuning.md``: 7 or 5 instead of
    13 were slower on viapoint; CMA-ES's 10 instead of 4 lost the lead on Rosenbrock-8).
    Above, half the dimension outgrows CMA-ES's batch (25 against 15 at d = 50, 50 against
    17 at d = 100), and there it was too large: on viapoint-20x5 tuning instances 6-7
    (seed 0) more-rls-opt with 50 samples missed 1 cm in 50,000 episodes in both runs,
    with 25, 17, 13 or 10 it reached it in both (``docs/lab/step-control.md``, section 'The
    recursive variants' batch above d = 26').  The cap is CMA-ES's rule rather than a
    constant: the batch still grows with ``ln d``, as a search distribution's does.
    ``more-kf`` keeps half the dimension (:func:`pool_free_samples`)."""
    return min(pool_free_samples(d), default_samples(d))


def pool_free_samples(d: int) -> int:
    """``max(4, ceil(d / 2))`` at every d: the batch of ``more-kf``, which holds no pool (each
    update sees the current batch alone), so that the cap of :func:`recursive_samples`
    would cut the data of every update as well.  At d = 50 (tuning instances 6-8, seed 0)
    CMA-ES's 15 samples took 6,980 episodes to 1 cm on viapoint-10x5 against 5,801 with 25,
    and 1,710 against 1,369 on hole-10x5 (``docs/lab/step-control.md``, section 'The
    recursive variants' batch above d = 26')."""
    return max(4, math.ceil(d / 2))


OPTIMUM_EPSILON = 2.0
"""The KL ball of ``more-rls-opt``'s model optimum (the candidate after the mean, within
``sqrt(2 * 2) = 2`` standard deviations): on viapoint-10x5 tuning instances 6-8 (seed 0),
more-rls reached 1 cm in 5,101 episodes, with the optimum in a ball of 2 in 3,585 and of 8
in 3,759; at d = 25 (instances 6-10) viapoint 2,041 -> 1,471 and hole 456 -> 375, and on
Rosenbrock-8 (seeds 0-4) 1,275 -> 1,364 episodes to 1e-8.  The same ball for
``more-ls-lowrank-opt``: viapoint-20x5 (d = 100, instances 6-7) 27,053 -> 20,119 episodes
to 1 cm, at d = 25 viapoint 2,642 -> 2,369 and hole 383 -> 353, Rosenbrock-8 2,861 -> 2,851
(``docs/lab/step-control.md``, section 'The model's optimum as a candidate')."""


RECURSIVE_PACE = 0.03
"""The entropy pace ``k`` of ``gamma = 1 - k / d`` of the recursive rows above d = 26: twice
MORE's 0.015 (:func:`recursive_gamma`)."""

FULL_QUADRATIC_PACE = 0.09
"""The pace of more-rls and more-rls-opt at ``26 < d <= 50``, where they fit the full
quadratic on a pool: six times MORE's (:func:`recursive_gamma`)."""


def recursive_gamma(d: int, full_quadratic_on_pool: bool = False) -> float:
    """The entropy pace of the recursive variants (more-rls, -opt, -lowrank, -auto and
    more-kf): MORE's ``1 - 0.015 / d`` (:func:`~more.updates.schedules.default_gamma`) up
    to d = 26; above, twice as fast, ``1 - 0.03 / d`` (:data:`RECURSIVE_PACE`), and six
    times, ``1 - 0.09 / d`` (:data:`FULL_QUADRATIC_PACE`), for a row that fits the full
    quadratic on a pool (``full_quadratic_on_pool``: more-rls and more-rls-opt, whose map
    is the full quadratic up to d = 50, :data:`~more.maps.by_dim.FULL_MAX_DIM`).

    The relative entropy bound lets an update remove the fraction ``1 - gamma`` of the
    entropy above the floor; on the recursive runs at d = 50 and 100 it bound at every
    update (the dual's ``omega > 0`` throughout a viapoint-10x5 run), so the pace, not the
    KL bound, set how fast the search distribution could contract.  more-rls-opt, aRT in
    episodes to 1 cm, tuning instances (seed 0), at ``k`` times the pace ``0.015 / d``
    (the thesis's prior, KL bound 0.3):
    viapoint-10x5 (6-8) 2,586 / 2,476 / 1,961 at k = 1 / 2 / 4, and 1.31 m in 20,000
    episodes at k = 8 (instance 6); hole-10x5 (6-8) 770 / 678 / 685; viapoint-20x5 (6-9)
    11,575 / 6,167 at k = 1 / 2, while k = 4 was faster on three of the four instances
    (3,435-4,541) and 2 cm away after 50,000 episodes on the fourth (7); hole-20x5 (6-7)
    924 / 747 / 860.  At k = 2 the other recursive names on viapoint-10x5 / hole-10x5
    (6-8): more-rls 3,866 -> 2,710 / 469 -> 578, more-rls-lowrank 6,137 -> 5,343 / 697 ->
    728, more-rls-auto 0/3 -> 5,811 / 773 -> 635, more-kf 5,801 -> 3,853 / 1,369 -> 1,424
    (``docs/lab/step-control.md``, section
    'The recursive variants' entropy pace above d = 26').  k = 2 is the fastest pace that
    lost no run at either dimension.  With the flat prior and the KL bound 1.2 at d = 50
    (:func:`recursive_prior_curvature`, :func:`recursive_epsilon`), k = 4 took a quarter
    fewer episodes on viapoint-10x5 for the full quadratic on a pool and as many or fewer
    on hole-10x5, seven runs on tuning instances 6-10
    (6-8 seed 0, 9-10 seeds 0-1), all solved: viapoint-10x5 more-rls-opt 1,739 -> 1,313,
    more-rls 1,814 -> 1,351; hole-10x5 357 -> 362, 401 -> 344; more-rls-lowrank and more-kf
    missed 1 cm on viapoint-10x5 instance 7 at k = 4 (``docs/lab/step-control.md``,
    'The recursive models' KL bound above d = 26'), so they keep k = 2.  For more-rls and
    -opt k = 6 then took a sixth fewer episodes again on viapoint-10x5 and as many on
    hole-10x5, ten runs on tuning instances 6-10 (seeds 0-1), all solved: viapoint-10x5
    more-rls-opt 1,352 -> 1,116, more-rls 1,336 -> 1,120; hole-10x5 326 -> 314, 315 ->
    316; k = 8 was faster still on four of the five viapoint-10x5 instances (seed 0) and
    19.7 cm away after 20,000 episodes on the fifth (10), so k = 6 is the fastest pace
    measured that lost no run.
    At d <= 26 the pace is the one tuned at d = 8 and 25, where a faster one lost
    Rosenbrock-8 (``docs/lab/more-tuning.md``, 'The entropy schedule'), bit for bit."""
    if d <= RECURSIVE_TUNED_MAX_DIM:
        return default_gamma(d)
    full = full_quadratic_on_pool and d <= FULL_MAX_DIM
    return 1.0 - (FULL_QUADRATIC_PACE if full else RECURSIVE_PACE) / d


FLAT_PRIOR_MAX_DIM = 50
"""The largest d at which the recursive models start from the flat prior
(:func:`recursive_prior_curvature`): d = 8, 25 and 50 were measured better with it, d = 100
not."""


def recursive_prior_curvature(d: int) -> float:
    """The curvature ``kappa`` of the recursive models' prior mean, ``R0 = -kappa I`` in the
    whitened coordinates (:class:`~more.estimators.rls.RLS`, ``prior_curvature``): the flat
    prior 0 up to d = 50 (:data:`FLAT_PRIOR_MAX_DIM`), the thesis's 1 (chapter 4: ``R = I``
    in its minimisation convention) above.

    The thesis gives the prior mean without a scale.  The fit is to normalised rewards (unit
    spread over a batch), and in whitened coordinates the prior model ``-z^T z`` varies over
    the search distribution by ``sqrt(2 d)`` of those units (10 at d = 50): before the data
    outweigh it, the prior tells the update to contract, and a trace of more-rls-opt on
    viapoint-10x5 (d = 50, instance 6) showed the first updates spend 0.28 of their KL bound
    0.3 on the covariance and 0.02 on the mean.  With the flat prior (the zero mean a ridge
    fit has) more-rls-opt took, aRT in episodes to 1 cm on the tuning instances 6-8 (seed
    0), 1,946 instead of 2,476 on viapoint-10x5 and 529 instead of 678 on hole-10x5;
    more-rls 2,196 / 484 instead of 2,710 / 578, more-rls-lowrank 4,491 / 593 instead of
    5,343 / 728, more-kf 3,852 / 1,153 instead of 3,853 / 1,424.  At d = 25 (instances
    6-10, seed 0) it was faster in 11 of 12 (name, board) pairs: more-rls-opt 1,471 -> 1,231
    on viapoint, 375 -> 266 on hole, 1,623 -> 1,566 on viapoint-noisy; more-rls 2,041 ->
    2,126 / 456 -> 307 / 2,194 -> 2,144; and it stalled on neither Rosenbrock-8 nor -15
    (60 seeds each, every run of the four names to 1e-8, mean episodes within 5 % of the
    thesis's prior) (``docs/lab/step-control.md``, section 'The recursive models' flat
    prior').  more-rls-auto keeps the thesis's prior (with the flat one it took 9,231
    instead of 5,811 on viapoint-10x5, and 622 instead of 635 on hole-10x5).  At d = 100
    (the low-rank model) it cost more-rls-opt on every viapoint-20x5 and hole-20x5 tuning
    instance (same section); with the KL bound 1.2 there (:func:`recursive_epsilon`) the
    flat prior took more-rls 11,596 instead of 6,788 episodes on viapoint-20x5 (tuning
    instances 6-9) and 881 instead of 605 on hole-20x5, more-rls-opt 7,830 instead of 8,107
    and 642 instead of 722: 1 there."""
    return 0.0 if d <= FLAT_PRIOR_MAX_DIM else 1.0


def recursive_epsilon(d: int) -> float:
    """The KL bound of the recursive rows at ``d``: :data:`RECURSIVE_EPSILON` = 0.3 up to
    d = 26, where it was tuned, :data:`LARGE_DIM_EPSILON` = 1.2 above.

    At d = 50 from the flat prior the first updates spend the bound on the mean
    (:func:`recursive_prior_curvature`), and a bound larger than the 0.3 tuned at d = 8 and
    25 moved it faster.  aRT in episodes to 1 cm at epsilon 0.3 / 0.6 / 1.2 on the tuning
    instances 6-8 (seed 0), pace and prior the defaults of then (pace ``1 - 0.03 / d``):
    more-rls-opt 1,946 / 1,846 / 1,791 on viapoint-10x5 and 529 / 489 / 335 on hole-10x5; at
    0.3 / 1.2 more-rls 2,196 / 1,881 and 484 / 339, more-rls-lowrank 4,491 / 3,645 and 593 /
    463, more-kf 3,852 / 3,689 and 1,153 / 704, every run solved; more-rls-auto (the thesis's
    prior) 5,811 / 6,269 and 635 / 580.  At d = 100 (the low-rank model, the thesis's prior;
    tuning instances 6-9, seed 0) 0.3 / 1.2: more-rls 11,508 / 6,788 on viapoint-20x5 and
    1,200 / 605 on hole-20x5, more-rls-opt 12,686 / 8,107 and 821 / 722, more-rls-auto
    12,874 / 7,700 and 1,108 / 1,005 (``docs/lab/step-control.md``, section
    'The recursive models' KL bound above d = 26').  One bound for the five rows: only
    more-rls-auto at d = 50 was not faster with it, 8 % slower on one board and 9 % faster
    on the other."""
    return RECURSIVE_EPSILON if d <= RECURSIVE_TUNED_MAX_DIM else LARGE_DIM_EPSILON


def _recursive_step(d: int, *, prior_curvature: float | None = None,
                    full_quadratic_on_pool: bool = False) -> dict[str, Any]:
    """What every recursive row departs by: the KL bound (:func:`recursive_epsilon`), the
    recursive pace (:func:`recursive_gamma`, the full model's for a row that fits the full
    quadratic on a pool) and the prior's curvature (default
    :func:`recursive_prior_curvature`)."""
    kappa = recursive_prior_curvature(d) if prior_curvature is None else prior_curvature
    return {"epsilon": recursive_epsilon(d),
            "gamma": recursive_gamma(d, full_quadratic_on_pool),
            "prior_curvature": kappa}


def _rls_pool(d: int) -> dict[str, int]:
    """The recursive rows' batch (:func:`recursive_samples`) and a pool of five batches."""
    n = recursive_samples(d)
    return {"samples": n, "pool_size": 5 * n}


def _rls(d: int) -> dict[str, Any]:
    """more-rls: a small batch, a pool of five batches, the recursive KL bound and prior, and
    the full model's pace (:func:`_recursive_step`); its model is the full quadratic up to
    d = 50 and more-rls-lowrank's above (:class:`~more.maps.by_dim.FullOrLowRank`)."""
    return {**_rls_pool(d), **_recursive_step(d, full_quadratic_on_pool=True)}


def _rls_auto(d: int) -> dict[str, Any]:
    """more-rls-auto: more-rls's batch, pool and KL bound, the recursive pace, and at every d
    the thesis's prior curvature 1 (:func:`recursive_prior_curvature` says why)."""
    return {**_rls_pool(d), **_recursive_step(d, prior_curvature=1.0)}


def pool_of(surrogate: Any, d: int, maps: type[MapRule] | None = None) -> int:
    """``ceil(1.5 D)``: a pool of 1.5 times the coefficients ``D`` the surrogate needs at
    least (its :meth:`~more.surrogate.Surrogate.min_samples` at ``d`` on ``maps``, with
    their defaults; another ``block_size`` or ``rank`` may need a ``pool_size``).  A block
    size the dimension refuses gives the full quadratic's pool; the surrogate then refuses
    the dimension itself, with its own message, when the optimiser is built."""
    try:
        need = (surrogate() if maps is None else surrogate(None, maps())).min_samples(d)
    except ValueError:
        need = LS().min_samples(d)
    return math.ceil(1.5 * need)


SELECTED_TRANSFORM = {"reward_transform": "select"}
"""The reward transform of the variants fitted afresh on the pool by least squares (more-ls,
-block, -lowrank, -auto): rank scores or robust, chosen at every fit by leave-one-out
(:func:`more.transform_rules.select_transform`).  On the tuning set it reached 1e-8 on the
sphere and the ellipsoid in the robust transform's evaluations (``"auto"``: up to 2.3
times), and 1 cm on viapoint sooner than ``"auto"`` (``docs/lab/warp-rule.md``,
section 'The selected transform for the pool-fitted variants').
The recursive surrogates, which cannot refit the pool under another warp, keep ``"auto"``."""


def _ls(d: int) -> dict[str, Any]:
    """more-ls: a pool of 1.5 times the features ``D`` the fit needs at least, and the
    selected transform (:data:`SELECTED_TRANSFORM`)."""
    return {"pool_size": pool_of(LS, d), **SELECTED_TRANSFORM}


def _blr_published(d: int) -> dict[str, Any]:
    """more-blr-published: the published surrogate, ``p = ceil(d / 3)`` dimensions in 30
    random projections, weighted by their evidence (Abdolmaleki et al. 2015, sec. 3.3), on
    a pool of at least ten batches (``docs/lab/more-tuning.md``); on Rosenbrock it did not
    reach ``f < 1e-8`` within the budgets.  (``more-blr``, one projection to ``p = d``, the
    class defaults, left the registry: ``docs/lab/removed-variants.md``.)"""
    return {"pool_size": max(pool_of(LS, d), 10 * default_samples(d)),
            "projection_dim": default_projection_dim(d), "n_projections": 30}


def _kf(d: int) -> dict[str, Any]:
    """more-kf: more-rls's KL bound and prior, the recursive pace (:func:`_recursive_step`;
    it holds no pool, so not the full model's) and half the
    dimension as its batch (:func:`pool_free_samples`, more-rls's at d <= 26), no pool (it
    holds only the current batch, which supplies the reward normalisation; every sample
    enters the filter once)."""
    n = pool_free_samples(d)
    return {"samples": n, "pool_size": n, **_recursive_step(d)}


def _map_pool(maps: type[MapRule]) -> Callable[[int], dict[str, Any]]:
    """more-ls-block, -lowrank: like more-ls, a pool of 1.5 times the features ``D``
    of the map (:func:`pool_of`) and the selected transform."""
    return lambda d: {"pool_size": pool_of(LS, d, maps), **SELECTED_TRANSFORM}


def _rls_opt(d: int) -> dict[str, Any]:
    """more-rls-opt: more-rls, and its model's optimum within :data:`OPTIMUM_EPSILON` as
    the second candidate of every batch (:class:`more.core.MORE`, ``optimum_epsilon``)."""
    return {**_rls(d), "optimum_epsilon": OPTIMUM_EPSILON}


def _ls_lowrank_opt(d: int) -> dict[str, Any]:
    """more-ls-lowrank-opt: more-ls-lowrank's pool and transform, and its model's optimum
    within :data:`OPTIMUM_EPSILON` as the second candidate of every batch."""
    return {**_map_pool(LowRank)(d), "optimum_epsilon": OPTIMUM_EPSILON}


def _rls_lowrank(d: int) -> dict[str, Any]:
    """more-rls-lowrank: more-rls's batch, pool, KL bound and prior, the recursive pace (the
    full model's is more-rls's, :func:`recursive_gamma`), and rank
    :data:`~more.maps.lowrank.RECURSIVE_RANK` (15) where the pool-based form has 5: the
    recursive form needed the larger rank on the tuning instances
    (``docs/lab/lowrank-surrogate.md``, :mod:`more.maps.lowrank`)."""
    return {**_rls_pool(d), **_recursive_step(d), "rank": RECURSIVE_RANK}


def _cas_more(d: int) -> dict[str, Any]:
    """cas-more: the authors' pool, ``max(ceil(1.5 D_full), 8 (d + 1))`` samples, and the
    ``"robust"`` reward transform, the nearest of this package's to their standardisation
    with outliers clipped; their KL bound of the mean is the core's default 0.5."""
    return {"pool_size": max(pool_of(LS, d), 8 * (d + 1)),
            "reward_transform": "robust"}


AUTO_POOL_CAP = 1000
"""The largest pool of more-ls-auto's default: its fits cost ``O(n D^2)`` per model."""


def _ls_auto(d: int) -> dict[str, Any]:
    """more-ls-auto: the pool of more-ls (1.5 D of the full quadratic), at most
    :data:`AUTO_POOL_CAP` samples (the full model is then off the ladder: d >= 32), and the
    selected transform."""
    return {"pool_size": min(pool_of(LS, d), AUTO_POOL_CAP), **SELECTED_TRANSFORM}


_FULL_QUADRATIC = ("a full quadratic surrogate of D = 1 + d + d(d+1)/2 = 5,151 features: 1-50 s "
                   "of CPU per ask+tell at d = 100 (the docs page 'reach bench scaling': reach "
                   "docs bench-scaling), hours to days per 50,000-episode run on 2 cores")
UNAFFORDABLE: dict[str, tuple[tuple[int, ...], str]] = {
    **{name: ((100,), _FULL_QUADRATIC) for name in (
        "more-ls", "more-blr-published", "more-kf")},
    "lq-cmaes": ((100,), "its linear-quadratic surrogate grows to a full quadratic model with "
                 "the data: 10-17 ms of CPU per episode at d = 25 already (reach docs "
                 "heldout-structured), not measured at d = 100"),
    "turbo": ((8, 25, 50, 100), "Bayesian optimisation on a GP refitted every batch: 65-90 ms "
              "of CPU per episode at d = 25 and 200 episodes (reach docs field-baselines), "
              "hours per run at the protocol's budgets; its board runs 200 episodes there"),
    "ngopt": ((100,), "nevergrad's portfolio was not timed at d = 100 (reach docs "
              "bench-scaling stops at d = 50 for it)"),
}
"""Where a built-in's runs cost more than a reference build affords: name -> (dimensions,
why), the specs' ``unaffordable`` (:class:`~more.registry.options.OptimizerSpec`)."""


def _priced(spec: OptimizerSpec) -> OptimizerSpec:
    dims, why = UNAFFORDABLE.get(spec.name, ((), ""))
    return replace(spec, unaffordable={d: why for d in dims})


OPTIMIZERS: dict[str, OptimizerSpec] = {
    spec.name: _priced(spec)
    for spec in (
        more_variant("more-rls", "MORE with the recursive least-squares (Kalman) surrogate, "
                     "thesis Alg. 2: the full quadratic up to d = 50, low-rank above",
                     RLS, FullOrLowRank, _rls),
        more_variant("more-rls-opt", "more-rls that also evaluates its model's optimum (within "
                     "2 standard deviations) as the second candidate of every batch",
                     RLS, FullOrLowRank, _rls_opt),
        more_variant("more-ls", "MORE with a ridge-regression surrogate on the sample pool",
                     LS, Full, _ls),
        more_variant("more-blr-published", "original MORE with the surrogate as published "
                     "(Abdolmaleki et al. 2015): Bayesian regression in 30 random projections "
                     "to p = ceil(d/3), averaged by their evidence", BLR, None, _blr_published),
        more_variant("more-kf", "MORE with a pool-free Kalman-filter surrogate and "
                     "prediction step (thesis 6.2)", KF, Full, _kf),
        more_variant("more-ls-block", "more-ls on a block-diagonal quadratic by joint "
                     "(blocks of block_size weights)", LS, Block, _map_pool(Block)),
        more_variant("more-ls-auto", "MORE with ridge regression whose model (linear, diagonal, "
                     "block, full) and ridge are chosen by leave-one-out error at every fit",
                     LSAuto, None, _ls_auto),
        more_variant("more-ls-lowrank", "more-ls on a low-rank-plus-diagonal quadratic "
                     "(rank principal Hessian directions)", LS, LowRank, _map_pool(LowRank)),
        more_variant("more-ls-lowrank-opt", "more-ls-lowrank that also evaluates its model's "
                     "optimum (within 2 standard deviations) as the second candidate of every "
                     "batch", LS, LowRank, _ls_lowrank_opt),
        more_variant("more-rls-lowrank", "more-rls on a low-rank-plus-diagonal quadratic "
                     "(rank principal Hessian directions)", RLS, LowRank, _rls_lowrank),
        more_variant("more-rls-auto", "more-rls on a ladder (diagonal, block, full while it has "
                     "at most 400 coefficients), the model of the level whose predictions of the "
                     "new batches erred least", RLSAuto, None, _rls_auto),
        more_variant("cas-more", "CAS-MORE (Hüttenrauch and Neumann 2024): mean and covariance "
                     "updated apart, step size by an evolution path, the model grown linear, "
                     "diagonal, full with the pool", LS, Growing, _cas_more, split=True),
        restartable("cmaes", "CMA-ES (cmaes.CMA) with IPOP restarts", CMAES),
        restartable("lq-cmaes", "lq-CMA-ES (Hansen 2019, pycma): CMA-ES with a "
                    "linear-quadratic global surrogate, with IPOP restarts", LQCMAES,
                    cost=20.0),
        plain("random", "random search from the fixed initial distribution", RandomSearch),
        restartable("bobyqa", "BOBYQA (Powell 2009, nlopt): model-based trust region, one "
                    "point per ask, restarted from its best point", BOBYQA, growth=False),
        plain("ngopt", "nevergrad's NGOpt portfolio (optional extra reach-bench[nevergrad])",
              NGOpt, requires="nevergrad", cost=20.0),
        restartable("reps", "episodic REPS (Deisenroth et al. 2013, sec. 2.4.2): KL-bounded "
                    "weighted ML of the Gaussian, temperature by its dual, with IPOP restarts",
                    REPS),
        restartable("power", "PoWER (Kober and Peters 2011), episodic: return-weighted "
                    "exploration over the best rollouts so far, with IPOP restarts", PoWER),
        restartable("pibb", "PI^BB (Stulp and Sigaud 2012): path-integral weights, h = 10, "
                    "covariance adaptation, with IPOP restarts", PIBB),
        restartable("xnes", "xNES (Glasmachers et al. 2010): exponential natural evolution "
                    "strategy, with IPOP restarts", XNES),
        restartable("snes", "SNES (Schaul et al. 2011): separable NES for large d, with "
                    "IPOP restarts", SNES),
        restartable("turbo", "TuRBO-1 (Eriksson et al. 2019): Bayesian optimisation in a trust "
                    "region on scikit-learn's GP (optional extra reach-bench[bo]), restarted "
                    "from a new design", TuRBO, growth=False, cost=200.0, requires="sklearn"),
    )
}  # fmt: skip


def describe(name: str, dim: int) -> dict[str, Any]:
    """Every option of the built-in ``name`` with its default for ``dim`` (None: computed
    from the dimension or the initial distribution, as the class documents)."""
    spec = OPTIMIZERS[name]
    return {**spec.signature_defaults, **spec.defaults(dim)}
