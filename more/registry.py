"""Named optimisers: ``make_optimizer(name, dim=..., mean=..., sigma=..., seed=..., **options)``.

Default hyperparameters (``d`` = dimension, ``D = 1 + d + d(d+1)/2``,
``N = 4 + floor(3 ln d)``); every one can be overridden through ``**options``:

=============  ==========================================================================
name           defaults
=============  ==========================================================================
``more-rls``   samples n = max(4, ceil(d/2)), pool_size 5 n, epsilon 0.3,
               schedule (every MORE variant): entropy_schedule "path", path_damp 4,
               gamma 1 - 0.015/d; min_std 1e-10 sigma; IPOP restarts on convergence
               (every MORE variant): tol_fun 1e-12, max_restarts unlimited,
               restart_growth 1.5 (:mod:`more.core`); evaluate_mean (every MORE
               variant but more-kf-noise: the mean is the first candidate of each batch);
               RLS: drift 1e-4, noise_var 1.0, prior_var 1.0, age_weight 0,
               use_pool True, carry_state True, whiten, normalize (robust, clip 5)
``more-ls``    samples N, pool_size ceil(1.5 D), epsilon 0.5, the schedule;
               LS: ridge 1e-6, whiten, normalize (robust, clip 5)
``more-blr``   samples N, pool_size max(ceil(1.5 D), 10 N), epsilon 0.5, the schedule;
               BLR: projection_dim d, n_projections 1, prior_precision 1e-3,
               noise_var 0.1 (see ``_blr_defaults`` for why not the original p = d/3),
               normalize (robust, clip 5)
``more-blr-``  more-blr with the published surrogate: projection_dim ceil(d/3),
``published``  n_projections 30 (evidence-weighted average; Abdolmaleki et al. 2015)
``more-kf``    as more-rls but pool_size n (the batch: every sample enters the filter
               once), KF: drift 1e-3, kl_noise 0.1 (prediction step), noise_var 1.0
``more-kf-``   more-kf, measurement noise learned (VB): noise_forgetting 0.99,
``noise``      noise_prior_count 2, evaluate_mean False (:mod:`more.kf`; measurements
               docs/more-tuning.md)
``cmaes``      population_size N (cmaes.CMA default); IPOP restarts (max_restarts
               unlimited, restart_growth 2; :mod:`more.cma`)
``lq-cmaes``   pycma's lq-CMA-ES (Hansen 2019): popsize N, 1 to a few points per ask, no
               restarts of its own (stop() gives pycma's conditions); :mod:`more.lq_cmaes`
``random``     samples N
``bobyqa``     nlopt's BOBYQA (Powell 2009), one point per ask, initial step sigma,
               restarts from the best point when nlopt finishes (max_restarts unlimited),
               no bounds (lower/upper optional); :mod:`more.bobyqa`
``ngopt``      nevergrad's NGOpt portfolio, samples 1 per ask, budget: the run's budget
               where the caller gives it (``make_optimizer(budget=...)``), else 1000 d;
               optional extra ``reach-bench[nevergrad]``; :mod:`more.ngopt`
=============  ==========================================================================

Besides these names, ``make_optimizer`` takes plug-ins (``docs/plugins.md``): a
``"module:factory"`` string, or the name of an entry point of the group
``reach_bench.optimizers`` (:data:`ENTRY_POINT_GROUP`) of an installed distribution.
The factory is called as ``factory(dim=..., mean=..., sigma=..., seed=..., **options)``
(or it is an :class:`OptimizerSpec`); its option names come from its signature, their
types from its annotations, and what it returns must keep the optimiser contract
(:func:`check_contract`, applied to the built-ins too).  A built-in name wins over an
entry point of the same name.

Options are checked before anything is built (:func:`check_optimizer`): unknown names
(with close matches), ``dim``/``mean``/``sigma``/``seed`` given as options (they are
make_optimizer's own arguments) and values of the wrong type (:data:`OPTION_TYPES`).

The entropy schedule, the same for every MORE variant (:func:`schedule_defaults`), so that
the surrogate is what differs between their rows: ``entropy_schedule="path"``
(:mod:`more.core`): the thesis's relative bound ``beta = H(q) - (1 - gamma) (H(q) - H0)``
(2.4.1) corrected by CSA's evolution-path rule written as an entropy target, which raises
the bound while successive mean steps agree (a valley: the stall of the thesis schedule)
and lowers it when the mean stands still (an optimum).  ``path_damp = 4`` and ``gamma = 1
- 0.015 / d`` were chosen on tuning seeds and checked on others (``docs/more-tuning.md``);
``entropy_schedule="thesis", gamma=1 - 0.0075/d, step_ref=0.1`` restores the former
defaults of more-rls and more-blr (more-ls had no ``step_ref``).  The path bound's
model-validity term (``validity_gain``, :mod:`more.core`) is off: it helped on the
noise-free tasks and failed on the noisy ones (``docs/more-tuning.md``).

Reward normalisation (``reward_transform="robust"``, ``reward_clip=5``; all MORE
variants; :func:`_reward_defaults`, :class:`more.preprocessing.RewardNormalizer`): the
pool's rewards more than 5 robust standard deviations below its median are compressed
logarithmically, then standardised; ``reward_transform="standardize"`` restores the
plain standardisation. The measurements behind every default here are in
``docs/more-tuning.md`` ("Registry defaults").
"""

from __future__ import annotations

import difflib
import importlib
import importlib.metadata
import importlib.util
import inspect
import math
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from more._validate import check_options, integer, unknown_name
from more.blr import BLR, default_projection_dim
from more.bobyqa import BOBYQA
from more.cma import CMAES
from more.core import MORE, default_samples
from more.features import n_features
from more.kf import KF, AdaptiveNoiseKF
from more.lq_cmaes import LQ_CMAES_OPTIONS, LQ_CMAES_TYPES, lq_cmaes
from more.ls import LS
from more.ngopt import NGOpt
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
    "tol_fun",
    "max_restarts",
    "restart_growth",
    "evaluate_mean",
    "max_failures",
    "entropy_schedule",
    "path_c",
    "path_damp",
    "validity_gain",
    "validity_target",
    "mirrored",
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
        "locality",
    ),
    "ls": ("ridge", "whiten", "normalize", "reward_transform", "reward_clip", "locality"),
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

OPTION_TYPES: dict[str, str] = {
    # MORE (more.core.MORE)
    "samples": "int?", "pool_size": "int?", "epsilon": "float", "gamma": "float?",
    "entropy_loss": "float?", "step_ref": "float?", "max_boost": "float", "min_std": "float?",
    "warm_start": "int?", "tol_std": "float?", "tol_fun": "float", "restart_growth": "float",
    "evaluate_mean": "bool",
    "max_failures": "int",
    "entropy_schedule": "str", "path_c": "float?", "path_damp": "float?",
    "validity_gain": "float", "validity_target": "float", "mirrored": "bool",
    # surrogates (more.rls, more.ls, more.blr, more.kf)
    "drift": "float", "noise_var": "float", "prior_var": "float", "age_weight": "float",
    "use_pool": "bool", "carry_state": "bool", "whiten": "bool", "normalize": "bool",
    "reward_transform": "str", "reward_clip": "float", "ridge": "float",
    "projection_dim": "int?", "n_projections": "int", "prior_precision": "float",
    "kl_noise": "float", "locality": "bandwidth?", "noise_forgetting": "float",
    "noise_prior_count": "float",
    # cmaes, bobyqa, ngopt
    "population_size": "int?", "lower": "bounds?", "upper": "bounds?",
    "max_restarts": "int?", "budget": "int?",
}  # fmt: skip
"""The type of every built-in option: ``int``, ``float``, ``bool``, ``str`` or ``bounds`` (a
number or a list of numbers); ``?`` also allows None.  An int is a float; an integral float
is an int (as :func:`more._validate.integer` takes it); a bool is neither."""

RESERVED_OPTIONS = {
    "dim": "the objective's dimension",
    "mean": "the objective's initial_mean",
    "sigma": "the objective's initial_sigma",
    "seed": "the run's seed",
}
"""make_optimizer's own arguments, and where a run takes them from: never options."""

ENTRY_POINT_GROUP = "reach_bench.optimizers"
"""The entry-point group of installed plug-in optimisers (``importlib.metadata``)."""


@dataclass(frozen=True)
class OptimizerSpec:
    """A registered optimiser: its factory, its option names and its dimension-scaled defaults.

    ``options`` None: any option name (a plug-in factory that takes ``**kwargs``);
    ``types``: option -> kind as in :data:`OPTION_TYPES` (None: that table; options not
    listed are not checked);
    ``requires``: the module an optional extra provides (``ngopt``: nevergrad), for
    :func:`is_available`; ``takes_budget``: ``build`` gets the run's budget as ``budget``.
    """

    name: str
    description: str
    options: tuple[str, ...] | None
    defaults: Callable[[int], dict[str, Any]]
    build: Callable[..., Optimizer]
    types: Mapping[str, str] | None = None
    requires: str | None = None
    takes_budget: bool = False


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
    """Entropy-bound fraction ``gamma = 1 - 0.015 / d``.

    Each update may remove ``(1 - gamma) (H(q) - H0)`` nats before the path correction, so
    the per-dimension shrink rate of the standard deviations does not grow with ``d`` while
    the number of iterations a search needs does; ``gamma`` must approach 1 as ``d`` grows.
    The pace is twice the former 0.0075 / d: the path term now stops the shrink in a valley,
    which the faster pace alone did not (``docs/more-tuning.md``).
    """
    return 1.0 - 0.015 / d


DEFAULT_PATH_DAMP = 4.0
"""Damping of the path schedule's correction (:class:`more.core.MORE`'s ``path_damp``)."""


DEFAULT_RESTART_GROWTH = 1.5
"""Batch growth of every MORE variant's IPOP restart (:class:`more.core.MORE`'s
``restart_growth``).  IPOP (Auger and Hansen 2005) doubles the population; with 1.5 the
restarted Rosenbrock runs on tuning seeds cost less and none went back to the local
minimum, with 1 one did (``docs/more-tuning.md``)."""


def schedule_defaults(d: int) -> dict[str, Any]:
    """The entropy schedule, restart rule and sampling every MORE variant shares (module doc).

    ``evaluate_mean``: the first candidate of every batch is the mean, the policy one would
    deploy, so that the best evaluated sample is never worse than the search's own estimate
    of the optimum by more than one update; its episode counts against the budget like any
    other (``docs/more-tuning.md``).
    """
    return {"entropy_schedule": "path", "path_damp": DEFAULT_PATH_DAMP,
            "gamma": default_gamma(d), "restart_growth": DEFAULT_RESTART_GROWTH,
            "evaluate_mean": True}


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
    from penalties"); 5 is the smallest clip that left Rosenbrock unchanged
    (``docs/more-tuning.md``).
    """
    return {"reward_transform": "robust", "reward_clip": DEFAULT_REWARD_CLIP}


DEFAULT_RLS_EPSILON = 0.3
"""KL bound of ``more-rls`` (the other variants keep 0.5): at 0.5 via-point runs stalled;
0.3 is the smallest bound tried that kept Rosenbrock within 3 % (``docs/more-tuning.md``)."""


def _rls_defaults(d: int) -> dict[str, Any]:
    n = default_rls_samples(d)
    return {
        "samples": n,
        "pool_size": 5 * n,
        "epsilon": DEFAULT_RLS_EPSILON,
        **schedule_defaults(d),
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
        **schedule_defaults(d),
        "ridge": 1e-6,
        **_reward_defaults(),
    }


def _blr_defaults(d: int) -> dict[str, Any]:
    """Full-dimensional Bayesian regression (``projection_dim = d``, one projection).

    The original MORE's projections to ``p = ceil(d / 3)`` (:func:`more.blr.default_projection_dim`,
    still the :class:`~more.blr.BLR` class default) did not reach ``f < 1e-8`` on
    Rosenbrock within the budgets; with ``p = d`` the fit is Bayesian ridge regression of
    the full quadratic (``docs/more-tuning.md``).
    """
    n = default_samples(d)
    dp = n_features(d)
    return {
        "samples": n,
        "pool_size": max(math.ceil(1.5 * dp), 10 * n),
        "epsilon": 0.5,
        **schedule_defaults(d),
        "projection_dim": d,
        "n_projections": 1,
        **_reward_defaults(),
    }


def _blr_published_defaults(d: int) -> dict[str, Any]:
    """more-blr's schedule with the published surrogate: ``p = ceil(d / 3)`` dimensions in
    30 random projections, weighted by their evidence (Abdolmaleki et al. 2015, sec. 3.3;
    :class:`more.blr.BLR`'s class defaults). Kept beside more-blr so that a leaderboard can
    show the published method and the departure; on Rosenbrock it did not reach
    ``f < 1e-8`` within the budgets (``docs/more-tuning.md``)."""
    return {**_blr_defaults(d), "projection_dim": default_projection_dim(d),
            "n_projections": 30}


def _kf_defaults(d: int, learn_noise: bool = False) -> dict[str, Any]:
    """``more-kf`` / ``more-kf-noise`` (:mod:`more.kf`): more-rls's schedule, no pool.

    The pool holds only the current batch (it supplies the reward normalisation; every
    sample enters the filter once).  ``more-kf-noise``, the variant for noisy objectives,
    does not evaluate the mean: a candidate at the mean informs only the model's constant,
    and the learned-noise filter, which has no pool to make up for it, then failed on
    viapoint-noisy far more often (``docs/more-tuning.md``).
    """
    n = default_rls_samples(d)
    opts = {
        "samples": n,
        "pool_size": n,
        "epsilon": DEFAULT_RLS_EPSILON,
        **schedule_defaults(d),
        "drift": 1e-3,
        "kl_noise": 0.1,
        "noise_var": 1.0,
        "prior_var": 1.0,
        **_reward_defaults(),
    }
    if learn_noise:
        opts.update(noise_forgetting=0.99, noise_prior_count=2.0, evaluate_mean=False)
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
    "more-blr-published": OptimizerSpec(
        "more-blr-published",
        "more-blr with the surrogate as published (Abdolmaleki et al. 2015): 30 random "
        "projections to p = ceil(d/3), averaged by their evidence",
        MORE_OPTIONS + SURROGATE_OPTIONS["blr"],
        _blr_published_defaults,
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
        ("population_size", "max_restarts", "restart_growth"),
        lambda d: {"population_size": default_samples(d)},
        CMAES,
    ),
    "lq-cmaes": OptimizerSpec(
        "lq-cmaes",
        "lq-CMA-ES (Hansen 2019, pycma): CMA-ES with a linear-quadratic global surrogate",
        LQ_CMAES_OPTIONS,
        lambda d: {},
        lq_cmaes,
        types=LQ_CMAES_TYPES,
    ),
    "random": OptimizerSpec(
        "random",
        "random search from the fixed initial distribution",
        ("samples",),
        lambda d: {"samples": default_samples(d)},
        RandomSearch,
    ),
    "bobyqa": OptimizerSpec(
        "bobyqa",
        "BOBYQA (Powell 2009, nlopt): model-based trust region, one point per ask",
        ("lower", "upper", "max_restarts"),
        lambda d: {},
        BOBYQA,
    ),
    "ngopt": OptimizerSpec(
        "ngopt",
        "nevergrad's NGOpt portfolio (optional extra reach-bench[nevergrad])",
        ("budget", "samples"),
        lambda d: {"samples": 1},
        NGOpt,
        requires="nevergrad",
        takes_budget=True,
    ),
}


# -- option types -------------------------------------------------------------------------
def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


_KINDS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "int": (
        lambda v: _is_number(v) and float(v).is_integer(),
        "an integer",
    ),
    "float": (_is_number, "a number"),
    "bool": (lambda v: isinstance(v, (bool, np.bool_)), "a bool (true or false)"),
    "str": (lambda v: isinstance(v, str), "a string"),
    "bandwidth": (lambda v: _is_number(v) or v == "loo", 'a number or "loo"'),
    "bounds": (
        lambda v: _is_number(v)
        or (isinstance(v, (list, tuple, np.ndarray)) and all(_is_number(x) for x in v)),
        "a number or a list of numbers",
    ),
}


def check_option_type(owner: str, key: str, value: Any, kind: str) -> None:
    """Refuse ``value`` unless it is of ``kind`` (see :data:`OPTION_TYPES`)."""
    base, nullable = kind.rstrip("?"), kind.endswith("?")
    if nullable and value is None:
        return
    accepts, expected = _KINDS[base]
    if not accepts(value):
        raise ValueError(
            f"option {key!r} of {owner}: expected {expected}{' or None' if nullable else ''}, "
            f"got {value!r} ({type(value).__name__})"
        )


# -- plug-ins -----------------------------------------------------------------------------
_FACTORY_ARGS = ("dim", "mean", "sigma", "seed")


def _kind_of(hint: Any) -> str | None:
    """The :data:`OPTION_TYPES` kind of a simple annotation (int, float, bool, str, X | None)."""
    args = typing.get_args(hint)
    nullable = type(None) in args
    if nullable:
        rest = [a for a in args if a is not type(None)]
        if len(rest) != 1:
            return None
        hint = rest[0]
    kind = {int: "int", float: "float", bool: "bool", str: "str"}.get(hint)
    return None if kind is None else kind + ("?" if nullable else "")


def spec_from_factory(name: str, factory: Any) -> OptimizerSpec:
    """An :class:`OptimizerSpec` for a plug-in: an OptimizerSpec as it is, or a factory.

    The factory's keyword parameters other than ``dim``, ``mean``, ``sigma``, ``seed``
    and ``budget`` are its options (any name where it takes ``**kwargs``); their
    annotations, where simple, give their types.
    """
    if isinstance(factory, OptimizerSpec):
        return factory
    if not callable(factory):
        raise ValueError(
            f"optimiser {name!r}: expected a factory (a callable or an OptimizerSpec), "
            f"got {type(factory).__name__}"
        )
    try:
        params = inspect.signature(factory).parameters
    except (TypeError, ValueError):  # a builtin without a signature: take it on trust
        params = {}
    var_kw = any(p.kind is p.VAR_KEYWORD for p in params.values())
    if params and not var_kw:
        missing = [a for a in _FACTORY_ARGS if a not in params]
        if missing:
            raise ValueError(
                f"optimiser {name!r}: expected a factory that takes the keywords dim, mean, "
                f"sigma and seed, got one without {', '.join(missing)} "
                f"(parameters: {', '.join(params)})"
            )
    keyword = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    options = tuple(
        k for k, p in params.items()
        if p.kind in keyword and k not in _FACTORY_ARGS and k != "budget"
    )  # fmt: skip
    try:
        hints = typing.get_type_hints(factory.__init__ if inspect.isclass(factory) else factory)
    except Exception:  # noqa: BLE001 - unresolvable annotations: leave the types unchecked
        hints = {}
    types = {k: kind for k in options if (kind := _kind_of(hints.get(k))) is not None}
    doc = inspect.getdoc(factory) or ""

    def build(dim: int, mean: Any, sigma: float, seed: Any, **opts: Any) -> Optimizer:
        return factory(dim=dim, mean=mean, sigma=sigma, seed=seed, **opts)

    return OptimizerSpec(
        name,
        doc.splitlines()[0] if doc else f"plug-in {name}",
        None if var_kw or not params else options,
        lambda d: {},
        build,
        types=types,
        takes_budget="budget" in params,
    )


def _load_factory(name: str) -> Any:
    """The object ``module:attr[.attr...]`` names; a bad one is one ValueError line."""
    module_name, _, attr = name.partition(":")
    if not module_name or not attr or ":" in attr:
        raise ValueError(
            f"optimiser {name!r}: expected 'module:factory' (e.g. 'mypkg.opt:make'), got {name!r}"
        )
    try:
        obj = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise ValueError(
            f"optimiser {name!r}: cannot import module {module_name!r} ({exc}; is its folder "
            f"on PYTHONPATH?)"
        ) from exc
    except Exception as exc:  # noqa: BLE001 - the plug-in's own import error, as one line
        raise ValueError(
            f"optimiser {name!r}: importing module {module_name!r} failed: "
            f"{type(exc).__name__}: {exc}"
        ) from exc
    for part in attr.split("."):
        if not hasattr(obj, part):
            public = [a for a in dir(obj) if not a.startswith("_")]
            close = difflib.get_close_matches(part, public, n=3, cutoff=0.5)
            hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
            raise ValueError(
                f"optimiser {name!r}: {getattr(obj, '__name__', module_name)!r} has no "
                f"attribute {part!r}{hint}"
            )
        obj = getattr(obj, part)
    return obj


def plugin_entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    """Installed plug-ins: the entry points of :data:`ENTRY_POINT_GROUP` by name."""
    eps = importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)
    return {ep.name: ep for ep in eps if ep.name not in OPTIMIZERS}


def optimizer_names() -> list[str]:
    """Every name :func:`make_optimizer` knows: the built-ins, then installed plug-ins."""
    return [*OPTIMIZERS, *sorted(plugin_entry_points())]


def is_available(name: str) -> bool:
    """Whether a built-in optimiser's optional dependency is installed (``ngopt``)."""
    spec = OPTIMIZERS[name]
    if spec.requires is None:
        return True
    return importlib.util.find_spec(spec.requires) is not None


def resolve(name: str) -> OptimizerSpec:
    """The spec of a built-in, a ``module:factory`` plug-in or an entry point ``name``."""
    if not isinstance(name, str):
        raise ValueError(f"optimiser: expected a name, got {name!r} ({type(name).__name__})")
    if name in OPTIMIZERS:
        return OPTIMIZERS[name]
    if ":" in name:
        return spec_from_factory(name, _load_factory(name))
    eps = plugin_entry_points()
    if name in eps:
        try:
            factory = eps[name].load()
        except Exception as exc:  # noqa: BLE001 - the plug-in's import error, as one line
            raise ValueError(
                f"optimiser {name!r}: loading entry point {eps[name].value!r} of "
                f"{ENTRY_POINT_GROUP!r} failed: {type(exc).__name__}: {exc}"
            ) from exc
        return spec_from_factory(name, factory)
    raise unknown_name("optimiser", name, [*OPTIMIZERS, *eps])


def check_optimizer(name: str, options: Mapping[str, Any] | None = None) -> OptimizerSpec:
    """Validate an optimiser name and its options without building it; return its spec."""
    spec = resolve(name)
    options = {} if options is None else options
    if not isinstance(options, Mapping):
        raise ValueError(
            f"options of {name}: expected a table of options, got {options!r} "
            f"({type(options).__name__})"
        )
    for key in options:
        if key in RESERVED_OPTIONS:
            raise ValueError(
                f"option {key!r} of {name}: expected an option of the optimiser, got "
                f"make_optimizer's own argument {key!r} (a run takes it from "
                f"{RESERVED_OPTIONS[key]})"
            )
    if spec.options is not None:
        check_options(name, options, spec.options)
    types = OPTION_TYPES if spec.types is None else spec.types
    for key, value in options.items():
        if key in types:
            check_option_type(name, key, value, types[key])
    return spec


def check_contract(name: str, opt: Any, dim: int) -> None:
    """Refuse an object that does not keep the optimiser contract (:class:`Optimizer`)."""
    missing = [a for a in ("ask", "tell", "stop") if not callable(getattr(opt, a, None))]
    shapes = {}
    for attr in ("mean", "cov"):
        try:
            shapes[attr] = np.shape(getattr(opt, attr))
        except AttributeError:
            missing.append(attr)
    if missing:
        raise ValueError(
            f"optimiser {name!r}: expected an object with ask, tell, stop, mean and cov, got "
            f"{type(opt).__name__} without {', '.join(missing)}"
        )
    want = {"mean": (dim,), "cov": (dim, dim)}
    for attr, shape in shapes.items():
        if shape != want[attr]:
            raise ValueError(
                f"optimiser {name!r}: expected {attr} of shape {want[attr]}, got {shape}"
            )


def make_optimizer(
    name: str,
    *,
    dim: int,
    mean: np.ndarray | None = None,
    sigma: float = 1.0,
    seed: int | None = None,
    budget: int | None = None,
    options: Mapping[str, Any] | None = None,
    **more_options: Any,
) -> Optimizer:
    """Build the optimiser ``name`` with its defaults for ``dim``, overridden by the options.

    Args:
        name: a built-in (:data:`OPTIMIZERS`), ``"module:factory"`` or an entry point of
            :data:`ENTRY_POINT_GROUP`.
        dim, mean, sigma, seed: the search space, initial distribution and seed.
        budget: the run's evaluations, for optimisers that plan by it (``ngopt``; factories
            with a ``budget`` parameter); an explicit ``budget`` option wins; others ignore it.
        options: the optimiser's options as a table (what a configuration file gives: a
            ``sigma`` or ``seed`` in it is refused with a clear error, not a TypeError).
        more_options: more options as keywords (merged with ``options``).
    """
    opts = {**(options or {}), **more_options}
    spec = check_optimizer(name, opts)
    dim = integer(dim, "dim")
    if spec.takes_budget and budget is not None and "budget" not in opts:
        opts["budget"] = integer(budget, "budget")
    opts = {**spec.defaults(dim), **opts}
    try:
        opt = spec.build(dim, mean, sigma, seed, **opts)
    except ValueError:
        raise
    except Exception as exc:
        if name in OPTIMIZERS:
            raise
        # a plug-in's own failure, as one line (the chained exception keeps the traceback)
        raise ValueError(
            f"optimiser {name!r}: its factory failed: {type(exc).__name__}: {exc}"
        ) from exc
    check_contract(name, opt, dim)
    return opt
