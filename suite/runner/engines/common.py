"""What the engines share: the one-thread environment of a worker, the errors of
``Engine.call``, the worker cap (CPUs and memory), a failed result for a lost run."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, TextIO

from suite.runner.execute import RunResult
from suite.runner.records import RunSummary
from suite.runner.spec import RunSpec

# one BLAS / OpenMP thread per worker: N workers use N cores
SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1", "VECLIB_MAXIMUM_THREADS": "1",
}

Batch = tuple[Any, list]

WORKER_MEMORY_BYTES = 256 * 2**20  # resident size of one worker (MuJoCo, numpy, optimiser)


class WorkerLost(Exception):
    """The worker of an :meth:`Engine.call` died (``reason``: the signal or exit code)."""


class WorkerTimeout(Exception):
    """An :meth:`Engine.call` gave no answer within its deadline; its worker was killed."""


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask), at least 1."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:
        return os.cpu_count() or 1


def available_memory() -> int | None:
    """Bytes of memory available to new processes (MemAvailable), None if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def cap_workers(requested: int | None, stream: TextIO | None = None) -> int:
    """``requested`` local workers (default: the usable CPUs), capped by CPUs and memory.

    More processes than cores only share them, and each costs about
    :data:`WORKER_MEMORY_BYTES`; a cap is reported as one line on ``stream`` (stderr).
    """
    cpus = usable_cpus()
    memory = available_memory()
    by_memory = cpus if memory is None else max(memory // WORKER_MEMORY_BYTES, 1)
    cap = max(min(cpus, by_memory), 1)
    if requested is None:
        return cap
    if requested > cap:
        free = "unknown" if memory is None else f"{memory / 2**30:.1f} GiB"
        print(f"reach: warning: workers {requested} capped to {cap} ({cpus} CPUs, {free} "
              f"memory available, about {WORKER_MEMORY_BYTES // 2**20} MiB per worker)",
              file=stream or sys.stderr)
        return cap
    return requested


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
