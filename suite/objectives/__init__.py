"""Objectives: every task and test function behind one interface.

>>> import suite
>>> obj = suite.objective("viapoint")          # or "rosenbrock-15", "sphere-10-noisy", ...
>>> obj.dim, obj.initial_mean, obj.initial_sigma
>>> returns = obj(thetas)                     # (B, dim) -> (B,), higher is better
>>> ev = obj.evaluate(thetas)                # ev.returns, ev.errors (target error), ev.solved
>>> obj.ladder                                # its targets, easy to final; also ladder(name)
>>> ep = obj.episode(theta)                   # reaching tasks only: the whole episode
"""

from __future__ import annotations

import difflib

from suite import tasks
from suite.errors import ReachError, seed_value
from suite.objectives import testfunctions
from suite.objectives.episode import Episode
from suite.objectives.evaluation import Evaluation
from suite.objectives.reaching import UNSTABLE_RETURN, ReachingObjective
from suite.objectives.targets import TargetLadder, reaching_ladder


def objective_names() -> list[str]:
    """Names accepted by :func:`objective` (test functions as ``<function>-<dim>[-noisy]``)."""
    return list(tasks.TASKS) + [f"{n}-<dim>[-noisy]" for n in testfunctions.FUNCTIONS]


def ladder(name: str) -> TargetLadder:
    """The target ladder of objective ``name`` (without building a reaching objective).

    Reaching tasks: :func:`~suite.objectives.targets.reaching_ladder` of the task; test
    functions: :data:`~suite.objectives.testfunctions.LADDER`. Unknown names raise a
    ValueError with close matches.
    """
    if name in tasks.TASKS:
        return reaching_ladder(tasks.get_spec(name))
    objective(name)  # validates the name (close matches); a test function is cheap to make
    return testfunctions.LADDER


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
    seed = seed_value(seed)
    check_name(name)
    if name in tasks.TASKS:
        return ReachingObjective(name, seed=seed, instance=instance, **options)
    if options:
        raise ReachError(
            f"options: test function {name!r} takes no options, got {sorted(options)}"
        )
    return testfunctions.make_test_function(name, seed=seed, instance=instance)


def check_name(name: str) -> None:
    """Refuse a name that :func:`objective` does not know, as it would, without building
    anything (the driver of a sweep checks its tasks this way, before any worker starts)."""
    if isinstance(name, str) and name in tasks.TASKS:
        return
    base = name.split("-")[0] if isinstance(name, str) else ""
    if base in testfunctions.FUNCTIONS:
        testfunctions.parse_name(name)
        return
    candidates = list(tasks.TASKS) + [
        name.replace(base, fn, 1) if base else fn for fn in testfunctions.FUNCTIONS
    ]
    close = difflib.get_close_matches(str(name), candidates, n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    raise ReachError(f"unknown objective {name!r}{hint} (known: {', '.join(objective_names())})")


__all__ = ["Episode", "Evaluation", "ReachingObjective", "TargetLadder", "UNSTABLE_RETURN",
           "check_name", "ladder", "objective", "objective_names"]
