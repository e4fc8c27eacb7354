"""The driver of a sweep: plans, skips what is finished, executes, stores, reports.

The driver is the results file's only writer. Before anything runs it checks every run
(task and optimiser names, options, budget of at least one iteration), so a bad sweep
fails in seconds with one message. A run already ``finished`` in the file is skipped; an
unfinished one (``running`` when a sweep was killed, or ``failed``) starts again from
scratch, its partial iterations deleted in the same transaction that marks it running.
Runs execute on an engine (:mod:`suite.runner.engines`), at most ``engine.slots`` at a
time, the longest (by a rough estimate) first; streamed iteration records are stored as
they come (one transaction per batch), the rest and the run's summary in one transaction
when it ends. Since a run's numbers
depend only on its spec, a killed and restarted sweep ends with exactly the numbers of an
uninterrupted one. The folder's manifest (:mod:`suite.runner.manifest`) must match the
sweep: a folder holding another configuration is refused, never merged. After every
stored run ``on_run_stored(store)`` is called (the CLI rewrites the leaderboard there:
the runner knows nothing of reports).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from suite.errors import ReachError
from suite.objectives.targets import is_reaching_task
from suite.runner.engines import make_engine
from suite.runner.execute import build_objective, first_iteration_size
from suite.runner.lock import lock_folder
from suite.runner.manifest import Manifest, check_compatible, versions
from suite.runner.progress import Progress
from suite.runner.records import RunKey
from suite.runner.spec import RunSpec
from suite.runner.store import ResultsStore, open_results

POLL_SECONDS = 0.2

# rough seconds per episode on one core, for scheduling only (longest runs first)
_EPISODE_COST = {True: 1.5e-3, False: 5e-5}  # reaching task / test function
_OPTIMIZER_COST = {"more-rls": 3.0, "more-ls": 3.0, "more-blr": 3.0, "more-kf": 3.0,
                   "more-kf-noise": 3.0, "ngopt": 20.0}


def estimated_cost(spec: RunSpec) -> float:
    """A rough cost of ``spec`` used to start long runs first (shorter tail of a sweep)."""
    per_episode = _EPISODE_COST[is_reaching_task(spec.task)]
    return spec.budget * per_episode * _OPTIMIZER_COST.get(spec.optimizer, 1.0)


def check_runs(specs: list[RunSpec]) -> None:
    """Refuse a sweep with bad names, options, or a budget below one iteration."""
    if not specs:
        raise ReachError("the sweep has no runs (check --tasks, --optimizers and --seeds)")
    objectives: dict[str, object] = {}
    sizes: dict[tuple, int] = {}
    try:
        for spec in specs:
            okey = (spec.task, spec.key.objective_options)
            if okey not in objectives:
                objectives[okey] = build_objective(spec.task, 0, spec.objective_options)
            k = (*okey, spec.optimizer, spec.key.options)
            if k not in sizes:
                sizes[k] = first_iteration_size(spec, objectives[okey])
            if spec.budget < sizes[k]:
                raise ReachError(
                    f"budget: {spec.budget} episodes is smaller than one iteration of "
                    f"{spec.optimizer} on {spec.task} ({sizes[k]} episodes); give a budget "
                    f">= {sizes[k]}"
                )
    finally:
        for obj in objectives.values():
            if hasattr(obj, "close"):
                obj.close()


@dataclass
class SweepReport:
    """What a sweep did: runs planned, skipped (already finished), run, failed."""

    out_dir: Path
    planned: int
    skipped: int = 0
    finished: int = 0
    failed: list[RunKey] = field(default_factory=list)


def run_sweep(
    specs: list[RunSpec],
    out_dir: str | Path,
    engine: str = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: bool = True,
    stream: TextIO | None = None,
    manifest: Manifest | None = None,
    on_run_stored: Callable[[ResultsStore], None] | None = None,
) -> SweepReport:
    """Execute ``specs`` into ``out_dir/results.sqlite``, skipping finished runs.

    Args:
        specs: the runs (see :meth:`suite.runner.config.SweepConfig.runs`).
        out_dir: the output folder (created).
        engine: ``local`` (processes) or ``ray``.
        workers: runs at a time (default: CPU count, or the Ray cluster's CPUs).
        address: Ray cluster address (``--engine ray``).
        progress: report progress on ``stream`` (default stderr).
        manifest: what the sweep is (default: an unnamed configuration of ``specs``); the
            folder's stored manifest must match it.
        on_run_stored: called with the store after each run is stored.
    """
    check_runs(specs)
    out_dir = Path(out_dir)
    manifest = manifest or Manifest.of("unnamed", "", specs)
    lock = lock_folder(out_dir)  # one writer per folder, held for the whole sweep
    try:
        store = open_results(out_dir, create=True)
    except BaseException:
        lock.release()
        raise
    try:
        check_compatible(store.manifest(), manifest, str(out_dir))
        if not store.manifest():
            store.write_manifest(manifest.as_dict())
        finished = store.finished_keys()
        todo = [s for s in specs if s.key not in finished]
        report = SweepReport(out_dir, len(specs), skipped=len(specs) - len(todo))
        bars = Progress(len(specs), report.skipped, stream=stream, enabled=progress)
        try:
            if todo:
                _execute(todo, store, engine, workers, address, bars, report, on_run_stored)
        finally:
            bars.close()
    finally:
        store.close()
        lock.release()
    return report


def _execute(todo, store: ResultsStore, engine_name, workers, address, bars, report,
             on_run_stored) -> None:
    stamp = versions()
    engine = make_engine(engine_name, workers, address)
    flying: dict[int, list] = {}  # token (run id) -> [spec, records written]
    pending = sorted(todo, key=estimated_cost, reverse=True)  # stable: ties keep their order
    interrupted: KeyboardInterrupt | None = None  # set by the first SIGINT / SIGTERM
    try:
        while pending or flying:
            while pending and len(flying) < engine.slots:
                spec = pending.pop(0)
                token = store.start_run(spec.key, stamp)
                engine.submit(spec, token)
                flying[token] = [spec, 0]
                bars.started(token, spec.label(), spec.budget)
            try:
                batches, results = engine.poll(POLL_SECONDS)
            except KeyboardInterrupt as exc:  # the first one keeps the runs in flight
                if interrupted is not None or not flying:
                    raise
                interrupted, pending = exc, []
                bars.note(f"interrupted: storing the {len(flying)} runs in flight as they end "
                          "(interrupt again to stop now)")
                continue
            for token, records in batches:
                run = flying.get(token)
                if run is None or not records:
                    continue  # a late batch of a run already stored whole
                store.add_iterations(token, records)
                run[1] += len(records)
                bars.advance(token, records[-1].episodes)
            for token, result in results:
                spec, written = flying.pop(token)
                if interrupted is not None and result.summary.status != "finished":
                    continue  # lost to the interrupt (a worker killed with it): rerun on resume
                store.finish_run(token, result.summary, result.records[written:])
                if result.summary.status == "finished":
                    report.finished += 1
                else:
                    report.failed.append(spec.key)
                bars.finished(token, result.summary)
                if on_run_stored is not None:
                    on_run_stored(store)
            bars.tick()
        if interrupted is not None:
            raise interrupted
    finally:
        engine.close()
