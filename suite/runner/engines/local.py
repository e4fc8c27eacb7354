"""The local engine: runs in a pool of spawned worker processes on this machine.

A worker that dies in a run (a segfault or ``os._exit`` in a plug-in, the kernel's OOM
killer) breaks its whole :class:`~concurrent.futures.ProcessPoolExecutor`: every run in
flight there gets ``BrokenProcessPool``, and which of them killed it is not said. The
engine does not store that as their result. It reruns each of those runs from scratch in
a process of its own (an *isolated* pool of one worker, with a record queue of its own);
a run whose isolated worker dies again is the culprit and fails, its error naming how
the worker ended (``exited with code 7``, ``killed by SIGSEGV``), while the others
finish with the numbers an undisturbed sweep gives (a run's numbers depend only on its
spec). The driver learns of a rerun from a ``(token, None)`` batch and forgets the
records that run streamed before.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import queue as queue_module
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
from suite.runner.engines.signals import _die_with_parent
from suite.runner.execute import RunResult, execute_run
from suite.runner.spec import RunSpec

_SINK: Any = None
EXIT_CODE_WAIT_SECONDS = 5.0  # how long to wait for the pool's thread to reap a dead worker


def _init_worker(sink: Any, parent: int) -> None:
    """In each worker: end with the driver, leave Ctrl-C to it, keep the record queue."""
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


def _drain(q: Any, empty: type[Exception]) -> list[Batch]:
    out: list[Batch] = []
    while True:
        try:
            out.append(q.get_nowait())
        except empty:
            return out


def _succeeded(future: cf.Future) -> bool:
    return future.done() and not future.cancelled() and future.exception() is None


class _Pool:
    """A process pool and the queue its workers stream records into (one queue per pool:
    a worker killed while it writes to a queue may leave it unusable for the others)."""

    def __init__(self, ctx: Any, workers: int) -> None:
        self.queue = ctx.Queue()
        with _environment(SINGLE_THREAD_ENV):  # the workers start here, on demand
            self.executor = cf.ProcessPoolExecutor(
                max_workers=workers, mp_context=ctx, initializer=_init_worker,
                initargs=(self.queue, os.getpid()),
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

    def shutdown(self, wait: bool) -> None:
        self.executor.shutdown(wait=wait, cancel_futures=True)
        self.queue.close()
        self.queue.cancel_join_thread()  # records of killed runs are not waited for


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
            self._pool.shutdown(wait=True)
            self._pool = None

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
        done: set[cf.Future] = set()
        if self._futures:
            done, _ = cf.wait(self._futures, timeout=timeout, return_when=cf.FIRST_COMPLETED)
        else:
            time.sleep(timeout)
        pools = [p for p in (self._pool, *self._isolated) if p is not None]
        batches = [b for p in pools for b in _drain(p.queue, queue_module.Empty)]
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
                pool.shutdown(wait=False)
                self._isolated.remove(pool)
        return batches, results

    def close(self) -> None:
        """Shut the pools down; with runs still in flight (an abort) kill the workers first."""
        abort = any(not f.done() for f in self._futures) or (
            self._call is not None and not self._call.done())
        for pool in [p for p in (self._pool, *self._isolated) if p is not None]:
            if abort:
                pool.kill()
            pool.shutdown(wait=True)
        self._pool, self._isolated = None, []
        self._futures.clear()
        self._call = None
