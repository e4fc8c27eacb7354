"""Option kinds and specs composed from signatures: what every optimiser's options are.

An :class:`OptimizerSpec` is a registered optimiser: its factory, its option names (read from
the keyword parameters of the parts it is built from, :func:`keyword_options`), their kinds
(read from the annotations, :data:`KINDS`) and its departures from the signatures' defaults.
:func:`restartable` and :func:`plain` are the two forms of a baseline row (the class in the
restart wrapper, or as it is); :func:`more.registry.table.more_variant` the MORE form.
"""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from more._validate import is_number
from more.restarts import Restarts


class Optimizer(Protocol):
    """The contract every optimiser keeps (maximises)."""

    def ask(self) -> np.ndarray:
        """The candidates of this iteration: an ``(n, dim)`` float64 array."""

    def tell(self, X: np.ndarray, returns: np.ndarray) -> None:
        """Update on the asked ``X`` and their ``(n,)`` returns (higher is better)."""

    def stop(self) -> str | None:
        """Why the search should stop (converged, diverged, ...), or None."""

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
    for a sweep's scheduling only (:func:`optimizer_cost`); ``unaffordable``: dimension ->
    why a run there costs more than a benchmark's reference build affords (hours to days
    on 2 cores): the reference roster leaves those cells out
    (:func:`suite.runner.reference.skip_reason`).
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
    unaffordable: Mapping[int, str] = field(default_factory=dict)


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
    requires: str | None = None,
) -> OptimizerSpec:
    """``cls`` (with ``converged``/``restarted``) in the restart wrapper: the options of
    both (``restart_growth`` left out where the search does not grow, ``growth=False``);
    ``requires``: the module of an optional extra it needs."""
    inner = _Part(cls)
    outer = _Part(Restarts, ("search",) + (() if growth else ("restart_growth",)))

    def build(dim: int, mean: Any, sigma: float, seed: Any, **opts: Any) -> Optimizer:
        search = cls(dim, mean, sigma, seed, **inner.take(opts))
        return Restarts(search, **outer.take(opts))

    return _composed(name, description, (inner, outer), build, defaults, cost=cost,
                     requires=requires)


def plain(name: str, description: str, cls: Any, **kw: Any) -> OptimizerSpec:
    """``cls`` as it is: its keyword parameters are its options."""
    part = _Part(cls)

    def build(dim: int, mean: Any, sigma: float, seed: Any, **opts: Any) -> Optimizer:
        return cls(dim, mean, sigma, seed, **opts)

    return _composed(name, description, (part,), build, **kw)
