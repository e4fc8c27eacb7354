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
  parameters of ``MORE``, :class:`more.updates.schedules.PathSchedule`,
  :class:`more.preprocessing.Preprocessing`, the surrogate and ``Restarts``, with their
  defaults; what a variant departs from them with (a dimension-scaled batch, a smaller KL
  bound) it declares where it is registered, in :data:`OPTIMIZERS`, with the reason.

:func:`describe` gives the options and defaults of every name. Adding an optimiser is one
module and one entry here; adding a surrogate is a :class:`more.surrogate.Surrogate`
subclass and one :func:`more_variant` line.

Besides these names, ``make_optimizer`` takes plug-ins (:mod:`more.registry.plugins`): a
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

import importlib.metadata
import importlib.util
from collections.abc import Mapping
from typing import Any

import numpy as np

from more._validate import check_options, integer, positive, seed_generator, unknown_name
from more.registry.options import (
    KINDS,
    RESERVED_OPTIONS,
    Optimizer,
    OptimizerSpec,
    check_option_type,
    keyword_options,
    kind_of,
    plain,
    restartable,
)
from more.registry.plugins import ENTRY_POINT_GROUP, entry_points, load_factory, spec_from_factory
from more.registry.table import (
    LARGE_DIM_EPSILON,
    MORE_COST,
    MORE_RESTART_GROWTH,
    OPTIMIZERS,
    RECURSIVE_EPSILON,
    describe,
    more_variant,
    recursive_epsilon,
    recursive_gamma,
    recursive_prior_curvature,
    recursive_samples,
)

__all__ = [
    "ENTRY_POINT_GROUP", "KINDS", "LARGE_DIM_EPSILON", "MORE_COST", "MORE_RESTART_GROWTH",
    "OPTIMIZERS", "RECURSIVE_EPSILON", "RESERVED_OPTIONS", "Optimizer", "OptimizerSpec",
    "check_contract", "check_option_type", "check_optimizer", "describe", "is_available",
    "keyword_options", "kind_of", "make_optimizer", "more_variant", "optimizer_cost",
    "optimizer_names", "plain", "plugin_entry_points", "recursive_epsilon", "recursive_gamma",
    "recursive_prior_curvature", "recursive_samples", "resolve", "restartable",
    "spec_from_factory",
]  # fmt: skip


def plugin_entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    """Installed plug-ins: the entry points of :data:`ENTRY_POINT_GROUP` by name, built-in
    names left out (a built-in name wins)."""
    return {n: ep for n, ep in entry_points().items() if n not in OPTIMIZERS}


def resolve(name: str) -> OptimizerSpec:
    """The spec of a built-in, a ``module:factory`` plug-in or an entry point ``name``."""
    if not isinstance(name, str):
        raise ValueError(f"optimiser: expected a name, got {name!r} ({type(name).__name__})")
    if name in OPTIMIZERS:
        return OPTIMIZERS[name]
    if ":" in name:
        return spec_from_factory(name, load_factory(name))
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
