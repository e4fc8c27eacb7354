"""Output folders and file names of renders."""

from __future__ import annotations

import tempfile
from pathlib import Path

from suite.errors import ReachError


def prepare_out_dir(path: str | Path, what: str = "output folder") -> Path:
    """Create ``path`` (and parents) and check that files can be written in it.

    Raises:
        ReachError: one line naming the folder and the reason (not a folder, no permission).
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".write-test-"):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ReachError(f"{what} {path}: cannot write there ({reason})") from None
    return path
