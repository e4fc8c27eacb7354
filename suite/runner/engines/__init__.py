"""Engines that execute runs away from the driver: local processes or Ray tasks.

Both run the same function, :func:`suite.runner.execute.execute_run`, in a process of
its own with one rollout thread and one BLAS thread, so results are bitwise the same on
either engine and for any number of workers. Both stream iteration records back (the
worker's pipe; a Ray queue) in batches of :data:`~suite.runner.execute.FLUSH_SECONDS`
and return the whole :class:`~suite.runner.execute.RunResult` when a run ends; only the
driver writes.

``engine.submit(spec, token)`` starts a run; ``engine.poll(timeout)`` returns
``(batches, results)``: streamed ``(token, records)`` batches and ``(token, RunResult)``
of the runs that ended. A ``(token, None)`` batch says that the run starts again from
scratch (an engine that reruns a lost run); the driver forgets what it streamed. The
local engine gives each worker a pipe of its own, so a worker that dies fails its own
run only, naming its exit code or signal, and the other runs go on
(:mod:`~suite.runner.engines.local`).

Processes end with their driver. Local workers ask the kernel for SIGKILL when their
parent dies (``prctl(PR_SET_PDEATHSIG)``; a watchdog thread on ``os.getppid()`` where
that is missing) and ignore SIGINT, so a Ctrl-C in the terminal reaches the driver only
and the driver decides what happens to the runs in flight. ``close()`` with runs still in
flight (an aborted sweep) kills the workers instead of waiting for them. The Ray
processes that the driver starts (a local instance) are recorded by a small reaper
process that kills whatever of them is left once the driver is gone, however it ended.
:func:`interrupt_on_sigterm` makes SIGTERM of the driver raise :class:`SweepInterrupted`
(a ``KeyboardInterrupt``), so it is handled like Ctrl-C.

Workers are capped by the CPUs this process may use and by the available memory
(:data:`WORKER_MEMORY_BYTES` each), with a one-line warning; ``--engine ray --address``
is checked before Ray is asked, within :data:`CONNECT_TIMEOUT_SECONDS`: a TCP connection,
then the HTTP/2 handshake that every gRPC server (Ray's GCS and its client server) answers
with a SETTINGS frame, so that another kind of server there (a web server, one that never
answers) is refused in one line instead of leaving ``ray.init`` waiting without end; a
gRPC server that is no Ray cluster (``ray.init`` keeps waiting) is refused after
:data:`~suite.runner.engines.ray_engine.INIT_TIMEOUT_SECONDS`.

``engine.call(fn, *args, timeout=...)`` runs one function in a worker and returns its
result: the driver's way to run optimiser code (the budget check) outside its own
process. A worker that dies raises :class:`WorkerLost`, one past the deadline is killed
and raises :class:`WorkerTimeout`; both say what happened.

Modules: :mod:`~suite.runner.engines.common` (worker environment and cap, errors),
:mod:`~suite.runner.engines.signals` (SIGTERM, death with the parent),
:mod:`~suite.runner.engines.local` (:class:`LocalEngine`),
:mod:`~suite.runner.engines.reaper` (the /proc reaper of a local Ray instance),
:mod:`~suite.runner.engines.ray_engine` (:class:`RayEngine`, :func:`check_address`).
"""

from __future__ import annotations

from typing import Any, Protocol

from suite.errors import ReachError, unknown_name
from suite.runner.engines.common import (
    SINGLE_THREAD_ENV,
    WORKER_MEMORY_BYTES,
    Batch,
    WorkerLost,
    WorkerTimeout,
    available_memory,
    cap_workers,
    failed_result,
    usable_cpus,
)
from suite.runner.engines.local import LocalEngine
from suite.runner.engines.ray_engine import CONNECT_TIMEOUT_SECONDS, RayEngine, check_address
from suite.runner.engines.signals import SweepInterrupted, interrupt_on_sigterm
from suite.runner.execute import RunResult
from suite.runner.spec import RunSpec


class Engine(Protocol):
    """What the driver needs of an engine."""

    slots: int

    def submit(self, spec: RunSpec, token: int) -> None: ...
    def call(self, fn: Any, *args: Any, timeout: float) -> Any: ...
    def poll(self, timeout: float) -> tuple[list[Batch], list[tuple[int, RunResult]]]: ...
    def close(self) -> None: ...


def make_engine(name: str, workers: int | None = None, address: str | None = None) -> Engine:
    """``local`` or ``ray``."""
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ReachError(f"workers: expected a positive integer, got {workers!r}")
    if name == "local":
        if address:
            raise ReachError("address: only for the ray engine")
        return LocalEngine(workers)
    if name == "ray":
        return RayEngine(workers, address)
    raise unknown_name("engine", str(name), ("local", "ray"))


__all__ = [
    "CONNECT_TIMEOUT_SECONDS", "SINGLE_THREAD_ENV", "WORKER_MEMORY_BYTES", "Batch", "Engine",
    "LocalEngine", "RayEngine", "SweepInterrupted", "WorkerLost", "WorkerTimeout",
    "available_memory", "cap_workers", "check_address", "failed_result", "interrupt_on_sigterm",
    "make_engine", "usable_cpus",
]
