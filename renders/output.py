"""Files of renders appear under their final names only when complete.

Every image and video is written to a hidden temporary file in the same folder and
renamed (``os.replace``, atomic on one file system) once it is whole. An exception while
writing, ``KeyboardInterrupt`` (Ctrl-C) included, removes the temporary file, so an
interrupted render leaves either the previous file or none, never a truncated one.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import tempfile
from collections.abc import Iterator
from pathlib import Path

from renders.gl import RenderError

PARTIAL = ".partial"  # part of the temporary names: ``.<stem>.<random>.partial<suffix>``


@contextlib.contextmanager
def writing(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` to write; on success it becomes ``path``.

    The temporary name keeps the suffix (writers that pick the format by it, such as
    FFmpeg's container, see the real one).
    """
    path = Path(path)
    # not mkstemp: the writer creates the file, with the permissions of any other file
    tmp = path.with_name(f".{path.stem}.{secrets.token_hex(4)}{PARTIAL}{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def prepare_out_dir(path: str | Path, what: str = "output folder") -> Path:
    """Create ``path`` (and parents) and check that files can be written in it.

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
    return path
