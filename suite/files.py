"""Files that appear whole or not at all, and I/O errors in one line naming their path.

:func:`write_whole` writes a hidden temporary file beside the target, flushes it to disk
and renames it (``os.replace``, atomic on one file system): a reader sees the old file or
the new one, never a part. :func:`io_error` turns an ``OSError`` into the
:class:`~suite.errors.ReachError` line of the argument that named the path, in the words
of its cause (``no space left on the device of OUT``, ``OUT/x is a file, not a folder``).
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

from suite.errors import ReachError

TEMP_SUFFIX = ".tmp"


def temporary_name(path: Path) -> Path:
    """The hidden temporary name of ``path`` while it is written (the writer's pid in it)."""
    return path.with_name(f".{path.name}.{os.getpid()}{TEMP_SUFFIX}")


def _blocking_file(path: Path) -> Path | None:
    """The first component of ``path`` that exists and is not a folder (None: none)."""
    for part in [*reversed(path.parents), path]:
        if part.exists() and not part.is_dir():
            return part
    return None


def io_error(argument: str, path: str | Path, exc: OSError,
             given: str | Path | None = None) -> ReachError:
    """One line for ``exc``, raised while writing ``path``; ``argument`` is the flag whose
    value ``given`` (default ``path``) led there."""
    path = Path(path)
    code = exc.errno
    if code == errno.ENOSPC or code == errno.EDQUOT:
        why = f"no space left on the device of {path}"
    elif code in (errno.ENOTDIR, errno.EEXIST) and _blocking_file(path.parent) is not None:
        why = f"{_blocking_file(path.parent)} is a file, not a folder"
    elif code == errno.EEXIST or (code == errno.ENOTDIR and path.exists()
                                  and not path.is_dir()):
        why = f"{path} is a file, not a folder"
    elif code == errno.EROFS:
        why = f"{path} is on a read-only file system"
    elif code in (errno.EACCES, errno.EPERM):
        why = f"no permission to write {path}"
    else:
        why = f"cannot write {path} ({exc.strerror or exc})"
    return ReachError(f"{argument} {given or path}: {why}" if argument else why)


def make_folder(path: str | Path, argument: str) -> Path:
    """Create the folder ``path`` (and its parents); one line naming ``argument`` if not."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise io_error(argument, path, exc) from None
    return path


def write_whole(path: str | Path, data: bytes | str, argument: str = "") -> Path:
    """Write ``data`` to ``path`` so that it appears whole or not at all (see the module
    doc); an ``OSError`` becomes one line naming ``argument`` and the path."""
    path = Path(path)
    tmp = temporary_name(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    try:
        with open(tmp, "wb") as f:
            f.write(raw)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise io_error(argument, path, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def remove_stale_temporaries(folder: Path) -> list[Path]:
    """Remove the temporaries of :func:`write_whole` in ``folder`` whose writer is gone."""
    removed = []
    for tmp in folder.glob(f".*{TEMP_SUFFIX}"):
        pid = tmp.name[: -len(TEMP_SUFFIX)].rsplit(".", 1)[-1]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            tmp.unlink(missing_ok=True)
            removed.append(tmp)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def remove_new_folder(folder: Path) -> None:
    """Remove ``folder``, made by a command that then failed, if it holds nothing but a
    lock file and temporaries (a refused command leaves no folder behind)."""
    for entry in list(folder.iterdir()) if folder.is_dir() else []:
        if entry.name == ".lock" or entry.name.endswith(TEMP_SUFFIX):
            entry.unlink(missing_ok=True)
    try:
        folder.rmdir()
    except OSError:  # something else is in it: leave it
        pass
