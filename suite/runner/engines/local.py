"""The local engine: runs in spawned worker processes on this machine, one pipe each.

Each worker is a process of its own with a duplex pipe to the driver, and holds at most
one run at a time. The driver sends it a job (a function and its arguments); the worker
sends back, on the same pipe and in this order, the record batches the run streams and
then its result. So a worker that dies in a run (a segfault or ``os._exit`` in a plug-in,
the kernel's OOM killer) is known to have died in *that* run: the run fails with an
error naming how the worker ended (``exited with code 7``, ``killed by SIGSEGV``), the
runs in the other workers go on undisturbed, and a fresh worker takes the next run.

Three hangs of earlier engines cannot happen here (issues 30 and 38; the last one seen
in CI at the end of a sweep with a dying plug-in):

- a pool that one dead worker breaks for every run in flight, and whose own clean-up
  (``concurrent.futures``' ``terminate_broken``: terminate, then join every process and
  queue thread) is a wait without a deadline;
- a reader left waiting for the rest of a message whose writer died (a pipe of one
  writer reads end-of-file then: :meth:`_Worker.read` fails that worker's job);
- a writer's exit that waits for a reader who has stopped reading (records are written
  by the run's own thread, and :meth:`LocalEngine.close` reads while workers exit).

Every wait of the driver has a deadline: a worker that has not exited
:data:`SHUTDOWN_SECONDS` after it was told to, or that is busy when the engine closes (an
aborted sweep), is killed.
"""

from __future__ import annotations

import multiprocessing as mp
import multiprocessing.connection as mp_connection
import os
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

_SINK: Any = None  # in a worker: its record writer (fault-injection tests reach it here)
SHUTDOWN_SECONDS = 30.0  # how long an idle worker may take to exit before it is killed
REAP_SECONDS = 5.0  # how long to wait for a killed worker's exit
EXITING_SECONDS = 0.5  # how long a worker whose pipe broke may take to report its exit code


class RecordWriter:
    """A worker's end of its pipe: :meth:`put` sends one batch of records."""

    def __init__(self, connection: Any) -> None:
        self._connection = connection

    def put(self, batch: Batch) -> None:
        """Send ``(token, records)``; blocks while the pipe is full (the driver reads)."""
        self._connection.send(("records", batch))


def _serve(connection: Any, parent: int) -> None:
    """A worker's loop: run each job received, answer ``("done", value)`` or
    ``("raised", exception)``; end on ``None`` or when the driver's end closes."""
    global _SINK
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle
    _die_with_parent(parent)
    _SINK = RecordWriter(connection)
    while True:
        try:
            job = connection.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        fn, args = job
        try:
            answer: tuple[str, Any] = ("done", fn(*args))
        except Exception as exc:  # noqa: BLE001 - the driver decides what it means
            answer = ("raised", exc)
        try:
            connection.send(answer)
        except (EOFError, OSError):
            return
        except Exception as exc:  # noqa: BLE001 - an answer that cannot be pickled
            connection.send(("raised", RuntimeError(
                f"the worker's answer could not be sent: {type(exc).__name__}: {exc}")))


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


class _Worker:
    """One worker process, its pipe, and the job it holds (``None`` when idle)."""

    def __init__(self, ctx: Any) -> None:
        ours, theirs = ctx.Pipe(duplex=True)
        with _environment(SINGLE_THREAD_ENV):  # the worker's BLAS starts with one thread
            self.process = ctx.Process(target=_serve, args=(theirs, os.getpid()),
                                       name="reach-worker", daemon=True)
            self.process.start()
        theirs.close()  # the worker holds the only other end: its death reads as EOF here
        self.connection = ours
        self.job: tuple[int, RunSpec] | None = None  # (token, spec) of the run it holds
        self.lost: str | None = None  # why it can take no more jobs

    def send(self, fn: Any, *args: Any) -> None:
        """Give the (idle) worker a job; a worker already dead is marked lost."""
        try:
            self.connection.send((fn, args))
        except (OSError, EOFError):
            self.lost = self.end()

    def stop(self) -> None:
        """Tell the (idle) worker to exit."""
        try:
            self.connection.send(None)
        except (OSError, EOFError):
            self.lost = self.end()

    def read(self) -> list[tuple[str, Any]]:
        """Every whole message the worker has sent; on a broken pipe or a worker that died,
        :attr:`lost` says how it ended (the messages it sent before are returned)."""
        dead = self.process.exitcode is not None  # before reading: then all it sent is here
        messages = []
        try:
            while self.connection.poll():
                messages.append(self.connection.recv())
        except Exception as exc:  # noqa: BLE001 - EOF mid-message, or bytes that are no message
            self.lost = self.end(f"its pipe broke ({type(exc).__name__})")
            return messages
        if dead:
            self.lost = self.end()
        return messages

    def kill(self) -> None:
        if self.process.exitcode is None:
            try:
                self.process.kill()
            except (OSError, ValueError):  # already gone
                pass

    def end(self, otherwise: str = "its worker process died") -> str:
        """Kill the worker if it lives and reap it: how it ended, in words."""
        if self.process.exitcode is None:
            self.process.join(EXITING_SECONDS)  # one that is exiting now: its own code
        if self.process.exitcode is None:
            self.kill()
            self.process.join(REAP_SECONDS)
            return otherwise
        return _death(self.process.exitcode)

    def close(self) -> None:
        self.connection.close()
        self.process.join(REAP_SECONDS)


class LocalEngine:
    """Runs in ``workers`` spawned processes of this machine (see the module doc).

    The processes are started with the ``spawn`` context (no state inherited from the
    driver), on demand, with one BLAS thread each; ``workers`` is capped by
    :func:`cap_workers`. A worker that dies is replaced by a fresh one for the next run.
    """

    def __init__(self, workers: int | None = None, context: str = "spawn") -> None:
        if workers is not None and int(workers) < 1:
            raise ReachError(f"workers: expected a positive integer, got {workers!r}")
        self.slots = cap_workers(None if workers is None else int(workers))
        self._ctx = mp.get_context(context)
        self._workers: list[_Worker] = []

    def _idle(self) -> _Worker:
        """An idle worker that lives, started if there is a free slot."""
        for worker in [w for w in self._workers if w.lost is not None]:
            worker.kill()  # a worker that died, or was killed, is replaced
            worker.close()
            self._workers.remove(worker)
        for worker in self._workers:
            if worker.job is None:
                return worker
        if len(self._workers) >= self.slots:
            raise ReachError(f"the local engine has {self.slots} workers, all busy")
        worker = _Worker(self._ctx)
        self._workers.append(worker)
        return worker

    def submit(self, spec: RunSpec, token: int) -> None:
        """Start the run ``spec`` in an idle worker; it is reported under ``token``."""
        worker = self._idle()
        worker.job = (token, spec)
        worker.send(execute_run, spec, _WORKER_SINK, token)

    def call(self, fn: Any, *args: Any, timeout: float) -> Any:
        """``fn(*args)`` in a worker, within ``timeout`` seconds (see the module doc).

        Used with no run in flight (before the sweep starts). A worker that dies raises
        :class:`WorkerLost`; one that gives no answer in time is killed and raises
        :class:`WorkerTimeout`; an exception of ``fn`` is raised here.
        """
        worker = self._idle()
        worker.job = (-1, None)  # busy: close() during the call (Ctrl-C) kills it
        worker.send(fn, *args)
        end = time.monotonic() + timeout
        try:
            while worker.lost is None:
                left = end - time.monotonic()
                if left <= 0:
                    worker.lost = worker.end()
                    raise WorkerTimeout(f"no answer within {timeout:g} s; its worker was "
                                        "killed")
                mp_connection.wait([worker.connection, worker.process.sentinel],
                                   min(left, 1.0))
                for kind, value in worker.read():
                    if kind == "done":
                        return value
                    if kind == "raised":
                        raise value
            raise WorkerLost(worker.lost)
        finally:
            worker.job = None

    def poll(self, timeout: float) -> tuple[list[Batch], list[tuple[int, RunResult]]]:
        """Streamed ``(token, records)`` batches and ``(token, result)`` of ended runs."""
        busy = [w for w in self._workers if w.job is not None]
        if not busy:
            time.sleep(timeout)
            return [], []
        mp_connection.wait([w.connection for w in busy]
                           + [w.process.sentinel for w in busy], timeout)
        batches: list[Batch] = []
        results: list[tuple[int, RunResult]] = []
        for worker in busy:
            token, spec = worker.job
            for kind, value in worker.read():
                if kind == "records":
                    batches.append(value)
                elif kind == "done":
                    results.append((token, value))
                    worker.job = None
                elif kind == "raised":  # e.g. a result that could not be pickled
                    results.append((token, failed_result(spec, value)))
                    worker.job = None
            if worker.job is not None and worker.lost is not None:
                results.append((token, failed_result(
                    spec, f"{worker.lost} during the run (a crash in the optimiser or the "
                          "objective; the runs in the other workers went on)")))
                worker.job = None
        return batches, results

    def close(self) -> None:
        """Stop the workers: idle ones are told to exit, busy ones (an abort) are killed."""
        for worker in self._workers:
            if worker.job is not None or worker.lost is not None:
                worker.kill()
            else:
                worker.stop()
        end = time.monotonic() + SHUTDOWN_SECONDS
        alive = [w for w in self._workers if w.process.exitcode is None]
        while alive and time.monotonic() < end:
            for worker in alive:  # what is read here belongs to no run any more
                worker.read()
            mp_connection.wait([w.process.sentinel for w in alive], 0.05)
            alive = [w for w in alive if w.process.exitcode is None]
        for worker in self._workers:
            worker.kill()
            worker.close()
        self._workers = []


class _WorkerSink:
    """Stands for the worker's own record writer in a job sent from the driver."""

    def __reduce__(self) -> tuple:
        return (_sink_of_this_worker, ())


def _sink_of_this_worker() -> RecordWriter | None:
    return _SINK


_WORKER_SINK = _WorkerSink()

