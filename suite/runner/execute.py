"""One run, start to end, in the process that executes it (a worker or Ray task).

The run is :func:`suite.runner.loop.iterate` over the spec's optimiser and objective,
both seeded from the run's one seed (:func:`~suite.runner.spec.derive_seeds`). A budget
smaller than the first iteration is refused before a sweep starts: :func:`probe_first_batches`
builds each optimiser and asks for its first batch, in a worker too (an engine's
``call``), since nothing of an optimiser or a plug-in runs in the driver's process (a
segfault there would end the sweep without a word, issue 23).

Warnings raised during a run (numpy's overflow inside an optimiser's model, a library's
deprecation) are counted, not printed: :class:`WarningTally` keeps each distinct text with
its count in :attr:`RunResult.warnings`, and the driver writes them to the output
folder's log with one line per run (thousands of them buried the progress lines).

Records stream to an optional ``sink`` (anything with ``put``) in batches, at most every
:data:`FLUSH_SECONDS`, so the driver can store and show progress while the run goes on;
the returned :class:`RunResult` has every record, so nothing depends on the stream.
"""

from __future__ import annotations

import time
import traceback
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import suite
from more import make_optimizer
from suite.objectives.targets import is_reaching_task
from suite.runner.loop import RunLoop, iterate
from suite.runner.records import IterationRecord, RunKey, RunSummary
from suite.runner.spec import RunSpec, derive_seeds

FLUSH_SECONDS = 0.5


@dataclass
class RunResult:
    """What a run returns to the driver: its key, every iteration and its summary."""

    key: RunKey
    records: list[IterationRecord] = field(default_factory=list)
    summary: RunSummary | None = None
    warnings: list[tuple[str, int]] = field(default_factory=list)  # (text, times raised)


class WarningTally:
    """Within the block, every warning is counted by its text instead of being printed.

    ``always`` lets each one through the filters (so the counts are true counts) to
    :meth:`_show`, which formats it as Python would print it.
    """

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}
        self._context = warnings.catch_warnings()

    def __enter__(self) -> WarningTally:
        self._context.__enter__()
        warnings.simplefilter("always")
        warnings.showwarning = self._show
        return self

    def __exit__(self, *exc: Any) -> None:
        self._context.__exit__(*exc)

    def _show(self, message: Warning | str, category: type[Warning], filename: str,
              lineno: int, file: Any = None, line: str | None = None) -> None:
        text = warnings.formatwarning(message, category, filename, lineno, line).rstrip()
        self.counts[text] = self.counts.get(text, 0) + 1

    def items(self) -> list[tuple[str, int]]:
        """(text, count), the most frequent first."""
        return sorted(self.counts.items(), key=lambda kv: -kv[1])


def build_objective(task: str, seed: int | None, options: dict[str, Any] | None = None,
                    instance: int = 1) -> Any:
    """The objective of ``task``; reaching tasks on one rollout thread (one core per worker)."""
    options = dict(options or {})
    if is_reaching_task(task):
        options.setdefault("nthread", 1)
    return suite.objective(task, seed=seed, instance=instance, **options)


def build_optimizer(spec: RunSpec, obj: Any, seed: int | None) -> Any:
    """The optimiser of ``spec`` for objective ``obj``; it learns the run's budget (NGOpt
    chooses its algorithm by it), and the options go in as a table, so that a ``sigma`` or
    ``seed`` among them is refused by the registry instead of clashing with the arguments."""
    return make_optimizer(spec.optimizer, dim=int(obj.dim), mean=np.asarray(obj.initial_mean),
                          sigma=float(obj.initial_sigma), seed=seed, budget=spec.budget,
                          options=spec.options)


def first_iteration_size(spec: RunSpec, obj: Any) -> int:
    """Episodes of the first iteration of ``spec`` on ``obj`` (asks a throw-away optimiser)."""
    return int(len(build_optimizer(spec, obj, 0).ask()))


def error_text(exc: BaseException) -> str:
    """One line for an exception: its message for a ValueError (the user's input), else
    ``Type: message``."""
    text = str(exc).strip()
    if isinstance(exc, ValueError) and text:
        return text.splitlines()[0]
    first = text.splitlines()[0] if text else ""
    return f"{type(exc).__name__}: {first}" if first else type(exc).__name__


def probe_first_batches(specs: list[RunSpec]) -> list[tuple[int | None, str | None]]:
    """``(episodes of the first batch, None)`` or ``(None, error)`` for each of ``specs``.

    Runs in a worker (an engine's ``call``). The specs share their objective (task and
    options), built once; every error becomes a line of text (anything may come out of
    a plug-in, also exceptions that cannot be pickled), MemoryError included.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the runs count them; a check prints nothing
            # one instance stands for all: the first batch depends on the dimension and the
            # options, which every instance of a task shares
            obj = build_objective(specs[0].task, 0, specs[0].objective_options,
                                  specs[0].instance)
    except Exception as exc:  # noqa: BLE001 - reported per spec
        return [(None, error_text(exc))] * len(specs)
    out: list[tuple[int | None, str | None]] = []
    try:
        for spec in specs:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    out.append((first_iteration_size(spec, obj), None))
            except Exception as exc:  # noqa: BLE001 - a bad optimiser is the user's input
                text = error_text(exc)
                if not isinstance(exc, ValueError):  # not a refusal: say whose and when
                    lack = " (out of memory)" if isinstance(exc, MemoryError) else ""
                    text = (f"optimiser {spec.optimizer!r} on {spec.task}: {text}{lack}, while "
                            "it was built and asked for its first batch (the budget check)")
                out.append((None, text))
    finally:
        if hasattr(obj, "close"):
            obj.close()
    return out


def summarize(loop: RunLoop, dim: int) -> RunSummary:
    """The summary of a run whose loop ended normally."""
    return RunSummary(
        status="finished", dim=dim, episodes=loop.episodes, iterations=loop.iterations,
        best_return=None if loop.best_theta is None else loop.best_return,
        final_return=loop.final_return, best_error=loop.best_error, solved_at=loop.solved_at,
        best_theta=loop.best_theta, stop_reason=loop.stop_reason, hits=dict(loop.hits),
        hit_times=dict(loop.hit_times), time_evaluate=loop.time_evaluate,
        time_optimizer=loop.time_optimizer, cpu_optimizer=loop.cpu_optimizer,
    )


def execute_run(spec: RunSpec, sink: Any = None, token: Any = None) -> RunResult:
    """Run ``spec`` to its end; failures become a ``failed`` summary with the error text.

    Args:
        spec: the run.
        sink: optional queue; gets ``(token, [IterationRecord, ...])`` batches while the run
            goes on.
        token: what identifies the run in the driver (its run id).
    """
    result = RunResult(spec.key)
    clock = time.perf_counter
    t_start = last_flush = clock()
    pending: list[IterationRecord] = []
    obj = loop = None
    tally = WarningTally()
    try:
        tally.__enter__()
        objective_seed, optimizer_seed = derive_seeds(spec.seed)
        obj = build_objective(spec.task, objective_seed, spec.objective_options, spec.instance)
        loop = iterate(build_optimizer(spec, obj, optimizer_seed), obj, spec.budget,
                       stop_at_final_target=True)
        for record in loop:
            result.records.append(record)
            pending.append(record)
            if sink is not None and clock() - last_flush >= FLUSH_SECONDS:
                sink.put((token, pending))
                pending, last_flush = [], clock()
        summary = summarize(loop, int(obj.dim))
    except Exception as exc:  # noqa: BLE001 - a failed run is a result, the sweep goes on
        summary = RunSummary(
            status="failed", episodes=0 if loop is None else loop.episodes,
            iterations=len(result.records),
            error="".join(traceback.format_exception_only(type(exc), exc)).strip(),
        )
    finally:
        if obj is not None and hasattr(obj, "close"):
            obj.close()
        tally.__exit__(None, None, None)
    result.warnings = tally.items()
    if sink is not None and pending:
        sink.put((token, pending))
    summary.time_total = clock() - t_start
    summary.ended = time.time()
    result.summary = summary
    return result
