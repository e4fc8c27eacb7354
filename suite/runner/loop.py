"""The one ask/evaluate/tell loop: the runner, the benchmarks and the tests all use it.

>>> loop = iterate(opt, obj, budget=5000)
>>> for record in loop:             # one IterationRecord per iteration
...     print(record.episodes, record.error_so_far)
>>> loop.stop_reason, loop.hits, loop.best_theta

Each iteration: ``X = opt.ask()``; if ``X`` would take the run past its budget, stop
*before* evaluating it (``stop_reason = "budget"``: a run spends at most ``budget``
episodes, never a partial iteration); else ``obj.evaluate(X)`` (returns, target errors),
``opt.tell(X, returns)`` and yield the record; stop when ``opt.stop()`` gives a reason, the
budget is spent or, with ``stop_at_final_target``, every target of the ladder has been
reached (``stop_reason = "final target"``; COCO's rule: past its hardest target a run
adds nothing to the performance measures, only cost). The loop keeps what the run's
summary needs: the best return and its parameter vector, the smallest target error, and
the first episode reaching each target of the objective's ladder (:mod:`suite.objectives.targets`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from suite.objectives.targets import TargetLadder, first_hits
from suite.runner.records import IterationRecord


def distribution_stats(mean: np.ndarray, cov: np.ndarray) -> tuple[float, float, float]:
    """``(|mean|, sqrt(trace(cov) / dim), entropy)`` of the Gaussian ``N(mean, cov)``."""
    d = len(mean)
    sign, logdet = np.linalg.slogdet(cov)
    entropy = 0.5 * (d * math.log(2.0 * math.pi * math.e) + logdet) if sign > 0 else -math.inf
    sigma = math.sqrt(max(float(np.trace(cov)), 0.0) / d)
    return float(np.linalg.norm(mean)), sigma, float(entropy)


class RunLoop:
    """An iterable run of ``optimizer`` on ``objective``; see the module doc.

    Attributes (valid during and after the iteration):
        episodes: episodes evaluated so far.
        best_return, best_theta: the best episode so far (``-inf`` / None before any).
        best_error: the smallest target error so far.
        hits: ``{target: first episode reaching it, or None}`` over ``ladder``.
        stop_reason: ``"budget"``, ``"final target"`` or the optimiser's reason, once the
            loop ended.
        time_evaluate, time_optimizer: seconds in the objective / in ask, tell and stop.
        cpu_optimizer: CPU seconds of this process in ask, tell and stop (every thread,
            BLAS included: the optimiser's own cost).
        hit_times: ``{target: seconds since the loop started at the end of the iteration
            that first reached it, or None}``.
        final_return: mean return of the last iteration.
    """

    def __init__(self, optimizer: Any, objective: Any, budget: int,
                 ladder: TargetLadder | None = None,
                 clock: Callable[[], float] = time.perf_counter,
                 stop_at_final_target: bool = False) -> None:
        if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
            raise ValueError(f"budget: expected a positive integer (episodes), got {budget!r}")
        self.optimizer = optimizer
        self.objective = objective
        self.budget = int(budget)
        self.ladder = ladder if ladder is not None else objective.ladder
        self.clock = clock
        self.stop_at_final_target = bool(stop_at_final_target)
        self.episodes = 0
        self.iterations = 0
        self.best_return = -math.inf
        self.best_theta: np.ndarray | None = None
        self.best_error = math.inf
        self.final_return: float | None = None
        self.hits: dict[float, int | None] = {t: None for t in self.ladder.targets}
        self.hit_times: dict[float, float | None] = {t: None for t in self.ladder.targets}
        self.stop_reason: str | None = None
        self.time_evaluate = 0.0
        self.time_optimizer = 0.0
        self.cpu_optimizer = 0.0

    @property
    def solved_at(self) -> int | None:
        """First episode that reached the ladder's headline target."""
        return self.hits[self.ladder.headline]

    def __iter__(self) -> Iterator[IterationRecord]:
        clock, cpu, opt = self.clock, time.process_time, self.optimizer
        t_start = clock()
        while True:
            t0, c0 = clock(), cpu()
            X = opt.ask()
            t1, c1 = clock(), cpu()
            self.time_optimizer += t1 - t0
            self.cpu_optimizer += c1 - c0
            if self.episodes + len(X) > self.budget:
                self.stop_reason = "budget"
                return
            result = self.objective.evaluate(X)
            t2, c2 = clock(), cpu()
            returns = np.asarray(result.returns, dtype=np.float64)
            errors = np.asarray(result.errors, dtype=np.float64)
            opt.tell(X, returns)
            t3 = clock()
            self.cpu_optimizer += cpu() - c2
            self.time_evaluate += t2 - t1
            self.time_optimizer += t3 - t2
            self._book(X, returns, errors)
            mean_norm, sigma, entropy = distribution_stats(np.asarray(opt.mean),
                                                           np.asarray(opt.cov))
            now = clock() - t_start
            for target, hit in self.hits.items():
                if hit is not None and self.hit_times[target] is None:
                    self.hit_times[target] = now
            yield IterationRecord(
                iteration=self.iterations, episodes=self.episodes,
                best_return=float(returns.max()), mean_return=float(returns.mean()),
                best_so_far=self.best_return, error=float(errors.min()),
                error_episode=self.episodes - len(X) + int(np.argmin(errors)) + 1,
                error_so_far=self.best_error, mean_norm=mean_norm, sigma=sigma,
                entropy=entropy, wall_time=now,
            )
            self.iterations += 1
            if self.stop_at_final_target and self.hits[self.ladder.targets[-1]] is not None:
                self.stop_reason = "final target"
                return
            t4, c4 = clock(), cpu()
            reason = opt.stop()
            self.time_optimizer += clock() - t4
            self.cpu_optimizer += cpu() - c4
            if reason:
                self.stop_reason = str(reason)
                return
            if self.episodes >= self.budget:
                self.stop_reason = "budget"
                return

    def _book(self, X: np.ndarray, returns: np.ndarray, errors: np.ndarray) -> None:
        i = int(np.argmax(returns))
        if returns[i] > self.best_return:
            self.best_return, self.best_theta = float(returns[i]), np.array(X[i], np.float64)
        self.best_error = min(self.best_error, float(errors.min()))
        for target, hit in zip(self.ladder.targets, first_hits(errors, self.ladder,
                                                              self.episodes), strict=True):
            if self.hits[target] is None:
                self.hits[target] = hit
        self.episodes += len(X)
        self.final_return = float(returns.mean())


def iterate(optimizer: Any, objective: Any, budget: int,
            ladder: TargetLadder | None = None, *,
            stop_at_final_target: bool = False) -> RunLoop:
    """The run of ``optimizer`` on ``objective`` within ``budget`` episodes, as an iterable
    of :class:`~suite.runner.records.IterationRecord` (see :class:`RunLoop`)."""
    return RunLoop(optimizer, objective, budget, ladder,
                   stop_at_final_target=stop_at_final_target)


__all__ = ["RunLoop", "distribution_stats", "iterate"]
