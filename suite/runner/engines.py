"""Engines that execute runs away from the driver: local processes or Ray tasks.

Both run the same function, :func:`suite.runner.execute.execute_run`, in a process of
its own with one rollout thread and one BLAS thread, so results are bitwise the same on
either engine and for any number of workers. Both stream iteration records back through
a queue (batches of :data:`~suite.runner.execute.FLUSH_SECONDS`) and return the whole
:class:`~suite.runner.execute.RunResult` when a run ends; only the driver writes.

``engine.submit(spec, token)`` starts a run; ``engine.poll(timeout)`` returns
``(batches, results)``: streamed ``(token, records)`` batches and ``(token, RunResult)``
of the runs that ended.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import queue as queue_module
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, Protocol

from suite.errors import ReachError
from suite.runner.execute import RunResult, execute_run
from suite.runner.spec import RunSpec
from suite.runner.store import RunSummary

# one BLAS / OpenMP thread per worker: N workers use N cores
SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1", "VECLIB_MAXIMUM_THREADS": "1",
}

Batch = tuple[Any, list]


class Engine(Protocol):
    """What the driver needs of an engine."""

    slots: int

    def submit(self, spec: RunSpec, token: int) -> None: ...
    def poll(self, timeout: float) -> tuple[list[Batch], list[tuple[int, RunResult]]]: ...
    def close(self) -> None: ...


def failed_result(spec: RunSpec, error: BaseException | str) -> RunResult:
    """A failed :class:`RunResult` for a run that the engine lost (crashed worker, Ray error)."""
    text = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    return RunResult(spec.key, [], RunSummary(status="failed", error=text))


@contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


# -- local processes ---------------------------------------------------------------------
_SINK: Any = None


def _init_worker(sink: Any) -> None:
    global _SINK
    _SINK = sink


def _run_in_worker(spec: RunSpec, token: int) -> RunResult:
    return execute_run(spec, _SINK, token)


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
    driver) and one BLAS thread each.
    """

    def __init__(self, workers: int | None = None, context: str = "spawn") -> None:
        self.slots = int(workers or os.cpu_count() or 1)
        if self.slots < 1:
            raise ReachError(f"--workers: expected a positive integer, got {workers!r}")
        self._ctx = mp.get_context(context)
        self._queue = self._ctx.Queue()
        self._pool: cf.ProcessPoolExecutor | None = None
        self._futures: dict[cf.Future, tuple[int, RunSpec]] = {}

    def _executor(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            self._pool = cf.ProcessPoolExecutor(
                max_workers=self.slots, mp_context=self._ctx, initializer=_init_worker,
                initargs=(self._queue,),
            )
        return self._pool

    def submit(self, spec: RunSpec, token: int) -> None:
        with _environment(SINGLE_THREAD_ENV):  # the workers start here, on demand
            future = self._executor().submit(_run_in_worker, spec, token)
        self._futures[future] = (token, spec)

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

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        self._queue.close()
        self._queue.join_thread()


# -- Ray -----------------------------------------------------------------------------------
def _ray_execute(spec: RunSpec, token: int, sink: Any) -> RunResult:
    os.environ.update(SINGLE_THREAD_ENV)
    return execute_run(spec, sink, token)


class RayEngine:
    """Each run is a Ray task (``num_cpus=1``) on ``ray.init(address=address)``.

    Without ``address`` a local Ray instance with ``num_cpus=workers`` is started (and
    shut down by :meth:`close`); with one, ``workers`` defaults to the cluster's CPUs.
    Records stream back through a ``ray.util.queue.Queue``.
    """

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        try:
            import ray
            from ray.util.queue import Empty, Queue
        except ImportError as exc:
            raise ReachError(
                "--engine ray: the ray package is not installed (pip install 'reach-bench[ray]')"
            ) from exc
        self._ray = ray
        self._empty = Empty
        self._owns = not ray.is_initialized()
        if self._owns:
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                      "runtime_env": {"env_vars": dict(SINGLE_THREAD_ENV)}}
            if address:
                kwargs["address"] = address
            else:
                kwargs["num_cpus"] = int(workers or os.cpu_count() or 1)
            try:
                ray.init(**kwargs)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ReachError(f"--address {address}: cannot connect to Ray ({exc})") from exc
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.slots = int(workers) if workers else max(cpus, 1)
        self._remote = ray.remote(num_cpus=1, max_retries=0)(_ray_execute)
        self._queue = Queue(actor_options={"num_cpus": 0})
        self._refs: dict[Any, tuple[int, RunSpec]] = {}

    def submit(self, spec: RunSpec, token: int) -> None:
        ref = self._remote.remote(spec, token, self._queue)
        self._refs[ref] = (token, spec)

    def _batches(self) -> list[Batch]:
        n = self._queue.qsize()
        if n == 0:
            return []
        try:
            return list(self._queue.get_nowait_batch(n))
        except self._empty:
            return []

    def poll(self, timeout: float) -> tuple[list[Batch], list[tuple[int, RunResult]]]:
        results = []
        if self._refs:
            ready, _ = self._ray.wait(list(self._refs), num_returns=1, timeout=timeout)
            for ref in ready:
                token, spec = self._refs.pop(ref)
                try:
                    results.append((token, self._ray.get(ref)))
                except Exception as exc:  # noqa: BLE001 - a lost task fails its run only
                    results.append((token, failed_result(spec, exc)))
        else:
            time.sleep(timeout)
        return self._batches(), results

    def close(self) -> None:
        for ref in self._refs:
            self._ray.cancel(ref, force=True)
        self._refs.clear()
        try:
            self._ray.kill(self._queue.actor)
        except Exception:  # noqa: BLE001 - best effort while shutting down
            pass
        if self._owns:
            self._ray.shutdown()


def make_engine(name: str, workers: int | None = None, address: str | None = None) -> Engine:
    """``local`` or ``ray``."""
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ReachError(f"--workers: expected a positive integer, got {workers!r}")
    if name == "local":
        if address:
            raise ReachError("--address: only for --engine ray")
        return LocalEngine(workers)
    if name == "ray":
        return RayEngine(workers, address)
    from suite.errors import unknown_name

    raise unknown_name("engine", str(name), ("local", "ray"))
