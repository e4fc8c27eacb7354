"""One run, start to end, in the process that executes it (a worker or Ray task).

The loop: ``X = opt.ask()``; if ``X`` would take the run past its budget, stop *before*
evaluating it (``stop_reason = "budget"``: the run spends at most ``budget`` episodes,
never a partial iteration); else ``returns, solved = evaluate(X)``, ``opt.tell(X,
returns)``, record the iteration; stop when ``opt.stop()`` gives a reason. A budget
smaller than the first iteration is refused before a sweep starts
(:func:`first_iteration_size`).

Records stream to an optional ``sink`` (anything with ``put``) in batches, at most every
:data:`FLUSH_SECONDS`, so the driver can store and show progress while the run goes on;
the returned :class:`RunResult` has every record, so nothing depends on the stream.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from suite.objectives import targets
from suite.runner.spec import RunSpec, derive_seeds
from suite.runner.store import IterationRecord, RunKey, RunSummary

FLUSH_SECONDS = 0.5


@dataclass
class RunResult:
    """What a run returns to the driver: its key, every iteration and its summary."""

    key: RunKey
    records: list[IterationRecord] = field(default_factory=list)
    summary: RunSummary | None = None


def _preload() -> None:
    """Import the objectives and optimisers, so that a run's clock does not count imports."""
    import more  # noqa: F401
    import suite.objectives  # noqa: F401


def build_objective(task: str, seed: int | None) -> Any:
    """The objective of ``task``; reaching tasks on one rollout thread (one core per worker)."""
    import suite

    if targets.is_reaching_task(task):
        return suite.objective(task, seed=seed, nthread=1)
    return suite.objective(task, seed=seed)


def build_optimizer(spec: RunSpec, obj: Any, seed: int | None) -> Any:
    """The optimiser of ``spec`` for objective ``obj``."""
    from more import make_optimizer

    return make_optimizer(spec.optimizer, dim=int(obj.dim), mean=np.asarray(obj.initial_mean),
                          sigma=float(obj.initial_sigma), seed=seed, **spec.options)


def first_iteration_size(spec: RunSpec, obj: Any) -> int:
    """Episodes of the first iteration of ``spec`` on ``obj`` (asks a throw-away optimiser)."""
    return int(len(build_optimizer(spec, obj, 0).ask()))


def distribution_stats(mean: np.ndarray, cov: np.ndarray) -> tuple[float, float, float]:
    """``(|mean|, sqrt(trace(cov) / dim), entropy)`` of the Gaussian ``N(mean, cov)``."""
    d = len(mean)
    sign, logdet = np.linalg.slogdet(cov)
    entropy = 0.5 * (d * math.log(2.0 * math.pi * math.e) + logdet) if sign > 0 else -math.inf
    sigma = math.sqrt(max(float(np.trace(cov)), 0.0) / d)
    return float(np.linalg.norm(mean)), sigma, float(entropy)


def execute_run(spec: RunSpec, sink: Any = None, token: Any = None) -> RunResult:
    """Run ``spec`` to its end; failures become a ``failed`` summary with the error text.

    Args:
        spec: the run.
        sink: optional queue; gets ``(token, [IterationRecord, ...])`` batches while the run
            goes on.
        token: what identifies the run in the driver (its run id).
    """
    result = RunResult(spec.key)
    _preload()
    clock = time.perf_counter
    t_start = clock()
    t_eval = t_opt = 0.0
    pending: list[IterationRecord] = []
    last_flush = t_start
    episodes = 0
    best, best_theta, solved_at, final = -math.inf, None, None, None
    obj = None
    summary = RunSummary(status="finished")
    try:
        objective_seed, optimizer_seed = derive_seeds(spec.seed)
        obj = build_objective(spec.task, objective_seed)
        opt = build_optimizer(spec, obj, optimizer_seed)
        summary.dim = int(obj.dim)
        iteration = 0
        while True:
            t0 = clock()
            X = opt.ask()
            t1 = clock()
            t_opt += t1 - t0
            if episodes + len(X) > spec.budget:
                summary.stop_reason = "budget"
                break
            returns, solved = targets.evaluate(obj, X)
            t2 = clock()
            opt.tell(X, returns)
            t3 = clock()
            t_eval += t2 - t1
            t_opt += t3 - t2
            i = int(np.argmax(returns))
            if returns[i] > best:
                best, best_theta = float(returns[i]), np.array(X[i], dtype=np.float64)
            if solved_at is None and solved.any():
                solved_at = episodes + int(np.argmax(solved)) + 1
            episodes += len(X)
            final = float(np.mean(returns))
            mean_norm, sigma, entropy = distribution_stats(np.asarray(opt.mean),
                                                           np.asarray(opt.cov))
            record = IterationRecord(
                iteration=iteration, episodes=episodes, best_return=float(returns[i]),
                mean_return=final, best_so_far=best, solved_at=solved_at, mean_norm=mean_norm,
                sigma=sigma, entropy=entropy, wall_time=clock() - t_start,
            )
            result.records.append(record)
            pending.append(record)
            iteration += 1
            if sink is not None and clock() - last_flush >= FLUSH_SECONDS:
                sink.put((token, pending))
                pending, last_flush = [], clock()
            t4 = clock()
            reason = opt.stop()
            t_opt += clock() - t4
            if reason:
                summary.stop_reason = str(reason)
                break
            if episodes >= spec.budget:
                summary.stop_reason = "budget"
                break
    except Exception as exc:  # noqa: BLE001 - a failed run is a result, the sweep goes on
        summary.status = "failed"
        summary.error = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    finally:
        if obj is not None and hasattr(obj, "close"):
            obj.close()
    if sink is not None and pending:
        sink.put((token, pending))
    summary.episodes = episodes
    summary.iterations = len(result.records)
    summary.best_return = None if best_theta is None else best
    summary.best_theta = best_theta
    summary.final_return = final
    summary.solved_at = solved_at
    summary.time_total = clock() - t_start
    summary.time_evaluate = t_eval
    summary.time_optimizer = t_opt
    summary.ended = time.time()
    result.summary = summary
    return result
