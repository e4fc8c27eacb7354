"""Engines that execute runs away from the driver: local processes or Ray tasks.

Both run the same function, :func:`suite.runner.execute.execute_run`, in a process of
its own with one rollout thread and one BLAS thread, so results are bitwise the same on
either engine and for any number of workers. Both stream iteration records back through
a queue (batches of :data:`~suite.runner.execute.FLUSH_SECONDS`) and return the whole
:class:`~suite.runner.execute.RunResult` when a run ends; only the driver writes.

``engine.submit(spec, token)`` starts a run; ``engine.poll(timeout)`` returns
``(batches, results)``: streamed ``(token, records)`` batches and ``(token, RunResult)``
of the runs that ended.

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
answers) is refused in one line instead of leaving ``ray.init`` waiting without end.

``engine.call(fn, *args, timeout=...)`` runs one function in a worker and returns its
result: the driver's way to run optimiser code (the budget check) outside its own
process. A worker that dies raises :class:`WorkerLost`, one past the deadline is killed
and raises :class:`WorkerTimeout`; both say what happened.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import multiprocessing as mp
import os
import queue as queue_module
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, Protocol, TextIO
from urllib.parse import urlsplit

from suite.errors import ReachError
from suite.runner.execute import RunResult, execute_run
from suite.runner.records import RunSummary
from suite.runner.spec import RunSpec

# one BLAS / OpenMP thread per worker: N workers use N cores
SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1", "VECLIB_MAXIMUM_THREADS": "1",
}

Batch = tuple[Any, list]

WORKER_MEMORY_BYTES = 256 * 2**20  # resident size of one worker (MuJoCo, numpy, optimiser)
CONNECT_TIMEOUT_SECONDS = 10.0  # --address: how long to wait for the cluster to answer
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


class WorkerLost(Exception):
    """The worker of an :meth:`Engine.call` died (``reason``: the signal or exit code)."""


class WorkerTimeout(Exception):
    """An :meth:`Engine.call` gave no answer within its deadline; its worker was killed."""


# -- process lifecycle -----------------------------------------------------------------------
class SweepInterrupted(KeyboardInterrupt):
    """The driver got SIGINT or SIGTERM (``signum``); handled like Ctrl-C."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


@contextmanager
def interrupt_on_sigterm() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`SweepInterrupted` in the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def _raise(signum: int, frame: Any) -> None:
        raise SweepInterrupted(signum)

    previous = signal.signal(signal.SIGTERM, _raise)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _die_with_parent(parent: int) -> None:
    """Make this process end when ``parent`` does: the kernel's death signal, else a watchdog."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        ok = libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    except (OSError, AttributeError):  # not Linux
        ok = False
    if os.getppid() != parent:  # the parent died before the death signal was armed
        os._exit(1)
    if not ok:
        def _watch() -> None:
            while os.getppid() == parent:
                time.sleep(0.5)
            os._exit(1)

        threading.Thread(target=_watch, name="parent-watchdog", daemon=True).start()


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


class Engine(Protocol):
    """What the driver needs of an engine."""

    slots: int

    def submit(self, spec: RunSpec, token: int) -> None: ...
    def call(self, fn: Any, *args: Any, timeout: float) -> Any: ...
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


# -- Ray -----------------------------------------------------------------------------------
_REAPER = r"""
import os, signal, sys
def stat(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
roots = [a.split(":") for a in sys.argv[1:]]
sys.stdin.buffer.read()  # returns at EOF: the driver closed the pipe or died
tree = {}
for name in os.listdir("/proc"):
    fields = stat(name) if name.isdigit() else None
    if fields:
        tree.setdefault(int(fields[1]), []).append(int(name))
todo = [int(p) for p, start in roots if (stat(p) or [None] * 20)[19] == start]
victims = []
while todo:
    pid = todo.pop()
    victims.append(pid)
    todo.extend(tree.get(pid, []))
for pid in victims:
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        pass
"""


def _children(pid: int) -> dict[int, str]:
    """Direct children of ``pid`` with their start times (from /proc; empty elsewhere)."""
    out: dict[int, str] = {}
    try:
        names = os.listdir("/proc")
    except OSError:
        return out
    for name in names:
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == pid:
            out[int(name)] = fields[19]
    return out


def _start_reaper(roots: dict[int, str]) -> subprocess.Popen | None:
    """A process that kills the trees of ``roots`` once our end of its pipe closes.

    It outlives the driver (a SIGKILL of the driver closes the pipe too), so a local Ray
    instance never outlives the sweep that started it.
    """
    if not roots:
        return None
    args = [f"{pid}:{start}" for pid, start in roots.items()]
    return subprocess.Popen([sys.executable, "-c", _REAPER, *args], stdin=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


def _address_endpoint(address: str) -> tuple[str, int] | None:
    """(host, port) of a Ray address to probe, None for ``auto``/``local``."""
    if address in ("auto", "local"):
        return None
    if "://" in address:
        parts = urlsplit(address)
        try:
            port = parts.port or 10001
        except ValueError:
            port = -1
        host = parts.hostname
    else:
        host, _, text = address.rpartition(":")
        port = int(text) if text.isdigit() else -1
    if not host or not 0 < port < 65536:
        raise ReachError(f"address: expected HOST:PORT or ray://HOST:PORT, got {address!r}")
    return host, port


# the client connection preface of HTTP/2 (RFC 9113, 3.4) and an empty SETTINGS frame
_H2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"
_H2_SETTINGS = 0x4  # frame type; a server's first frame must be SETTINGS (RFC 9113, 3.4)


def _speaks_grpc(sock: socket.socket, deadline: float) -> str | None:
    """None if the server behind ``sock`` answers the HTTP/2 preface as gRPC servers do,
    else what it did instead."""
    sock.sendall(_H2_PREFACE)
    head = b""
    while len(head) < 9:
        left = deadline - time.monotonic()
        if left <= 0:
            return "it accepted the connection but sent nothing"
        sock.settimeout(left)
        try:
            chunk = sock.recv(9 - len(head))
        except TimeoutError:
            return "it accepted the connection but sent nothing"
        if not chunk:
            return "it closed the connection without an HTTP/2 answer"
        head += chunk
    if head[3] != _H2_SETTINGS:
        sock.settimeout(max(min(deadline - time.monotonic(), 0.5), 0.01))
        try:  # the rest of its first line, to show what answered
            head += sock.recv(200)
        except OSError:
            pass
        shown = head.split(b"\r\n")[0][:80].decode("ascii", "replace")
        return f"it answered {shown!r}, not HTTP/2 (gRPC)"
    return None


def check_address(address: str, timeout: float = CONNECT_TIMEOUT_SECONDS) -> None:
    """Refuse, within ``timeout`` seconds, a Ray address where no gRPC server answers.

    Ray's GCS (``HOST:6379``) and its client server (``ray://HOST:10001``) are gRPC
    servers; ``ray.init`` given anything else may wait without end (issue 23: a web server
    at the address kept a sweep waiting past 100 s).
    """
    endpoint = _address_endpoint(address)
    if endpoint is None:
        return
    where = f"address {address}: no Ray cluster answers at {endpoint[0]}:{endpoint[1]}"
    deadline = time.monotonic() + timeout
    try:
        with socket.create_connection(endpoint, timeout=timeout) as sock:
            problem = _speaks_grpc(sock, deadline)
    except OSError as exc:
        reason = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise ReachError(f"{where} ({reason} after at most {timeout:g} s)") from None
    if problem is not None:
        raise ReachError(f"{where} ({problem}; waited at most {timeout:g} s)")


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
                "engine ray: the ray package is not installed (pip install 'reach-bench[ray]')"
            ) from exc
        self._ray = ray
        self._empty = Empty
        self._reaper: subprocess.Popen | None = None
        self._owns = not ray.is_initialized()
        if self._owns:
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                      "runtime_env": {"env_vars": dict(SINGLE_THREAD_ENV)}}
            if address:
                check_address(address)
                kwargs["address"] = address
            else:
                workers = cap_workers(None if workers is None else int(workers))
                kwargs["num_cpus"] = workers
            before = _children(os.getpid())
            try:
                ray.init(**kwargs)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ReachError(f"address {address}: cannot connect to Ray ({exc})") from exc
            finally:
                started = {p: t for p, t in _children(os.getpid()).items() if p not in before}
                self._reaper = _start_reaper(started)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.slots = int(workers) if workers else max(cpus, 1)
        self._remote = ray.remote(num_cpus=1, max_retries=0)(_ray_execute)
        self._queue = Queue(actor_options={"num_cpus": 0})
        self._refs: dict[Any, tuple[int, RunSpec]] = {}

    def submit(self, spec: RunSpec, token: int) -> None:
        ref = self._remote.remote(spec, token, self._queue)
        self._refs[ref] = (token, spec)

    def call(self, fn: Any, *args: Any, timeout: float) -> Any:
        """``fn(*args)`` as a Ray task, within ``timeout`` seconds (see the module doc)."""
        ref = self._ray.remote(num_cpus=1, max_retries=0)(fn).remote(*args)
        try:
            return self._ray.get(ref, timeout=timeout)
        except self._ray.exceptions.GetTimeoutError:
            self._ray.cancel(ref, force=True)
            raise WorkerTimeout(f"no answer within {timeout:g} s; its task was cancelled") \
                from None
        except self._ray.exceptions.RayError as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise WorkerLost(f"its Ray task failed ({type(exc).__name__}: {first})") from None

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
        if self._reaper is not None:  # kills what shutdown left behind, then exits
            self._reaper.stdin.close()
            try:
                self._reaper.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._reaper.kill()
            self._reaper = None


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
    from suite.errors import unknown_name

    raise unknown_name("engine", str(name), ("local", "ray"))
