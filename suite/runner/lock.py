"""One output folder, one writer: an exclusive OS lock on ``DIR/.lock`` for a whole sweep.

The lock is ``fcntl.flock`` on an open file, so the kernel releases it when the holding
process ends in any way (SIGKILL included): a stale lock cannot outlive its sweep. The
holder writes its pid into the file; a second sweep into the same folder is refused with
a :class:`~suite.errors.ReachError` naming that pid. The file itself stays (deleting it
would let a third sweep lock a new file while the second still holds the old one).
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from types import TracebackType

from suite.errors import ReachError

LOCK_NAME = ".lock"


def _holder(fd: int) -> str:
    """The pid written by the lock's holder, or 'unknown' (it may be writing it now)."""
    try:
        text = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
    except OSError:
        return "unknown"
    return text if text.isdigit() else "unknown"


class FolderLock:
    """Exclusive lock of ``folder`` held from :meth:`acquire` (or ``with``) to :meth:`release`."""

    def __init__(self, folder: str | Path, doing: str = "sweep") -> None:
        self.folder = Path(folder)
        self.doing = doing  # what holds it, for the refusal: "another sweep (pid 12) ..."
        self.path = self.folder / LOCK_NAME
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Take the lock or raise :class:`ReachError` naming the pid that holds it."""
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise ReachError(
                f"{self.folder}: cannot create the lock file {self.path} "
                f"({exc.strerror or exc})"
            ) from exc
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = _holder(fd)
            os.close(fd)
            raise ReachError(
                f"{self.folder}: another {self.doing} (pid {pid}) is writing there; wait for "
                "it or choose another folder"
            ) from None
        except OSError as exc:
            os.close(fd)
            raise ReachError(
                f"{self.folder}: cannot lock {self.path} ({exc.strerror or exc})"
            ) from exc
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError as exc:  # no room for the pid (a full disk): nothing can be written
            os.close(fd)
            exc.filename = str(self.path)  # the CLI names the flag that gave the folder
            raise
        self._fd = fd
        return self

    def release(self) -> None:
        """Give the lock back (also done by the kernel when the process ends)."""
        if self._fd is not None:
            fd, self._fd = self._fd, None
            try:
                os.ftruncate(fd, 0)
            except OSError:
                pass
            os.close(fd)  # closing the descriptor releases the flock

    @property
    def held(self) -> bool:
        return self._fd is not None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.release()


def lock_folder(folder: str | Path) -> FolderLock:
    """``FolderLock(folder).acquire()``: hold ``folder`` for this process's sweep."""
    return FolderLock(folder).acquire()
