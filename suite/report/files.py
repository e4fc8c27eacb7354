"""File names of what a results folder holds: one rule for plots, exports and renders."""

from __future__ import annotations

import re


def safe_name(text: str) -> str:
    """``text`` as a file-name part: runs of anything but letters, digits, ``.-_`` -> ``-``."""
    return re.sub(r"[^A-Za-z0-9._-]+", "-", str(text)).strip("-") or "unnamed"
