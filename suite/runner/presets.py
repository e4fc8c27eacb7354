"""Named sweeps for ``reach run PRESET``, written in the ``--config`` TOML format.

=========  ==========================================================================
preset     what it runs (every optimiser of ``more.OPTIMIZERS``)
=========  ==========================================================================
quick      the README's main job, about 1.5 minutes on 2 cores: viapoint, hole,
           viapoint-noisy (1,500 episodes each) and rosenbrock-8 (5,000), seeds 0-2
thesis     the thesis' comparison: rosenbrock-15 (20,000 evaluations), rosenbrock-8
           (10,000) and viapoint (3,000 episodes), seeds 0-9
full       every reaching task (5,000 episodes), rosenbrock-8/-15 and the noisy
           rosenbrock-8 (10,000 / 20,000 / 10,000), sphere-10 (2,000), seeds 0-9
=========  ==========================================================================

Budgets are episodes (objective evaluations) per run. A reaching episode costs about
1.5 ms on one core (one rollout thread); MORE's surrogate fits and dual add about 5-140 ms
per iteration, depending on surrogate and dimension.
"""

from __future__ import annotations

import tomllib

from suite.errors import unknown_name
from suite.runner.config import SweepConfig, parse_config

PRESETS: dict[str, str] = {
    "quick": """
description = "all reaching tasks and Rosenbrock-8, every optimiser, 3 seeds (minutes)"
seeds = "0-2"

[[sweep]]
tasks = ["viapoint", "hole", "viapoint-noisy"]
budget = 1500

[[sweep]]
tasks = ["rosenbrock-8"]
budget = 5000
""",
    "thesis": """
description = "the thesis' comparison: Rosenbrock-15, Rosenbrock-8, via-point; 10 seeds"
seeds = "0-9"

[[sweep]]
tasks = ["rosenbrock-15"]
budget = 20000

[[sweep]]
tasks = ["rosenbrock-8"]
budget = 10000

[[sweep]]
tasks = ["viapoint"]
budget = 3000
""",
    "full": """
description = "every reaching task and the Rosenbrock family, 10 seeds (hours)"
seeds = "0-9"

[[sweep]]
tasks = ["viapoint", "hole", "viapoint-noisy"]
budget = 5000

[[sweep]]
tasks = ["rosenbrock-8", "rosenbrock-8-noisy"]
budget = 10000

[[sweep]]
tasks = ["rosenbrock-15"]
budget = 20000

[[sweep]]
tasks = ["sphere-10"]
budget = 2000
""",
}


def preset(name: str) -> SweepConfig:
    """The preset sweep ``name``; unknown names raise a ReachError with close matches."""
    if name not in PRESETS:
        raise unknown_name("preset", str(name), PRESETS)
    return parse_config(tomllib.loads(PRESETS[name]), name, f"preset {name!r}")


__all__ = ["PRESETS", "preset"]
