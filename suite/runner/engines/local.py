"""The local engine: runs in a pool of spawned worker processes on this machine.

A worker that dies in a run (a segfault or ``os._exit`` in a plug-in, the kernel's OOM
killer) breaks its whole :class:`~concurrent.futures.ProcessPoolExecutor`: every run in
flight there gets ``BrokenProcessPool``, and which of them killed it is not said. The
engine does not store that as their result. It reruns each of those runs from scratch in
a process of its own (an *isolated* pool of one worker, with a record pipe of its own);
a run whose isolated worker dies again is the culprit and fails, its error naming how
the worker ended (``exited with code 7``, ``killed by SIGSEGV``), while the others
finish with the numbers an undisturbed sweep gives (a run's numbers depend only on its
spec). The driver learns of a rerun from a ``(token, None)`` batch and forgets the
records that run streamed before.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import multiprocessing.connection as mp_connection
import os
import select
import signal
import time
from typing import Any

from suite.errors import ReachError
from suite.runner.engines.common import (
    SINGLE_THREAD_ENV,
    Batch,
    WorkerLost,
    WorkerTimeout,
    _environment,
    cap_workers,
    failed_result,
)
from suite.runner.engines.record_pipe import RecordPipe
from suite.runner.engines.signals import _die_with_parent
from suite.runner.execute import RunResult, execute_run
from suite.runner.spec import RunSpec

_SINK: Any = None
EXIT_CODE_WAIT_SECONDS = 5.0  # how long to wait for the pool's thread to reap a dead worker
SHUTDOWN_SECONDS = 30.0  # how long idle workers may take to exit before they are killed


def _init_worker(sink: Any, parent: int) -> None:
    """In each worker: end with the driver, leave Ctrl-C to it, keep the record pipe's writer."""
    global _SINK
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent)
    _SINK = sink


def _run_in_worker(spec: RunSpec, token: int) -> RunResult:
    return execute_run(spec, _SINK, token)


def _death(code: int | None) -> str:
    """``killed by SIGSEGV`` / ``exit code 7``: how a worker process ended."""
    if code is None:
        return "its worker process died"
    if code < 0:
        try:
            return f"its worker process was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"its worker process was killed by signal {-code}"
    return f"its worker process exited with code {code}"


def _succeeded(future: cf.Future) -> bool:
    return future.done() and not future.cancelled() and future.exception() is None


class _Pool:
    """A process pool and the pipe its workers stream records into (one pipe per pool:
    a worker killed while it writes holds the pipe's lock, and its pool is broken)."""

    def __init__(self, ctx: Any, workers: int) -> None:
        self.pipe = RecordPipe(ctx)
        with _environment(SINGLE_THREAD_ENV):  # the workers start here, on demand
            self.executor = cf.ProcessPoolExecutor(
                max_workers=workers, mp_context=ctx, initializer=_init_worker,
                initargs=(self.pipe.writer, os.getpid()),
            )

    def submit(self, fn: Any, *args: Any) -> cf.Future:
        with _environment(SINGLE_THREAD_ENV):
            return self.executor.submit(fn, *args)

    def processes(self) -> list[Any]:
        return list((getattr(self.executor, "_processes", None) or {}).values())  # CPython's

    def exit_codes(self, processes: list[Any]) -> list[int]:
        """Non-zero exit codes of ``processes``, once the pool's thread has reaped them."""
        deadline = time.monotonic() + EXIT_CODE_WAIT_SECONDS
        while time.monotonic() < deadline and any(p.exitcode is None for p in processes):
            time.sleep(0.02)
        return [p.exitcode for p in processes if p.exitcode not in (None, 0)]

    def kill(self) -> None:
        """SIGKILL the workers: what runs there is abandoned."""
        for process in self.processes():
            try:
                process.kill()
            except (OSError, ValueError):  # already gone
                pass

    def shutdown(self, wait: bool, deadline: float = SHUTDOWN_SECONDS) -> str | None:
        """Stop the pool; with ``wait``, drain its pipe until its workers have exited.

        What is drained here belongs to runs already stored whole or abandoned. A worker
        alive ``deadline`` seconds on is killed; the line returned says so (else None).
        """
        processes = self.processes()
        self.executor.shutdown(wait=False, cancel_futures=True)
        note = None
        if wait:
            end = time.monotonic() + deadline
            alive = [p for p in processes if p.exitcode is None]
            while alive and time.monotonic() < end:
                self.pipe.drain()  # a worker blocked on a full pipe can finish its write
                mp_connection.wait([p.sentinel for p in alive], timeout=0.05)
                alive = [p for p in alive if p.exitcode is None]
            if alive:
                note = (f"{len(alive)} worker process(es) had not exited {deadline:g} s "
                        "after the last run ended and were killed (every finished run is "
                        "stored)")
                self.kill()
            self.executor.shutdown(wait=True)  # its thread ends once the workers have
        self.pipe.close()
        return note


class LocalEngine:
    """Runs in a :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes.

    The processes are started with the ``spawn`` context (no state inherited from the
    driver) and one BLAS thread each; ``workers`` is capped by :func:`cap_workers`. Runs
    in flight when a worker died are rerun one per process (see the module doc), so at
    most ``workers`` processes run at a time either way.
    """

    def __init__(self, workers: int | None = None, context: str = "spawn") -> None:
        if workers is not None and int(workers) < 1:
            raise ReachError(f"workers: expected a positive integer, got {workers!r}")
        self.slots = cap_workers(None if workers is None else int(workers))
        self._ctx = mp.get_context(context)
        self._pool: _Pool | None = None  # the shared pool
        self._isolated: list[_Pool] = []  # one-worker pools of the reruns
        self._futures: dict[cf.Future, tuple[int, RunSpec, _Pool]] = {}
        self._call: cf.Future | None = None
        self._notices: list[Batch] = []  # reruns decided outside poll()
        self.dropped = 0  # record batches cut off by a worker's death (never waited for)
        self.shutdown_notes: list[str] = []  # workers that had to be killed at the end

    def _shared(self) -> _Pool:
        if self._pool is None:
            self._pool = _Pool(self._ctx, self.slots)
        return self._pool

    def submit(self, spec: RunSpec, token: int) -> None:
        pool = self._shared()
        try:
            future = pool.submit(_run_in_worker, spec, token)
        except cf.process.BrokenProcessPool:  # it broke since the last poll()
            self._notices += self._rerun_alone(pool)
            pool = self._shared()
            future = pool.submit(_run_in_worker, spec, token)
        self._futures[future] = (token, spec, pool)

    def call(self, fn: Any, *args: Any, timeout: float) -> Any:
        """``fn(*args)`` in a worker, within ``timeout`` seconds (see the module doc).

        Used with no run in flight (before the sweep starts), so a crash or a kill here
        costs no run; the pool is started afresh for what follows.
        """
        pool = self._shared()
        future = pool.submit(fn, *args)
        processes = pool.processes()
        self._call = future  # close() during the call (Ctrl-C) kills its worker
        try:
            return future.result(timeout=timeout)
        except cf.TimeoutError:
            pool.kill()
            self._reset_pool()
            raise WorkerTimeout(f"no answer within {timeout:g} s; its worker was killed") \
                from None
        except cf.process.BrokenProcessPool:
            # the pool's own thread reaps the dead worker too: wait (briefly) for its code
            codes = pool.exit_codes(processes)
            self._reset_pool()
            raise WorkerLost(_death(codes[0] if codes else None)) from None

    def _reset_pool(self) -> None:
        # the pool is broken or its workers were killed: waiting joins its manager thread
        # now (quick: no worker is left), where otherwise the interpreter's exit hook
        # (concurrent.futures.process._python_exit) may race it and print a traceback
        # after the one-line error
        if self._pool is not None:
            self._retire(self._pool, wait=True)
            self._pool = None

    def _retire(self, pool: _Pool, wait: bool) -> None:
        note = pool.shutdown(wait=wait)
        self.dropped += pool.pipe.dropped
        if note is not None:
            self.shutdown_notes.append(note)

    def _pools(self) -> list[_Pool]:
        return [p for p in (self._pool, *self._isolated) if p is not None]

    def _wait(self, timeout: float) -> set[cf.Future]:
        """The runs that ended within ``timeout``; returns early once a pipe has records,
        so that a worker writing a large batch never waits long for the driver."""
        end = time.monotonic() + timeout
        while True:
            done = {f for f in self._futures if f.done()}
            left = end - time.monotonic()
            if done or left <= 0:
                return done
            fds = [p.pipe.fileno() for p in self._pools()]
            if not fds:
                time.sleep(min(left, 0.05))
                continue
            readable, _, _ = select.select(fds, [], [], min(left, 0.05))
            if readable:
                return {f for f in self._futures if f.done()}

    def _rerun_alone(self, broken: _Pool) -> list[Batch]:
        """Rerun each run of the broken shared pool in a pool of its own; the notices."""
        self._reset_pool()
        notices: list[Batch] = []
        for future, (token, spec, pool) in list(self._futures.items()):
            if pool is broken and not _succeeded(future):
                del self._futures[future]
                alone = _Pool(self._ctx, 1)
                self._isolated.append(alone)
                self._futures[alone.submit(_run_in_worker, spec, token)] = (token, spec, alone)
                notices.append((token, None))
        return notices

    def _lost(self, spec: RunSpec, pool: _Pool, processes: list[Any]) -> RunResult:
        """The failed result of a run whose own worker died (an isolated pool's one)."""
        codes = pool.exit_codes(processes)
        return failed_result(
            spec, f"{_death(codes[0] if codes else None)} during the run (a crash in the "
                  "optimiser or the objective; it died again when rerun alone, and the runs "
                  "beside it were rerun and kept)")

    def poll(self, timeout: float) -> tuple[list[Batch], list[tuple[int, RunResult]]]:
        """Streamed batches and ended runs; a ``(token, None)`` batch: that run restarts."""
        done = self._wait(timeout)
        batches = [b for p in self._pools() for b in p.pipe.drain()]
        batches, self._notices = self._notices + batches, []
        results = []
        for future in done:
            if future not in self._futures:  # already moved to a pool of its own
                continue
            token, spec, pool = self._futures[future]
            try:
                result = future.result()
            except cf.process.BrokenProcessPool:
                if pool is self._pool:  # a run of the shared pool killed it: which one?
                    batches += self._rerun_alone(pool)
                    continue
                result = self._lost(spec, pool, pool.processes())
            except Exception as exc:  # noqa: BLE001 - e.g. a result that cannot be pickled
                result = failed_result(spec, exc)
            del self._futures[future]
            results.append((token, result))
            if pool in self._isolated:
                self._isolated.remove(pool)
                self._retire(pool, wait=True)  # its one worker is idle or dead: quick
        return batches, results

    def close(self) -> None:
        """Shut the pools down; with runs still in flight (an abort) kill the workers first."""
        abort = any(not f.done() for f in self._futures) or (
            self._call is not None and not self._call.done())
        for pool in self._pools():
            if abort:
                pool.kill()
            self._retire(pool, wait=True)
        self._pool, self._isolated = None, []
        self._futures.clear()
        self._call = None
