"""Objectives: every task and test function behind one interface.

>>> import suite
>>> obj = suite.objective("viapoint")          # or "rosenbrock-15", "sphere-10-noisy", ...
>>> obj.dim, obj.initial_mean, obj.initial_sigma
>>> returns = obj(thetas)                     # (B, dim) -> (B,), higher is better
>>> returns, solved = obj.evaluate(thetas)    # solved: the objective's target is reached
>>> ep = obj.episode(theta)                   # reaching tasks only: the whole episode
"""

from __future__ import annotations

import difflib

from suite import tasks
from suite.errors import ReachError
from suite.objectives import testfunctions
from suite.objectives.episode import Episode
from suite.objectives.reaching import UNSTABLE_RETURN, ReachingObjective


def objective_names() -> list[str]:
    """Names accepted by :func:`objective` (test functions as ``<function>-<dim>[-noisy]``)."""
    return list(tasks.TASKS) + [f"{n}-<dim>[-noisy]" for n in testfunctions.FUNCTIONS]


def objective(name: str, seed: int | None = None, instance: int = 1, **options):
    """The objective called ``name``: a reaching task or a test function.

    Args:
        name: a task (``viapoint``, ``hole``, ``viapoint-noisy``) or a test function with its
            dimension (``rosenbrock-15``, ``sphere-10-noisy``).
        seed: seeds the noise of noisy objectives.
        instance: the problem instance (1: the task as published; see
            :mod:`suite.tasks.instances` and, for test functions, :mod:`.testfunctions`).
        options: task options (``nthread``, ``learn_goal``, ``start``); test functions take none.
    """
    if name in tasks.TASKS:
        return ReachingObjective(name, seed=seed, instance=instance, **options)
    base = name.split("-")[0] if isinstance(name, str) else ""
    if base in testfunctions.FUNCTIONS:
        if options:
            raise ReachError(
                f"options: test function {name!r} takes no options, got {sorted(options)}"
            )
        return testfunctions.make_test_function(name, seed=seed, instance=instance)
    candidates = list(tasks.TASKS) + [
        name.replace(base, fn, 1) if base else fn for fn in testfunctions.FUNCTIONS
    ]
    close = difflib.get_close_matches(str(name), candidates, n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    raise ReachError(f"unknown objective {name!r}{hint} (known: {', '.join(objective_names())})")


__all__ = ["Episode", "ReachingObjective", "UNSTABLE_RETURN", "objective", "objective_names"]
