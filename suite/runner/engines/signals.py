"""Signals of the driver and its workers: SIGTERM handled as Ctrl-C, workers that end
with their parent (``prctl(PR_SET_PDEATHSIG)``, a watchdog thread where that is missing)."""

from __future__ import annotations

import ctypes
import os
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


class SweepInterrupted(KeyboardInterrupt):
    """The driver got SIGINT or SIGTERM (``signum``); handled like Ctrl-C."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


@contextmanager
def interrupt_on_sigterm(*, then_ignore: bool = False) -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`SweepInterrupted` in the main thread; after
    it the previous handler is back.

    ``then_ignore``: after a block that a SIGTERM interrupted, further SIGTERMs are ignored
    instead, for a process on its way out (the ``reach`` command itself) with what it
    finished stored: a second SIGTERM that arrives once the sweep has stopped (``kill`` twice,
    the run in flight already ended) has nothing left to stop, and would otherwise kill the
    process by the default action between its last line and its exit code 143."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    raised = False

    def _raise(signum: int, frame: Any) -> None:
        nonlocal raised
        raised = True
        raise SweepInterrupted(signum)

    previous = signal.signal(signal.SIGTERM, _raise)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_IGN if raised and then_ignore else previous)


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
