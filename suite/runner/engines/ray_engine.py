"""The Ray engine (each run a Ray task) and the check of a ``--address`` before Ray is
asked: a TCP connection and gRPC's HTTP/2 handshake, within a deadline."""

from __future__ import annotations

import os
import socket
import subprocess
import threading
import time
from typing import Any
from urllib.parse import urlsplit

from suite.errors import ReachError
from suite.runner.engines.common import (
    SINGLE_THREAD_ENV,
    Batch,
    WorkerLost,
    WorkerTimeout,
    cap_workers,
    failed_result,
)
from suite.runner.engines.reaper import _children, _start_reaper
from suite.runner.execute import RunResult, execute_run
from suite.runner.spec import RunSpec

CONNECT_TIMEOUT_SECONDS = 10.0  # --address: how long to wait for the cluster to answer
INIT_TIMEOUT_SECONDS = 120.0  # --address: how long ray.init may take once it answered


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


SHOWN_REPLY_CHARS = 60  # of another server's reply, quoted in the refusal


def _first_line(reply: bytes) -> str:
    """The start of a reply's first line, printable (an HTML page's first line, not the
    page with its newlines escaped)."""
    line = reply.replace(b"\r", b"\n").split(b"\n", 1)[0].strip()
    text = "".join(c if c.isprintable() else "?" for c in line.decode("ascii", "replace"))
    return text if len(text) <= SHOWN_REPLY_CHARS else text[:SHOWN_REPLY_CHARS] + "..."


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
        return f"it answered {_first_line(head)!r}, not HTTP/2 (gRPC)"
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


def _init_within(ray: Any, kwargs: dict[str, Any], address: str, timeout: float) -> None:
    """``ray.init(**kwargs)`` with a deadline: a server that passed :func:`check_address`
    (it speaks gRPC) but is no Ray cluster that answers keeps ``ray.init`` waiting for
    minutes; past ``timeout`` seconds the sweep is refused (the waiting thread is left to
    the process's end)."""
    outcome: dict[str, BaseException] = {}

    def init() -> None:
        try:
            ray.init(**kwargs)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            outcome["error"] = exc

    thread = threading.Thread(target=init, name="ray.init", daemon=True)
    thread.start()
    thread.join(timeout)
    if thread.is_alive():
        raise ReachError(
            f"address {address}: the server there answers gRPC but Ray did not connect "
            f"within {timeout:g} s (ray.init); check that it is a Ray cluster's address "
            "(HOST:6379 or ray://HOST:10001) and that the cluster is up"
        )
    if "error" in outcome:
        raise outcome["error"]


def _ray_execute(spec: RunSpec, token: int, sink: Any) -> RunResult:
    os.environ.update(SINGLE_THREAD_ENV)
    return execute_run(spec, sink, token)


class RayEngine:
    """Each run is a Ray task (``num_cpus=1``) on ``ray.init(address=address)``.

    Without ``address`` a local Ray instance with ``num_cpus=workers`` is started (and
    shut down by :meth:`close`); with one, ``workers`` defaults to the cluster's CPUs.
    Records stream back through a ``ray.util.queue.Queue``.
    """

    def __init__(self, workers: int | None = None, address: str | None = None,
                 init_timeout: float = INIT_TIMEOUT_SECONDS) -> None:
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
                if address and _address_endpoint(address) is not None:
                    _init_within(ray, kwargs, address, init_timeout)
                else:  # no address, or auto/local: in this thread (Ray's SIGTERM handler
                    # is set only from the main thread, and warns otherwise)
                    ray.init(**kwargs)
            except ReachError:
                raise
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
