"""The driver of a sweep: plans, skips what is finished, executes, stores, reports.

The driver is the results file's only writer. Before anything runs it checks every run
(task and optimiser names, options, budget of at least one iteration), so a bad sweep
fails in seconds with one message; the optimisers are built and asked for their first
batch in a worker of the sweep's engine (:func:`check_runs`), never in the driver, and
within :data:`PROBE_SECONDS`. A run already ``finished`` in the file is skipped; an
unfinished one (``running`` when a sweep was killed, or ``failed``) starts again from
scratch, its partial iterations deleted in the same transaction that marks it running.
Runs execute on an engine (:mod:`suite.runner.engines`), at most ``engine.slots`` at a
time, the longest (by a rough estimate) first; streamed iteration records are stored as
they come (one transaction per batch), the rest and the run's summary in one transaction
when it ends; a run the engine restarts (a worker died beside it) has them deleted first.
Nothing is created before the checks pass: a refused sweep leaves no folder and no lock.
Since a run's numbers depend only on its spec, a killed and restarted sweep ends with
exactly the numbers of an uninterrupted one. The folder's manifest
(:mod:`suite.runner.manifest`) must match the sweep's: runs of new optimisers, instances or
seeds join a folder whose runs they are compatible with, and anything else is refused in
one line naming the first difference (:func:`suite.runner.manifest.first_difference`); the
rows there never change. After every stored run ``on_run_stored(store)`` is called (the
CLI rewrites the leaderboard there: the runner knows nothing of reports). Warnings raised
in a run go to ``DIR/warnings.log`` (:data:`WARNINGS_LOG`), one block per run appended when
it ends, and its progress line counts them; ``warnings="show"`` prints their text too.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TextIO

from more.registry import optimizer_cost
from suite.errors import ReachError
from suite.files import remove_new_folder
from suite.objectives import check_name
from suite.objectives.targets import is_reaching_task
from suite.runner.code import changed_code, code_fingerprints
from suite.runner.config import MAX_SEED, parse_budget
from suite.runner.engines import Engine, LocalEngine, WorkerLost, WorkerTimeout, make_engine
from suite.runner.execute import RunResult, probe_first_batches
from suite.runner.lock import lock_folder
from suite.runner.manifest import Manifest, instance_fingerprints, merge_manifests, versions
from suite.runner.physics import physics_fingerprints
from suite.runner.plan import SweepPlan
from suite.runner.progress import Progress
from suite.runner.records import RunKey
from suite.runner.spec import RunSpec
from suite.runner.store import ResultsStore, open_results, results_path

POLL_SECONDS = 0.2
PROBE_SECONDS = 300.0  # deadline of one budget check (build the optimisers of a task, ask)
STALL_SECONDS = 600.0  # a run without news this long is named on the progress stream
WARNINGS_LOG = "warnings.log"
WARNING_MODES = ("log", "show")

# rough seconds per episode on one core, for scheduling only (longest runs first)
_EPISODE_COST = {True: 1.5e-3, False: 5e-5}  # reaching task / test function


def estimated_cost(spec: RunSpec) -> float:
    """A rough cost of ``spec`` used to start long runs first (shorter tail of a sweep)."""
    per_episode = _EPISODE_COST[is_reaching_task(spec.task)]
    return spec.budget * per_episode * optimizer_cost(spec.optimizer)


def _check_spec_values(spec: RunSpec) -> None:
    """Seed and budget of a spec made by hand (configurations check theirs when parsed)."""
    seed = spec.seed
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ReachError(f"seed: expected an integer in 0..{MAX_SEED} for run "
                         f"{spec.task}/{spec.optimizer}, got {seed!r}")
    parse_budget(spec.budget, f"budget of run {spec.task}/{spec.optimizer}/seed {seed}")


def _probe(engine: Engine, group: list[RunSpec], timeout: float,
           origin: Callable[[RunSpec], str]) -> list[tuple[int | None, str | None]]:
    """:func:`probe_first_batches` of ``group`` in a worker; a lost or late worker is an
    error naming the optimiser (a crash is narrowed down by asking each spec alone)."""
    def refuse(spec: RunSpec, what: str) -> ReachError:
        return ReachError(
            f"{origin(spec)}optimiser {spec.optimizer!r} on {spec.task}: {what}, while it was "
            "built and asked for its first batch (the budget check, in a worker process); no "
            "run was started"
        )

    try:
        return engine.call(probe_first_batches, group, timeout=timeout)
    except WorkerTimeout as exc:
        names = ", ".join(dict.fromkeys(repr(s.optimizer) for s in group))
        raise ReachError(f"{origin(group[0])}optimisers {names} on {group[0].task}: {exc}, "
                         "while they were built and asked for their first batch (the budget "
                         "check, in a worker process); no run was started") from None
    except WorkerLost as exc:
        if len(group) == 1:
            raise refuse(group[0], str(exc)) from None
    out = []
    for spec in group:  # one at a time: which one kills its worker
        try:
            out += engine.call(probe_first_batches, [spec], timeout=timeout)
        except (WorkerLost, WorkerTimeout) as exc:
            raise refuse(spec, str(exc)) from None
    return out


def check_runs(specs: list[RunSpec], engine: Engine | None = None, *,
               probe_timeout: float = PROBE_SECONDS,
               origin: Callable[[RunSpec], str] | None = None,
               task_origin: Callable[[str], str] | None = None) -> None:
    """Refuse a sweep with bad names, options, seeds, or a budget below one iteration.

    Args:
        specs: the runs.
        engine: where the optimisers are built and asked (default: a local worker).
        probe_timeout: seconds one task's optimisers may take to give their first batch.
        origin: where a spec came from, as a prefix of its errors (``FILE: key 'optimizers[1]':
            ``); default none.
        task_origin: where a task was given, as the prefix of an error about its name
            (``--tasks: ``); default none.
    """
    if not specs:
        raise ReachError("the sweep has no runs (check --tasks, --optimizers and --seeds)")
    origin = origin or (lambda spec: "")
    for spec in specs:
        _check_spec_values(spec)
    for task in dict.fromkeys(spec.task for spec in specs):  # names first, in the driver
        try:
            check_name(task)
        except ValueError as exc:
            raise ReachError(f"{(task_origin or (lambda t: ''))(task)}{exc}") from None
    groups: dict[tuple, dict[tuple, RunSpec]] = {}  # objective -> optimiser -> a spec
    for spec in specs:
        okey = (spec.task, spec.key.objective_options)
        groups.setdefault(okey, {}).setdefault((spec.optimizer, spec.key.options), spec)
    own = engine is None
    engine = LocalEngine(1) if engine is None else engine
    try:
        for members in groups.values():
            group = list(members.values())
            for probe, answer in zip(group, _probe(engine, group, probe_timeout, origin),
                                     strict=True):
                size, error = answer
                if error is not None:
                    raise ReachError(f"{origin(probe)}{error}")
                for spec in specs:
                    if (spec.task, spec.key.objective_options, spec.optimizer,
                            spec.key.options) == (probe.task, probe.key.objective_options,
                                                  probe.optimizer, probe.key.options) \
                            and spec.budget < size:
                        raise ReachError(
                            f"budget: {spec.budget} episodes is smaller than one "
                            f"iteration of {spec.optimizer} on {spec.task} ({size} episodes); "
                            f"give a budget >= {size}"
                        )
    finally:
        if own:
            engine.close()


def write_warnings(result: RunResult, label: str, path: Path) -> int:
    """Append the warnings of a run to ``path`` (one block, one write); their number."""
    total = sum(n for _, n in result.warnings)
    if not total:
        return 0
    lines = [f"== {label}: {total} warnings, {len(result.warnings)} distinct"]
    lines += [f"[{n}x] {text}" for text, n in result.warnings]
    with open(path, "a", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return total


@dataclass
class SweepReport:
    """What a sweep did: runs planned, skipped (already finished), run, failed."""

    out_dir: Path
    planned: int
    skipped: int = 0
    finished: int = 0
    failed: list[RunKey] = field(default_factory=list)


def run_sweep(
    plan: SweepPlan | list[RunSpec],
    out_dir: str | Path,
    engine: str = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: bool | TextIO = True,
    on_run_stored: Callable[[ResultsStore], None] | None = None,
    warnings: str = "log",
) -> SweepReport:
    """Execute the runs of ``plan`` into ``out_dir/results.sqlite``, skipping finished runs.

    Args:
        plan: the sweep (:class:`~suite.runner.plan.SweepPlan`: runs, manifest, origins,
            optimisers to rerun), or only its runs (an unnamed manifest).
        out_dir: the output folder (created).
        engine: ``local`` (processes) or ``ray``.
        workers: runs at a time (default: CPU count, or the Ray cluster's CPUs).
        address: Ray cluster address (``--engine ray``).
        progress: report progress on stderr (True), on that stream, or not (False).
        on_run_stored: called with the store after each run is stored.
        warnings: ``log`` (counted on the progress line, text in ``DIR/warnings.log``) or
            ``show`` (also printed).
    """
    plan = SweepPlan.of(plan)
    specs, manifest, rerun = plan.specs, plan.manifest, plan.rerun
    stream = None if isinstance(progress, bool) else progress
    if not specs:
        raise ReachError("the sweep has no runs (check --tasks, --optimizers and --seeds)")
    if warnings not in WARNING_MODES:
        raise ReachError(f"warnings: expected one of {', '.join(WARNING_MODES)}, got "
                         f"{warnings!r}")
    if not isinstance(out_dir, str | os.PathLike) or not os.fspath(out_dir):
        # Path("") is the working directory: a results file would land there unasked
        raise ReachError(f"out_dir: expected a folder, got {out_dir!r}")
    out_dir = Path(out_dir)
    runner = make_engine(engine, workers, address)
    store = lock = None
    # the instances' fingerprints (inverse kinematics, seconds for a sweep of many
    # instances) and the tasks' physics fingerprints (one episode each) are computed here
    # while the budget check waits on a worker
    fingerprints = ThreadPoolExecutor(1, thread_name_prefix="fingerprints")
    try:
        pending_fingerprints = fingerprints.submit(instance_fingerprints, specs)
        pending_physics = fingerprints.submit(physics_fingerprints, [s.task for s in specs])
        # a refused sweep leaves nothing behind: the runs are checked (in the engine's
        # workers) and a results file already there is read before the folder is made
        # and locked
        check_runs(specs, runner, origin=plan.origin, task_origin=plan.task_origin)
        names = sorted({s.optimizer for s in specs})
        for name in rerun:
            if name not in names:
                raise ReachError(f"--rerun: {name!r} is not an optimiser of this sweep (its "
                                 f"optimisers: {', '.join(names)})")
        manifest = replace(manifest, instances={**manifest.instances,
                                                **pending_fingerprints.result()},
                           physics={**manifest.physics, **pending_physics.result()},
                           code=_fingerprints(runner, names))
        if results_path(out_dir).exists():
            open_results(out_dir).close()
        made = not out_dir.exists()
        try:
            lock = lock_folder(out_dir)  # one writer per folder, held for the whole sweep
            store = open_results(out_dir, create=True)
        except BaseException:
            if made:  # a sweep that could not even start (a full disk) leaves no folder
                if lock is not None:
                    lock.release()
                    lock = None
                remove_new_folder(out_dir)
            raise
        stored = store.manifest()
        _refuse_changed_code(stored, manifest, store, rerun, out_dir)
        for name in rerun:
            store.delete_runs(name)
        merged = merge_manifests(stored, manifest, str(out_dir))  # refused: one line
        finished = store.finished_keys()
        todo = [s for s in specs if s.key not in finished]
        if todo or not stored:  # a sweep that adds or reruns runs joins the history
            store.write_manifest(merged)
        report = SweepReport(out_dir, len(specs), skipped=len(specs) - len(todo))
        bars = Progress(len(specs), report.skipped, stream=stream,
                        enabled=progress is not False)
        try:
            if todo:
                _execute(todo, store, runner, bars, report, on_run_stored,
                         out_dir / WARNINGS_LOG, warnings == "show")
        finally:
            bars.close()
    finally:
        fingerprints.shutdown(wait=False, cancel_futures=True)
        try:
            runner.close()  # a second close (after _execute's) does nothing
        finally:
            if store is not None:
                store.close()
            if lock is not None:
                lock.release()
    return report


def _fingerprints(engine: Engine, names: list[str]) -> dict[str, dict[str, str]]:
    """The code fingerprints of ``names``, computed in a worker (plug-ins are imported)."""
    try:
        return engine.call(code_fingerprints, names, timeout=PROBE_SECONDS)
    except (WorkerLost, WorkerTimeout) as exc:
        raise ReachError(f"reading the optimisers' code for the folder's manifest: {exc}") \
            from None


def _refuse_changed_code(stored: dict, manifest: Manifest, store: ResultsStore,
                         rerun: tuple[str, ...], out_dir: Path) -> None:
    """One line if the folder holds runs of a name whose code changed since (not rerun)."""
    old = stored.get("code", {})
    for name in changed_code(old, manifest.code):
        held = len(store.runs(optimizer=name))
        if name in rerun or not held:
            continue
        raise ReachError(
            f"{out_dir}: the code of optimiser {name!r} changed since its {held} runs here "
            f"were made ({manifest.code[name]['what']}: sha256 {old[name]['sha256'][:12]} -> "
            f"{manifest.code[name]['sha256'][:12]}); its old numbers would be served for the "
            f"new code. Give --rerun {name} to replace its runs (the other optimisers' runs "
            "stay as they are), or use another output folder")


def _note_stalls(flying: dict[int, list], bars: Progress) -> None:
    """Say which run the sweep is waiting for when one has sent no iteration for
    :data:`STALL_SECONDS` (a hung optimiser; runs have no deadline, they may take hours)."""
    now = time.monotonic()
    for run in flying.values():
        if now - run[2] >= STALL_SECONDS:
            bars.note(f"{run[0].label()}: no iteration ended in the last {STALL_SECONDS:g} s "
                      f"({run[1]} stored); still waiting for it (Ctrl-C stores the finished "
                      "runs and stops)")
            run[2] = now  # again after as long


def _execute(todo, store: ResultsStore, engine: Any, bars, report, on_run_stored,
             warnings_log: Path, show_warnings: bool) -> None:
    stamp = versions()
    flying: dict[int, list] = {}  # token (run id) -> [spec, records written, last news]
    pending = sorted(todo, key=estimated_cost, reverse=True)  # stable: ties keep their order
    interrupted: KeyboardInterrupt | None = None  # set by the first SIGINT / SIGTERM
    try:
        while pending or flying:
            while pending and len(flying) < engine.slots:
                spec = pending.pop(0)
                token = store.start_run(spec.key, stamp)
                engine.submit(spec, token)
                flying[token] = [spec, 0, time.monotonic()]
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
                if run is not None and records is None:  # rerun from scratch (a lost worker)
                    store.start_run(run[0].key, stamp)  # its streamed iterations deleted
                    run[1], run[2] = 0, time.monotonic()
                    bars.advance(token, 0)
                    continue
                if run is None or not records:
                    continue  # a late batch of a run already stored whole
                store.add_iterations(token, records)
                run[1] += len(records)
                run[2] = time.monotonic()
                bars.advance(token, records[-1].episodes)
            for token, result in results:
                spec, written, _ = flying.pop(token)
                if interrupted is not None and result.summary.status != "finished":
                    continue  # lost to the interrupt (a worker killed with it): rerun on resume
                store.finish_run(token, result.summary, result.records[written:])
                if result.summary.status == "finished":
                    report.finished += 1
                else:
                    report.failed.append(spec.key)
                count = write_warnings(result, spec.label(), warnings_log)
                bars.finished(token, result.summary, count, warnings_log)
                if show_warnings:
                    for text, n in result.warnings:
                        bars.note(f"{spec.label()}: [{n}x] {text}")
                if on_run_stored is not None:
                    on_run_stored(store)
            _note_stalls(flying, bars)
            bars.tick()
        if interrupted is not None:
            raise interrupted
    finally:
        engine.close()  # before the store closes: an abort kills the workers in flight
