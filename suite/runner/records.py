"""The typed records a run produces: its key, one record per iteration, its summary.

These dataclasses are the single description of what is stored: the results store
builds its tables and SQL from their fields (:mod:`suite.runner.store`), and reads rows
back by column name into them.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np


def options_label(optimizer: str, options: dict[str, Any]) -> str:
    """``more-rls (epsilon=0.3)``: an optimiser's name with its non-default options."""
    if not options:
        return optimizer
    return f"{optimizer} ({', '.join(f'{k}={v}' for k, v in sorted(options.items()))})"


def source_label(optimizer: str, options: dict[str, Any], source: str = "") -> str:
    """``cmaes [ref v1] (samples=8)``: :func:`options_label` with the source of an
    archive's row (``ref v1``, a contributor's name) marked after the name."""
    return options_label(f"{optimizer} [{source}]" if source else optimizer, options)


def canonical_options(options: dict[str, Any] | None) -> str:
    """The canonical JSON of options (sorted keys, no spaces): part of a run's key."""
    return json.dumps(options or {}, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class RunKey:
    """What identifies a run.

    Attributes:
        task: the objective's name.
        instance: the problem instance of the task (:mod:`suite.tasks.instances`).
        optimizer: the optimiser's name (or ``module:factory``).
        options: canonical JSON of the optimiser options (:func:`canonical_options`).
        objective_options: canonical JSON of the objective options (``learn_goal`` ...).
        seed: the one seed of the run.
        budget: episodes the run may spend.
    """

    task: str
    optimizer: str
    options: str
    objective_options: str
    seed: int
    budget: int
    instance: int = 1

    @property
    def options_dict(self) -> dict[str, Any]:
        return json.loads(self.options)

    @property
    def objective_options_dict(self) -> dict[str, Any]:
        return json.loads(self.objective_options)

    @property
    def board(self) -> tuple[str, str, int]:
        """``(task, objective options, budget)``: runs compared on one leaderboard board."""
        return self.task, self.objective_options, self.budget

    @property
    def optimizer_label(self) -> str:
        """The optimiser with its non-default options (:func:`options_label`)."""
        return options_label(self.optimizer, self.options_dict)

    def label(self) -> str:
        """``task[objective options]/iK/optimizer[options]/seed N``, for progress and errors."""
        obj = "" if self.objective_options == "{}" else self.objective_options
        opts = "" if self.options == "{}" else self.options
        return f"{self.task}{obj}/i{self.instance}/{self.optimizer}{opts}/seed {self.seed}"

    def as_dict(self) -> dict[str, Any]:
        return {"task": self.task, "instance": self.instance, "optimizer": self.optimizer,
                "options": self.options, "objective_options": self.objective_options,
                "seed": self.seed, "budget": self.budget}


@dataclass(frozen=True)
class IterationRecord:
    """One iteration of a run.

    Attributes:
        iteration: 0-based index.
        episodes: episodes spent so far (this iteration included).
        best_return: best return of the iteration's episodes.
        mean_return: mean return of the iteration's episodes.
        best_so_far: best return of the run so far.
        error: smallest target error of the iteration (:mod:`suite.objectives.targets`).
        error_episode: the 1-based episode of the run that had ``error``.
        error_so_far: smallest target error of the run so far (``inf`` while none counted).
        mean_norm: ``|mean|`` of the search distribution after the update.
        sigma: ``sqrt(trace(cov) / dim)`` after the update.
        entropy: entropy of the Gaussian search distribution (nats) after the update.
        wall_time: seconds since the run started.
    """

    iteration: int
    episodes: int
    best_return: float
    mean_return: float
    best_so_far: float
    error: float
    error_episode: int
    error_so_far: float
    mean_norm: float
    sigma: float
    entropy: float
    wall_time: float


@dataclass
class RunSummary:
    """The end of a run.

    Attributes:
        status: ``finished`` or ``failed``.
        dim: the search space's dimension.
        episodes: episodes spent.
        iterations: iterations done.
        best_return: best return of any episode (None: none evaluated).
        final_return: mean return of the last iteration.
        best_error: smallest target error of any episode (``inf``: none counted).
        solved_at: 1-based episode that first reached the headline target (None: never).
        best_theta: the parameter vector of the best return.
        stop_reason: ``budget`` or the optimiser's ``stop()`` reason.
        error: text of the exception of a failed run.
        ended: Unix time of the end.
        time_total, time_evaluate, time_optimizer: seconds in the worker, in all, in the
            objective, in ``ask``/``tell``/``stop`` (the rest is the runner's overhead).
        cpu_optimizer: CPU seconds of the worker's process (all its threads: BLAS
            included) in ``ask``/``tell``/``stop``: the optimiser's own cost, COCO's timing
            experiment per episode when divided by ``episodes``.
        hits: ``{target: first episode reaching it or None}`` over the task's ladder.
        hit_times: ``{target: seconds since the run started when it was first reached}``
            (wall time at the end of the iteration that reached it).
    """

    status: str
    dim: int | None = None
    episodes: int = 0
    iterations: int = 0
    best_return: float | None = None
    final_return: float | None = None
    best_error: float | None = None
    solved_at: int | None = None
    best_theta: np.ndarray | None = None
    stop_reason: str | None = None
    error: str | None = None
    ended: float = field(default_factory=time.time)
    time_total: float | None = None
    time_evaluate: float | None = None
    time_optimizer: float | None = None
    cpu_optimizer: float | None = None
    hits: dict[float, int | None] = field(default_factory=dict)
    hit_times: dict[float, float | None] = field(default_factory=dict)


@dataclass(frozen=True)
class RunRow:
    """A run as read back from the store: its id, key, bookkeeping and summary; ``source``
    names the archive it came from on a merged store (``ref v1``, a contributor's name;
    :class:`suite.runner.reference.ReferenceStore`), empty for a results folder's own."""

    id: int
    key: RunKey
    status: str
    versions: dict[str, str]
    started: float | None
    summary: RunSummary
    source: str = ""

    @property
    def label(self) -> str:
        """The optimiser's name, its source and its non-default options (:func:`source_label`)."""
        return source_label(self.key.optimizer, self.key.options_dict, self.source)

    @property
    def finished(self) -> bool:
        return self.status == "finished"

    def spent_until(self, target: float) -> int:
        """Episodes this run spent until ``target`` (all it spent if never reached)."""
        hit = self.summary.hits.get(target)
        return int(hit) if hit is not None else int(self.summary.episodes or 0)

    def seconds_until(self, target: float) -> float:
        """Wall seconds this run spent until ``target`` (all of them if never reached)."""
        t = self.summary.hit_times.get(target)
        return float(t) if t is not None else float(self.summary.time_total or 0.0)

    @property
    def best_error(self) -> float:
        e = self.summary.best_error
        return math.inf if e is None else float(e)


__all__ = ["IterationRecord", "RunKey", "RunRow", "RunSummary", "canonical_options",
           "options_label"]


def best_per_task(rows: Iterable[RunRow]) -> dict[tuple[str, str], RunRow]:
    """The finished run with the best result for each ``(task, optimizer)``: the smallest
    target error (metres, or ``f - f*``: comparable across instances, where returns are
    not), ties broken by the best return."""
    best: dict[tuple[str, str], RunRow] = {}
    for row in rows:
        if not row.finished or row.summary.best_theta is None:
            continue
        k = (row.key.task, row.key.optimizer)
        rank = (row.best_error, -row.summary.best_return)
        if k not in best or rank < (best[k].best_error, -best[k].summary.best_return):
            best[k] = row
    return best
