"""Plug-in optimisers: ``"module:factory"`` strings and installed entry points.

A plug-in is a factory called as ``factory(dim=..., mean=..., sigma=..., seed=..., **options)``
(or an :class:`~more.registry.options.OptimizerSpec`); its option names come from its
signature (:func:`spec_from_factory`, the same reading as the built-ins'), their types
from its annotations.  A built-in name wins over an entry point of the same name.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.metadata
import inspect
from typing import Any

from more.registry.options import (
    _FACTORY_ARGS,
    Optimizer,
    OptimizerSpec,
    _hints,
    keyword_options,
    kind_of,
)

ENTRY_POINT_GROUP = "reach_bench.optimizers"
"""The entry-point group of installed plug-in optimisers (``importlib.metadata``)."""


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


def load_factory(name: str) -> Any:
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


def entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    """Installed plug-ins: the entry points of :data:`ENTRY_POINT_GROUP` by name (a built-in
    name among them is left out by :func:`more.registry.plugin_entry_points`)."""
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}
