"""Population sizes shared by MORE and the baselines (a neutral module: it stands on none)."""

from __future__ import annotations

import math


def default_samples(dim: int) -> int:
    """CMA-ES's population size ``4 + floor(3 ln d)`` (Hansen 2006)."""
    return 4 + int(3 * math.log(dim))
