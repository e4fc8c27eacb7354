"""Named optimisers: ``make_optimizer(name, dim=..., mean=..., sigma=..., seed=..., **options)``.

Every optimiser, built-in or plug-in, is an :class:`OptimizerSpec`; its options are read
from signatures, so that an option, its type and its default live in one place:

* a built-in optimiser is a class (``more.baselines.cma.CMAES``, ``more.baselines.bobyqa.BOBYQA``,
  ...) whose
  keyword parameters are its options; one that reports convergence is wrapped in the one
  restart wrapper (:class:`more.restarts.Restarts`, IPOP), whose ``max_restarts`` and
  ``restart_growth`` join its options (:func:`restartable`);
* a MORE variant (:func:`more_variant`) is :class:`more.core.MORE` with a surrogate class
  and the path entropy schedule, in the restart wrapper: its options are the keyword
  parameters of ``MORE``, :class:`more.schedules.PathSchedule`,
  :class:`more.preprocessing.Preprocessing`, the surrogate and ``Restarts``, with their
  defaults; what a variant departs from them with (a dimension-scaled batch, a smaller KL
  bound) it declares where it is registered, in :data:`OPTIMIZERS`, with the reason.

:func:`describe` gives the options and defaults of every name. Adding an optimiser is one
module and one entry here; adding a surrogate is a :class:`more.surrogate.Surrogate`
subclass and one :func:`more_variant` line.

Besides these names, ``make_optimizer`` takes plug-ins (``docs/plugins.md``): a
``"module:factory"`` string, or the name of an entry point of the group
``reach_bench.optimizers`` (:data:`ENTRY_POINT_GROUP`) of an installed distribution.
The factory is called as ``factory(dim=..., mean=..., sigma=..., seed=..., **options)``
(or it is an :class:`OptimizerSpec`); its option names come from its signature
(:func:`spec_from_factory`, the same reading as the built-ins'), their types from its
annotations, and what it returns must keep the optimiser contract (:func:`check_contract`,
applied to the built-ins too).  A built-in name wins over an entry point of the same name.

Options are checked before anything is built (:func:`check_optimizer`): unknown names
(with close matches), ``dim``/``mean``/``sigma``/``seed`` given as options (they are
make_optimizer's own arguments) and values of the wrong type (:data:`KINDS`).  The
measurements behind the defaults are in ``docs/lab/more-tuning.md``; options measured and
removed are listed in ``docs/lab/removed-options.md``.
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
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from more._validate import check_options, integer, is_number, positive, seed_generator, unknown_name
from more.baselines.bobyqa import BOBYQA
from more.baselines.cma import CMAES
from more.baselines.lq_cmaes import lq_cmaes
from more.baselines.nes import SNES, XNES
from more.baselines.ngopt import NGOpt
from more.baselines.pibb import PIBB
from more.baselines.power import PoWER
from more.baselines.random_search import RandomSearch
from more.baselines.reps import REPS
from more.baselines.turbo import TuRBO
from more.blr import BLR, default_projection_dim
from more.core import MORE
from more.features import n_features
from more.kf import KF
from more.lowrank import DEFAULT_RANK, rank_for
from more.ls import LS
from more.ls_structured import LSAuto, LSBlock, LSDiagonal, LSGrowing, LSLowRank
from more.preprocessing import Preprocessing
from more.restarts import Restarts
from more.rls import RLS
from more.rls_auto import RLSAuto
from more.rls_structured import RLSBlock, RLSDiagonal, RLSLowRank
from more.sampling import default_samples
from more.schedules import PathSchedule
from more.split import SplitUpdate
from more.structured import DEFAULT_BLOCK, BlockStructure


class Optimizer(Protocol):
    """The contract every optimiser keeps (maximises)."""

    def ask(self) -> np.ndarray: ...
    def tell(self, X: np.ndarray, returns: np.ndarray) -> None: ...
    def stop(self) -> str | None: ...
    @property
    def mean(self) -> np.ndarray: ...
    @property
    def cov(self) -> np.ndarray: ...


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
    ``defaults``: the departures of this name from its parts' signature defaults, for a
    dimension (``{}`` for most); ``types``: option -> kind as in :data:`KINDS` (options not
    listed are not checked); ``signature_defaults``: option -> the default its signature
    gives (for :func:`describe`); ``requires``: the module an optional extra provides
    (``ngopt``: nevergrad), for :func:`is_available`; ``takes_budget``: ``build`` gets the
    run's budget as ``budget``; ``cost``: rough seconds per episode relative to CMA-ES's,
    for a sweep's scheduling only (:func:`optimizer_cost`).
    """

    name: str
    description: str
    options: tuple[str, ...] | None
    defaults: Callable[[int], dict[str, Any]]
    build: Callable[..., Optimizer]
    types: Mapping[str, str] | None = None
    requires: str | None = None
    takes_budget: bool = False
    signature_defaults: Mapping[str, Any] = field(default_factory=dict)
    cost: float = 1.0


# -- option types -------------------------------------------------------------------------
KINDS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "int": (lambda v: is_number(v) and float(v).is_integer(), "an integer"),
    "float": (is_number, "a number"),
    "bool": (lambda v: isinstance(v, (bool, np.bool_)), "a bool (true or false)"),
    "str": (lambda v: isinstance(v, str), "a string"),
    "bounds": (
        lambda v: is_number(v)
        or (isinstance(v, (list, tuple, np.ndarray)) and all(is_number(x) for x in v)),
        "a number or a list of numbers",
    ),
}
"""The kinds of option values, read from annotations (:func:`kind_of`): ``int``, ``float``,
``bool``, ``str`` or ``bounds`` (a number or a list of numbers); ``?`` also allows None.
An int is a float; an integral float is an int (as :func:`more._validate.integer` takes
it); a bool is neither."""


def check_option_type(owner: str, key: str, value: Any, kind: str) -> None:
    """Refuse ``value`` unless it is of ``kind`` (see :data:`KINDS`)."""
    base, nullable = kind.rstrip("?"), kind.endswith("?")
    if nullable and value is None:
        return
    accepts, expected = KINDS[base]
    if not accepts(value):
        raise ValueError(
            f"option {key!r} of {owner}: expected {expected}{' or None' if nullable else ''}, "
            f"got {value!r} ({type(value).__name__})"
        )


def kind_of(hint: Any) -> str | None:
    """The :data:`KINDS` kind of a simple annotation (int, float, bool, str, a number or a
    list of numbers, each ``| None``); None for anything else (left unchecked)."""
    args = typing.get_args(hint)
    nullable = type(None) in args
    rest = [a for a in args if a is not type(None)] if args else [hint]
    if len(rest) == 2 and set(rest) == {float, list[float]}:
        return "bounds" + ("?" if nullable else "")
    if len(rest) != 1 or (args and not nullable):
        return None
    kind = {int: "int", float: "float", bool: "bool", str: "str"}.get(rest[0])
    return None if kind is None else kind + ("?" if nullable else "")


# -- options from signatures --------------------------------------------------------------
_FACTORY_ARGS = ("dim", "mean", "sigma", "seed")
_KEYWORD = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)


def _hints(factory: Any) -> dict[str, Any]:
    try:
        return typing.get_type_hints(factory.__init__ if inspect.isclass(factory) else factory)
    except Exception:  # noqa: BLE001 - unresolvable annotations: leave the types unchecked
        return {}


def keyword_options(factory: Any, skip: tuple[str, ...] = ()) -> dict[str, inspect.Parameter]:
    """The options a factory's signature declares: its keyword parameters other than
    ``dim``, ``mean``, ``sigma``, ``seed`` and ``skip``."""
    params = inspect.signature(factory).parameters
    return {k: p for k, p in params.items()
            if p.kind in _KEYWORD and k not in _FACTORY_ARGS and k not in skip}


@dataclass(frozen=True)
class _Part:
    """One constructor an optimiser is built from, and the options it takes."""

    factory: Any
    skip: tuple[str, ...] = ()

    @property
    def params(self) -> dict[str, inspect.Parameter]:
        return keyword_options(self.factory, self.skip)

    def take(self, opts: dict[str, Any]) -> dict[str, Any]:
        """Pop this part's options from ``opts``."""
        return {k: opts.pop(k) for k in list(opts) if k in self.params}


def _composed(
    name: str,
    description: str,
    parts: tuple[_Part, ...],
    build: Callable[..., Optimizer],
    defaults: Callable[[int], dict[str, Any]] | None = None,
    requires: str | None = None,
    cost: float = 1.0,
) -> OptimizerSpec:
    """A spec whose options, types and defaults are those of ``parts``' signatures."""
    params: dict[str, inspect.Parameter] = {}
    types: dict[str, str] = {}
    for part in parts:
        hints = _hints(part.factory)
        for k, p in part.params.items():
            if k in params:
                raise ValueError(f"optimiser {name!r}: option {k!r} declared twice")
            params[k] = p
            if (kind := kind_of(hints.get(k))) is not None:
                types[k] = kind
    return OptimizerSpec(
        name, description, tuple(params), defaults or (lambda d: {}), build,
        types=types, requires=requires, takes_budget="budget" in params,
        signature_defaults={k: p.default for k, p in params.items()
                            if p.default is not inspect.Parameter.empty},
        cost=cost,
    )  # fmt: skip


def restartable(
    name: str, description: str, cls: Any, *, growth: bool = True,
    defaults: Callable[[int], dict[str, Any]] | None = None, cost: float = 1.0,
) -> OptimizerSpec:
    """``cls`` (with ``converged``/``restarted``) in the restart wrapper: the options of
    both (``restart_growth`` left out where the search does not grow, ``growth=False``)."""
    inner = _Part(cls)
    outer = _Part(Restarts, ("search",) + (() if growth else ("restart_growth",)))

    def build(dim: int, mean: Any, sigma: float, seed: Any, **opts: Any) -> Optimizer:
        search = cls(dim, mean, sigma, seed, **inner.take(opts))
        return Restarts(search, **outer.take(opts))

    return _composed(name, description, (inner, outer), build, defaults, cost=cost)


def plain(name: str, description: str, cls: Any, **kw: Any) -> OptimizerSpec:
    """``cls`` as it is: its keyword parameters are its options."""
    part = _Part(cls)

    def build(dim: int, mean: Any, sigma: float, seed: Any, **opts: Any) -> Optimizer:
        return cls(dim, mean, sigma, seed, **opts)

    return _composed(name, description, (part,), build, **kw)


def more_variant(
    name: str, description: str, surrogate: type,
    defaults: Callable[[int], dict[str, Any]] | None = None, *, step: type = PathSchedule,
) -> OptimizerSpec:
    """MORE with a ``surrogate`` class, the path schedule and IPOP restarts (module doc).

    ``step``: the class of the core's ``schedule``, :class:`~more.schedules.PathSchedule`
    (MORE's joint update) or :class:`~more.split.SplitUpdate` (CAS-MORE's split update).

    The surrogate gets a :class:`~more.preprocessing.Preprocessing` first; where it takes
    a ``seed`` (BLR's projections) it gets its own generator, derived from the one seed.
    ``defaults``: this variant's departures from the signatures, plus the restart growth of
    every MORE variant (:data:`MORE_RESTART_GROWTH`).
    """
    core = _Part(MORE, ("surrogate", "schedule"))
    schedule, pre = _Part(step), _Part(Preprocessing)
    model = _Part(surrogate, ("preprocessing",))
    restarts = _Part(Restarts, ("search",))
    own_seed = "seed" in inspect.signature(surrogate).parameters

    def build(dim: int, mean: Any, sigma: float, seed: Any, **opts: Any) -> Optimizer:
        sur = model.take(opts)
        if own_seed:  # the projections get their own stream, derived from the one seed
            child = None if seed is None else np.random.SeedSequence(seed).spawn(1)[0]
            sur["seed"] = None if child is None else np.random.default_rng(child)
        search = MORE(
            dim, mean, sigma, seed, surrogate=surrogate(Preprocessing(**pre.take(opts)), **sur),
            schedule=step(**schedule.take(opts)), **core.take(opts),
        )  # fmt: skip
        return Restarts(search, **restarts.take(opts))

    def variant_defaults(d: int) -> dict[str, Any]:
        return {"restart_growth": MORE_RESTART_GROWTH, **(defaults(d) if defaults else {})}

    return _composed(name, description, (core, schedule, pre, model, restarts), build,
                     variant_defaults, cost=MORE_COST)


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
"""KL bound of ``more-rls`` and ``more-kf`` (MORE's default is 0.5): at 0.5 via-point runs
stalled; 0.3 is the smallest bound tried that kept Rosenbrock within 3 %
(``docs/lab/more-tuning.md``)."""


def recursive_samples(d: int) -> int:
    """``max(4, ceil(d / 2))``: the recursive surrogates keep what earlier samples taught them."""
    return max(4, math.ceil(d / 2))


def _rls(d: int) -> dict[str, Any]:
    """more-rls: a small batch, a pool of five batches, the smaller KL bound."""
    n = recursive_samples(d)
    return {"samples": n, "pool_size": 5 * n, "epsilon": RECURSIVE_EPSILON}


def _ls(d: int) -> dict[str, Any]:
    """more-ls: a pool of 1.5 times the features ``D`` the fit needs at least."""
    return {"pool_size": math.ceil(1.5 * n_features(d))}


def _blr(d: int) -> dict[str, Any]:
    """more-blr: at least ten batches in the pool (``docs/lab/more-tuning.md``)."""
    return {"pool_size": max(math.ceil(1.5 * n_features(d)), 10 * default_samples(d))}


def _blr_published(d: int) -> dict[str, Any]:
    """more-blr's pool with the published surrogate: ``p = ceil(d / 3)`` dimensions in 30
    random projections, weighted by their evidence (Abdolmaleki et al. 2015, sec. 3.3).
    Kept beside more-blr so that a leaderboard can show the published method and the
    departure; on Rosenbrock it did not reach ``f < 1e-8`` within the budgets."""
    return {**_blr(d), "projection_dim": default_projection_dim(d), "n_projections": 30}


def _kf(d: int) -> dict[str, Any]:
    """more-kf: more-rls's batch and KL bound, no pool (it holds only the current batch,
    which supplies the reward normalisation; every sample enters the filter once)."""
    n = recursive_samples(d)
    return {"samples": n, "pool_size": n, "epsilon": RECURSIVE_EPSILON}


def _kf_noise(d: int) -> dict[str, Any]:
    """more-kf-noise, the variant for noisy objectives: the measurement noise learned
    (forgetting 0.99), and the mean not evaluated: a candidate at the mean informs only the
    model's constant, and the learned-noise filter, which has no pool to make up for it,
    then failed on viapoint-noisy far more often (``docs/lab/more-tuning.md``)."""
    return {**_kf(d), "noise_forgetting": 0.99, "evaluate_mean": False}


def _structured_pool(d: int, block: int) -> dict[str, Any]:
    """more-ls-diag / -block: like more-ls, a pool of 1.5 times the features ``D`` of the
    structure (for the default block size; another ``block_size`` may need a ``pool_size``)."""
    return {"pool_size": math.ceil(1.5 * BlockStructure(d, block).n_features)}


def _lowrank_pool(d: int) -> dict[str, Any]:
    """more-ls-lowrank: like more-ls, a pool of 1.5 times its features ``D = 1 + 2 d + k (k
    + 1) / 2`` (for the default rank; another ``rank`` may need a ``pool_size``)."""
    k = rank_for(DEFAULT_RANK, d)
    return {"pool_size": math.ceil(1.5 * (1 + 2 * d + k * (k + 1) // 2))}


def _default_block(d: int) -> int:
    b = min(DEFAULT_BLOCK, d)
    return b if d % b == 0 else d


def _cas_more(d: int) -> dict[str, Any]:
    """cas-more: the authors' pool, ``max(ceil(1.5 D_full), 8 (d + 1))`` samples, and the
    ``"robust"`` reward transform, the nearest of this package's to their standardisation
    with outliers clipped; their KL bound of the mean is the core's default 0.5."""
    return {"pool_size": max(math.ceil(1.5 * n_features(d)), 8 * (d + 1)),
            "reward_transform": "robust"}


AUTO_POOL_CAP = 1000
"""The largest pool of more-ls-auto's default: its fits cost ``O(n D^2)`` per model."""


def _ls_auto(d: int) -> dict[str, Any]:
    """more-ls-auto: the pool of more-ls (1.5 D of the full quadratic), at most
    :data:`AUTO_POOL_CAP` samples (the full model is then off the ladder: d >= 32)."""
    return {"pool_size": min(math.ceil(1.5 * n_features(d)), AUTO_POOL_CAP)}


OPTIMIZERS: dict[str, OptimizerSpec] = {
    spec.name: spec
    for spec in (
        more_variant("more-rls", "MORE with the recursive least-squares (Kalman) surrogate, "
                     "thesis Alg. 2", RLS, _rls),
        more_variant("more-ls", "MORE with a ridge-regression surrogate on the sample pool",
                     LS, _ls),
        more_variant("more-blr", "original MORE: Bayesian regression in random projections",
                     BLR, _blr),
        more_variant("more-blr-published", "more-blr with the surrogate as published "
                     "(Abdolmaleki et al. 2015): 30 random projections to p = ceil(d/3), "
                     "averaged by their evidence", BLR, _blr_published),
        more_variant("more-kf", "MORE with a pool-free Kalman-filter surrogate and "
                     "prediction step (thesis 6.2)", KF, _kf),
        more_variant("more-kf-noise", "more-kf with the measurement noise learned online "
                     "(variational Bayes)", KF, _kf_noise),
        more_variant("more-ls-diag", "more-ls on a diagonal quadratic (D = 1 + 2d)", LSDiagonal,
                     lambda d: _structured_pool(d, 1)),
        more_variant("more-ls-block", "more-ls on a block-diagonal quadratic by joint "
                     "(blocks of block_size weights)", LSBlock,
                     lambda d: _structured_pool(d, _default_block(d))),
        more_variant("more-ls-auto", "MORE with ridge regression whose model (linear, diagonal, "
                     "block, full) and ridge are chosen by leave-one-out error at every fit",
                     LSAuto, _ls_auto),
        more_variant("more-rls-diag", "more-rls on a diagonal quadratic (D = 1 + 2d)",
                     RLSDiagonal, _rls),
        more_variant("more-rls-block", "more-rls on a block-diagonal quadratic by joint "
                     "(blocks of block_size weights)", RLSBlock, _rls),
        more_variant("more-ls-lowrank", "more-ls on a low-rank-plus-diagonal quadratic "
                     "(rank principal Hessian directions)", LSLowRank, _lowrank_pool),
        more_variant("more-rls-lowrank", "more-rls on a low-rank-plus-diagonal quadratic "
                     "(rank principal Hessian directions)", RLSLowRank, _rls),
        more_variant("more-rls-auto", "more-rls on a ladder (diagonal, block, full while it has "
                     "at most 400 coefficients), the model of the level whose predictions of the "
                     "new batches erred least", RLSAuto, _rls),
        more_variant("cas-more", "CAS-MORE (Hüttenrauch and Neumann 2024): mean and covariance "
                     "updated apart, step size by an evolution path, the model grown linear, "
                     "diagonal, full with the pool", LSGrowing, _cas_more, step=SplitUpdate),
        restartable("cmaes", "CMA-ES (cmaes.CMA) with IPOP restarts", CMAES),
        restartable("lq-cmaes", "lq-CMA-ES (Hansen 2019, pycma): CMA-ES with a "
                    "linear-quadratic global surrogate, with IPOP restarts", lq_cmaes,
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
        replace(restartable("turbo", "TuRBO-1 (Eriksson et al. 2019): Bayesian optimisation "
                            "in a trust region on scikit-learn's GP (optional extra "
                            "reach-bench[bo]), restarted from a new design", TuRBO,
                            growth=False, cost=200.0), requires="sklearn"),
    )
}  # fmt: skip


def describe(name: str, dim: int) -> dict[str, Any]:
    """Every option of the built-in ``name`` with its default for ``dim`` (None: computed
    from the dimension or the initial distribution, as the class documents)."""
    spec = OPTIMIZERS[name]
    return {**spec.signature_defaults, **spec.defaults(dim)}


# -- plug-ins -----------------------------------------------------------------------------
def spec_from_factory(name: str, factory: Any) -> OptimizerSpec:
    """An :class:`OptimizerSpec` for a plug-in: an OptimizerSpec as it is, or a factory.

    The factory's keyword parameters other than ``dim``, ``mean``, ``sigma``, ``seed``
    and ``budget`` are its options (:func:`keyword_options`, as for the built-ins; any name
    where it takes ``**kwargs``); their annotations, where simple, give their types.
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
    options = tuple(keyword_options(factory, ("budget",))) if params else ()
    hints = _hints(factory)
    types = {k: kind for k in options if (kind := kind_of(hints.get(k))) is not None}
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


def optimizer_cost(name: str) -> float:
    """:attr:`OptimizerSpec.cost` of a built-in; 1 (CMA-ES's) for a plug-in."""
    spec = OPTIMIZERS.get(name)
    return 1.0 if spec is None else spec.cost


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
    types = spec.types or {}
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
    sigma = positive(sigma, "sigma")
    seed_generator(seed)  # a bad seed named as such, before any factory sees it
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
