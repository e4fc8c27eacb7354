"""Files of renders appear under their final names only when complete.

Every image and video is written to a hidden temporary file in the same folder and
renamed (``os.replace``, atomic on one file system) once it is whole. An exception while
writing, ``KeyboardInterrupt`` (Ctrl-C) included, removes the temporary file, so an
interrupted render leaves either the previous file or none, never a truncated one.

A render killed outright (SIGKILL) cannot remove its temporary file; the writer's pid is
part of the name, and the next render into the folder (:func:`prepare_out_dir`) removes
the partial files of writers that are gone (:func:`remove_stale_partials`), only those,
and only once they have been left alone for :data:`STALE_SECONDS`.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from renders.gl import RenderError

PARTIAL = ".partial"  # part of the temporary names: ``.<stem>.<pid>-<random>.partial<suffix>``
STALE_SECONDS = 60.0  # a partial file untouched this long, of a writer that is gone, is stale
LEGACY_STALE_SECONDS = 3600.0  # the same for names without a pid (before issue 30)
_PARTIAL_NAME = re.compile(r"^\..+\.(?:(?P<pid>\d+)-)?[0-9a-f]{8}\.partial(?:\.[A-Za-z0-9]+)?$")


@contextlib.contextmanager
def writing(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` to write; on success it becomes ``path``.

    The temporary name keeps the suffix (writers that pick the format by it, such as
    FFmpeg's container, see the real one).
    """
    path = Path(path)
    # not mkstemp: the writer creates the file, with the permissions of any other file
    tmp = path.with_name(f".{path.stem}.{os.getpid()}-{secrets.token_hex(4)}{PARTIAL}"
                         f"{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process: running
        return True
    return True


def remove_stale_partials(folder: str | Path) -> list[Path]:
    """Remove the temporary files that killed renders left in ``folder``; those removed.

    Only names that :func:`writing` makes, whose writer (the pid in the name) is not
    running on this machine and which nobody touched for :data:`STALE_SECONDS` (a
    writer on another machine sharing the folder keeps its file fresh); names of older
    versions, without a pid, after :data:`LEGACY_STALE_SECONDS`.
    """
    removed = []
    now = time.time()
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = _PARTIAL_NAME.match(entry.name)
        if m is None or not entry.is_file(follow_symlinks=False):
            continue
        pid = m["pid"]
        if pid is not None and int(pid) == os.getpid():
            continue
        try:
            age = now - entry.stat(follow_symlinks=False).st_mtime
        except OSError:
            continue
        stale = (age >= STALE_SECONDS and not _running(int(pid))) if pid is not None else (
            age >= LEGACY_STALE_SECONDS)
        if stale:
            try:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
            except OSError:
                pass
    return removed


def prepare_out_dir(path: str | Path, what: str = "output folder") -> Path:
    """Create ``path`` (and parents), check that files can be written in it, and remove the
    partial files of renders killed there (:func:`remove_stale_partials`).

    Raises:
        RenderError: one line naming the folder and the reason (not a folder, no permission).
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".write-test-"):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise RenderError(f"{what} {path}: cannot write there ({reason})") from None
    remove_stale_partials(path)
    return path
