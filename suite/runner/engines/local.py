"""The local engine: runs in a pool of spawned worker processes on this machine."""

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


class LocalEngine:
    """Runs in a :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes.

    The processes are started with the ``spawn`` context (no state inherited from the
    driver) and one BLAS thread each; ``workers`` is capped by :func:`cap_workers`.
    """

    def __init__(self, workers: int | None = None, context: str = "spawn") -> None:
        if workers is not None and int(workers) < 1:
            raise ReachError(f"workers: expected a positive integer, got {workers!r}")
        self.slots = cap_workers(None if workers is None else int(workers))
        self._ctx = mp.get_context(context)
        self._queue = self._ctx.Queue()
        self._pool: cf.ProcessPoolExecutor | None = None
        self._futures: dict[cf.Future, tuple[int, RunSpec]] = {}
        self._call: cf.Future | None = None

    def _executor(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            self._pool = cf.ProcessPoolExecutor(
                max_workers=self.slots, mp_context=self._ctx, initializer=_init_worker,
                initargs=(self._queue, os.getpid()),
            )
        return self._pool

    def submit(self, spec: RunSpec, token: int) -> None:
        with _environment(SINGLE_THREAD_ENV):  # the workers start here, on demand
            future = self._executor().submit(_run_in_worker, spec, token)
        self._futures[future] = (token, spec)

    def call(self, fn: Any, *args: Any, timeout: float) -> Any:
        """``fn(*args)`` in a worker, within ``timeout`` seconds (see the module doc).

        Used with no run in flight (before the sweep starts), so a crash or a kill here
        costs no run; the pool is started afresh for what follows.
        """
        with _environment(SINGLE_THREAD_ENV):
            future = self._executor().submit(fn, *args)
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._call = future  # close() during the call (Ctrl-C) kills its worker
        try:
            return future.result(timeout=timeout)
        except cf.TimeoutError:
            self._kill_workers()
            self._reset_pool()
            raise WorkerTimeout(f"no answer within {timeout:g} s; its worker was killed") \
                from None
        except cf.process.BrokenProcessPool:
            # the pool's own thread reaps the dead worker too: wait (briefly) for its code
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and any(p.exitcode is None for p in processes):
                time.sleep(0.02)
            codes = [p.exitcode for p in processes if p.exitcode not in (None, 0)]
            self._reset_pool()
            raise WorkerLost(_death(codes[0] if codes else None)) from None

    def _reset_pool(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def poll(self, timeout: float) -> tuple[list[Batch], list[tuple[int, RunResult]]]:
        done: set[cf.Future] = set()
        if self._futures:
            done, _ = cf.wait(self._futures, timeout=timeout, return_when=cf.FIRST_COMPLETED)
        else:
            time.sleep(timeout)
        batches = _drain(self._queue, queue_module.Empty)
        results = []
        broken = False
        for future in done:
            token, spec = self._futures.pop(future)
            try:
                results.append((token, future.result()))
            except Exception as exc:  # noqa: BLE001 - a lost worker fails its run only
                broken |= isinstance(exc, cf.process.BrokenProcessPool)
                results.append((token, failed_result(spec, exc)))
        if broken and self._pool is not None:  # start a fresh pool for the next runs
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
        return batches, results

    def _kill_workers(self) -> None:
        """SIGKILL the pool's processes: the runs in flight are abandoned (left unfinished)."""
        processes = getattr(self._pool, "_processes", None) or {}  # CPython's pid -> Process
        for process in list(processes.values()):
            try:
                process.kill()
            except (OSError, ValueError):  # already gone
                pass

    def close(self) -> None:
        """Shut the pool down; with runs still in flight (an abort) kill the workers first."""
        if self._pool is not None:
            if any(not f.done() for f in self._futures) or (
                    self._call is not None and not self._call.done()):
                self._kill_workers()
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        self._futures.clear()
        self._call = None
        self._queue.close()
        self._queue.cancel_join_thread()  # records of killed runs are not waited for
