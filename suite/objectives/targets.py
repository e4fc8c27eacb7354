"""The registry of targets: when does an episode count as reaching the task's target.

=================  =======================================================================
objective          target (what ``solved`` means)
=================  =======================================================================
reaching tasks     the tip within ``spec.success_tolerance`` (1 cm) of every waypoint at its
                   step, without collision: ``obj.evaluate``'s ``solved``
test functions     noise-free ``f(x) < 1e-8`` (``suite.objectives.testfunctions.TARGET_F``), also for
                   the ``-noisy`` variants: ``obj.evaluate``'s ``solved``
=================  =======================================================================
"""

from __future__ import annotations

from typing import Any

import numpy as np

from suite.objectives.testfunctions import TARGET_F as TEST_FUNCTION_TARGET


def is_reaching_task(task: str) -> bool:
    """Whether ``task`` is a reaching task (else a test function)."""
    from suite import tasks

    return task in tasks.TASKS


def describe_target(task: str) -> str:
    """One line saying what reaching the target of ``task`` means."""
    if is_reaching_task(task):
        from suite import tasks

        tol = tasks.TASKS[task].success_tolerance
        return f"tip within {tol * 100:g} cm of every waypoint, no collision"
    return f"noise-free f(x) < {TEST_FUNCTION_TARGET:g}"


def evaluate(obj: Any, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Returns ``(B,)`` and solved flags ``(B,)`` of a batch, by the objective's target."""
    returns, solved = obj.evaluate(thetas)
    return np.asarray(returns, dtype=np.float64), np.asarray(solved, dtype=bool)
