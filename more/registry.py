"""Named optimisers: ``make_optimizer(name, dim=..., mean=..., sigma=..., seed=..., **options)``.

Default hyperparameters (``d`` = dimension, ``D = 1 + d + d(d+1)/2``,
``N = 4 + floor(3 ln d)``); every one can be overridden through ``**options``:

=============  ==========================================================================
name           defaults
=============  ==========================================================================
``more-rls``   samples n = max(4, ceil(d/2)), pool_size 5 n, epsilon 0.3,
               gamma 1 - 0.0075/d, min_std 1e-10 sigma, step_ref 0.1, max_boost 30;
               RLS: drift 1e-4, noise_var 1.0, prior_var 1.0, age_weight 0,
               use_pool True, carry_state True, whiten, normalize (robust, clip 5)
``more-ls``    samples N, pool_size ceil(1.5 D), epsilon 0.5, gamma 1 - 0.0075/d;
               LS: ridge 1e-6, whiten, normalize (robust, clip 5)
``more-blr``   samples N, pool_size max(ceil(1.5 D), 10 N), epsilon 0.5,
               gamma 1 - 0.0075/d, step_ref 0.1, max_boost 30;
               BLR: projection_dim d, n_projections 1, prior_precision 1e-3,
               noise_var 0.1 (see ``_blr_defaults`` for why not the original p = d/3),
               normalize (robust, clip 5)
``more-kf``    as more-rls but pool_size n (the batch: every sample enters the filter
               once), KF: drift 1e-3, kl_noise 0.1 (prediction step), noise_var 1.0
``more-kf-``   more-kf, measurement noise learned (VB): noise_forgetting 0.99,
``noise``      noise_prior_count 2 (:mod:`more.kf`; measurements docs/more-tuning.md)
``cmaes``      population_size N (cmaes.CMA default)
``random``     samples N
=============  ==========================================================================

The entropy bound (``gamma``, ``step_ref``, ``max_boost``; :meth:`more.core.MORE.entropy_bound`)
is ``beta = H(q) - boost (1 - gamma) (H(q) - H0)``: the thesis's relative schedule
(2.4.1) times a boost ``clip(step_ref / s, 1, max_boost)`` that grows when the mean's
whitened steps ``s`` become small, i.e. when the search sits at an optimum and only the
entropy bound keeps the samples spread.  ``more-ls`` keeps the plain schedule
(``step_ref`` None); it was not re-measured with the boost.

Reward normalisation (``reward_transform="robust"``, ``reward_clip=5``; all three MORE
variants; :func:`_reward_defaults`, :class:`more.preprocessing.RewardNormalizer`): the
pool's rewards more than 5 robust standard deviations below its median are compressed
logarithmically, then standardised; ``reward_transform="standardize"`` restores the
plain standardisation used before.  Old (standardize) vs new (robust, clip 5), measured
with more-rls's former epsilon 0.5 (for 0.3 see :data:`DEFAULT_RLS_EPSILON`):

* via-point (``reach run --tasks viapoint --seeds 0-2 --budget 3000``), median [IQR]
  best return after 3000 episodes (cmaes -32.7 [-50.9, -24.3] for reference):
  more-rls -645 [-686, -519] -> -46.2 [-56.1, -40.0]; more-ls -178 [-257, -138] ->
  -12.9 [-20.6, -11.7]; more-blr -162 [-246, -114] -> -18.5 [-27.3, -16.6].  Final
  return of the mean: more-rls -1.3e4 -> -311, more-ls -1.8e4 -> -66, more-blr -2308
  -> -93.  No run reaches the 1 cm target (about -2) within 3000 episodes.
* Rosenbrock, held-out seeds 100-109 (``reach bench optimizers --first-seed 100
  --seeds 10``), median evaluations until mean / best sample < 1e-8: more-rls d=8
  1574/1674 -> 1608/1734, d=15 5856/6180 -> 5852/6248; more-ls d=8 4725/7885 ->
  4725/7935, d=15 11226/20178 -> 11262/20184; more-blr d=8 4130/4470 -> 4165/4745,
  d=15 9606/10260 -> 9564/10644; 10/10 solved throughout.  The price is a few per
  cent on the best sample (up to 6 % for more-blr at d=8); smaller clips cost more
  there (:func:`_reward_defaults`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from more._validate import check_options, integer, unknown_name
from more.blr import BLR
from more.cma import CMAES
from more.core import MORE, default_samples
from more.features import n_features
from more.kf import KF, AdaptiveNoiseKF
from more.ls import LS
from more.random_search import RandomSearch
from more.rls import RLS


class Optimizer(Protocol):
    """The contract every optimiser keeps (maximises)."""

    def ask(self) -> np.ndarray: ...
    def tell(self, X: np.ndarray, returns: np.ndarray) -> None: ...
    def stop(self) -> str | None: ...
    @property
    def mean(self) -> np.ndarray: ...
    @property
    def cov(self) -> np.ndarray: ...


MORE_OPTIONS = (
    "samples",
    "pool_size",
    "epsilon",
    "gamma",
    "entropy_loss",
    "step_ref",
    "max_boost",
    "min_std",
    "warm_start",
    "tol_std",
    "max_failures",
)
SURROGATE_OPTIONS = {
    "rls": (
        "drift",
        "noise_var",
        "prior_var",
        "age_weight",
        "use_pool",
        "carry_state",
        "whiten",
        "normalize",
        "reward_transform",
        "reward_clip",
    ),
    "ls": ("ridge", "whiten", "normalize", "reward_transform", "reward_clip"),
    "blr": (
        "projection_dim",
        "n_projections",
        "prior_precision",
        "noise_var",
        "whiten",
        "normalize",
        "reward_transform",
        "reward_clip",
    ),
}
_KF_OPTIONS = ("drift", "kl_noise", "noise_var", "prior_var", "whiten", "normalize")
SURROGATE_OPTIONS["kf"] = (*_KF_OPTIONS, "reward_transform", "reward_clip")
SURROGATE_OPTIONS["kf-noise"] = (*SURROGATE_OPTIONS["kf"], "noise_forgetting", "noise_prior_count")


@dataclass(frozen=True)
class OptimizerSpec:
    """A registered optimiser: its factory, its option names and its dimension-scaled defaults."""

    name: str
    description: str
    options: tuple[str, ...]
    defaults: Callable[[int], dict[str, Any]]
    build: Callable[..., Optimizer]


def _more_builder(kind: str) -> Callable[..., Optimizer]:
    surrogate_cls = {"rls": RLS, "ls": LS, "blr": BLR, "kf": KF, "kf-noise": AdaptiveNoiseKF}[kind]

    def build(dim, mean, sigma, seed, **opts) -> MORE:
        sur_opts = {k: opts.pop(k) for k in list(opts) if k in SURROGATE_OPTIONS[kind]}
        if kind == "blr":
            # the projections get their own stream, derived from the one seed
            child = None if seed is None else np.random.SeedSequence(seed).spawn(1)[0]
            sur_opts["seed"] = None if child is None else np.random.default_rng(child)
        return MORE(dim, mean, sigma, seed, surrogate=surrogate_cls(**sur_opts), **opts)

    return build


def default_gamma(d: int) -> float:
    """Entropy-bound fraction ``gamma = 1 - 0.0075 / d``.

    Each update may remove ``(1 - gamma) (H(q) - H0)`` nats, so the per-dimension shrink
    rate of the standard deviations does not grow with ``d`` while the number of
    iterations a search needs does; ``gamma`` must approach 1 as ``d`` grows.
    """
    return 1.0 - 0.0075 / d


DEFAULT_STEP_REF = 0.1
"""Reference whitened mean step of the entropy-loss boost (:attr:`more.core.MORE.entropy_boost`)."""


def default_rls_samples(d: int) -> int:
    """``max(4, ceil(d / 2))``: the recursive surrogate keeps what earlier samples taught it."""
    return max(4, math.ceil(d / 2))


DEFAULT_REWARD_CLIP = 5.0
"""``reward_clip`` of the default ``"robust"`` reward transform (see :func:`_reward_defaults`)."""


def _reward_defaults() -> dict[str, Any]:
    """``reward_transform="robust"``, ``reward_clip=5``: compress the pool's bad outliers.

    Rewards more than 5 robust standard deviations (IQR / 1.349) below the pool's
    median are compressed logarithmically before the quadratic fit
    (:class:`more.preprocessing.RewardNormalizer`, thesis 2.6: "sharp bumps in reward
    from penalties").  Measured (3000 episodes, seeds 0-2, own driver loop) on the
    via-point task, median best return of more-rls: plain standardisation -513,
    clip 1: -38, 2: -76, 3: -70, 5: -82 (rank transform -67); on Rosenbrock (tuning
    seeds 0-9, evaluations until mean / best sample < 1e-8, d = 8 and 15): plain
    1614/1712 and 5896/6220, clip 5 1610/1770 and 5900/6380, clip 3 1626/1854 and
    5992/6772, clip 1 1814/2190 and 7188/9068, rank 2398/2998 (6/10 solved).  Clip 5
    is the smallest clip that leaves Rosenbrock unchanged; see the module docstring
    for the held-out numbers.
    """
    return {"reward_transform": "robust", "reward_clip": DEFAULT_REWARD_CLIP}


DEFAULT_RLS_EPSILON = 0.3
"""KL bound of ``more-rls`` (0.5 before; the other variants keep 0.5).

Measured with the via-point task (own driver loop, identical to ``reach run``; median
[min, max] best return of seeds 0-2 after 1500 / 3000 episodes): epsilon 0.5 -752
[-1154, -337] / -46.2 [-66.0, -33.8]; 0.3 -489 [-1074, -303] / -52.2 [-54.5, -41.4];
0.2 -212 / -28.5.  Seeds 3-5: 0.5 -1.7e4 / -1.7e4 (two of three runs stall far from
the targets), 0.3 -398 / -39.1, 0.25 -456 / -23.5.  Rosenbrock (held-out seeds 100-109,
evaluations until mean / best sample < 1e-8): 0.5 1608/1734 and 5852/6248 (d = 8, 15),
0.3 1630/1786 and 5944/6308 (10/10), 0.2 5098/5104 (6/10 solved) and 6508/6956 (9/10).
0.3 is the smallest bound tried that keeps Rosenbrock within 3 %.  Not taken: more
samples per iteration (``samples = d``: via-point -472 / -31.4, Rosenbrock 2984/3216
and 10860/11528), other pool sizes (3 n, 2 n, 10 n: no better on via-point), ``drift``
1e-3 and ``noise_var`` 0.3 (worse); for more-ls and more-blr epsilon 0.3 was worse on
via-point (-867 / -43.1 and -728 / -24.7).
"""


def _rls_defaults(d: int) -> dict[str, Any]:
    n = default_rls_samples(d)
    return {
        "samples": n,
        "pool_size": 5 * n,
        "epsilon": DEFAULT_RLS_EPSILON,
        "gamma": default_gamma(d),
        "step_ref": DEFAULT_STEP_REF,
        "drift": 1e-4,
        "noise_var": 1.0,
        "prior_var": 1.0,
        "age_weight": 0.0,
        **_reward_defaults(),
    }


def _ls_defaults(d: int) -> dict[str, Any]:
    D = n_features(d)
    return {
        "samples": default_samples(d),
        "pool_size": math.ceil(1.5 * D),
        "epsilon": 0.5,
        "gamma": default_gamma(d),
        "ridge": 1e-6,
        **_reward_defaults(),
    }


def _blr_defaults(d: int) -> dict[str, Any]:
    """Full-dimensional Bayesian regression (``projection_dim = d``, one projection).

    The original MORE's projections to ``p = ceil(d / 3)`` dimensions
    (:func:`more.blr.default_projection_dim`, still the :class:`~more.blr.BLR` class
    default) average 30 models that each see a third of the coordinates; on Rosenbrock-8
    and -15 that model steers the search into slow progress with the KL bound always
    active, and no run reached ``f < 1e-8`` within the budgets (0/10).  With ``p = d`` a
    "projection" is a random rotation and the fit is Bayesian ridge regression of the
    full quadratic (prior precision 1e-3, noise variance 0.1), which converges (4/4
    seeds at d = 8 and 2/2 at d = 15 in a check; see the benchmark).
    """
    n = default_samples(d)
    dp = n_features(d)
    return {
        "samples": n,
        "pool_size": max(math.ceil(1.5 * dp), 10 * n),
        "epsilon": 0.5,
        "gamma": default_gamma(d),
        "step_ref": DEFAULT_STEP_REF,
        "projection_dim": d,
        "n_projections": 1,
        **_reward_defaults(),
    }


def _kf_defaults(d: int, learn_noise: bool = False) -> dict[str, Any]:
    """``more-kf`` / ``more-kf-noise`` (:mod:`more.kf`): more-rls's schedule, no pool.

    The pool holds only the current batch (it supplies the reward normalisation; every
    sample enters the filter once).  Measurements: ``docs/more-tuning.md``.
    """
    n = default_rls_samples(d)
    opts = {
        "samples": n,
        "pool_size": n,
        "epsilon": DEFAULT_RLS_EPSILON,
        "gamma": default_gamma(d),
        "step_ref": DEFAULT_STEP_REF,
        "drift": 1e-3,
        "kl_noise": 0.1,
        "noise_var": 1.0,
        "prior_var": 1.0,
        **_reward_defaults(),
    }
    if learn_noise:
        opts.update(noise_forgetting=0.99, noise_prior_count=2.0)
    return opts


OPTIMIZERS: dict[str, OptimizerSpec] = {
    "more-rls": OptimizerSpec(
        "more-rls",
        "MORE with the recursive least-squares (Kalman) surrogate, thesis Alg. 2",
        MORE_OPTIONS + SURROGATE_OPTIONS["rls"],
        _rls_defaults,
        _more_builder("rls"),
    ),
    "more-ls": OptimizerSpec(
        "more-ls",
        "MORE with a ridge-regression surrogate on the sample pool",
        MORE_OPTIONS + SURROGATE_OPTIONS["ls"],
        _ls_defaults,
        _more_builder("ls"),
    ),
    "more-blr": OptimizerSpec(
        "more-blr",
        "original MORE: Bayesian regression in random projections",
        MORE_OPTIONS + SURROGATE_OPTIONS["blr"],
        _blr_defaults,
        _more_builder("blr"),
    ),
    "more-kf": OptimizerSpec(
        "more-kf",
        "MORE with a pool-free Kalman-filter surrogate and prediction step (thesis 6.2)",
        MORE_OPTIONS + SURROGATE_OPTIONS["kf"],
        _kf_defaults,
        _more_builder("kf"),
    ),
    "more-kf-noise": OptimizerSpec(
        "more-kf-noise",
        "more-kf with the measurement noise learned online (variational Bayes)",
        MORE_OPTIONS + SURROGATE_OPTIONS["kf-noise"],
        lambda d: _kf_defaults(d, learn_noise=True),
        _more_builder("kf-noise"),
    ),
    "cmaes": OptimizerSpec(
        "cmaes",
        "CMA-ES (cmaes.CMA)",
        ("population_size",),
        lambda d: {"population_size": default_samples(d)},
        CMAES,
    ),
    "random": OptimizerSpec(
        "random",
        "random search from the fixed initial distribution",
        ("samples",),
        lambda d: {"samples": default_samples(d)},
        RandomSearch,
    ),
}


def make_optimizer(
    name: str,
    *,
    dim: int,
    mean: np.ndarray | None = None,
    sigma: float = 1.0,
    seed: int | None = None,
    **options: Any,
) -> Optimizer:
    """Build the optimiser ``name`` with its defaults for ``dim``, overridden by ``options``."""
    spec = OPTIMIZERS.get(name)
    if spec is None:
        raise unknown_name("optimiser", name, OPTIMIZERS)
    dim = integer(dim, "dim")
    check_options(name, options, spec.options)
    opts = {**spec.defaults(dim), **options}
    return spec.build(dim, mean, sigma, seed, **opts)
