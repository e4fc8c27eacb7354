"""Named sweeps for ``reach run PRESET``, written in the ``--config`` TOML format.

=========  ==========================================================================
preset     what it runs
=========  ==========================================================================
quick      the README's main job (minutes on 2 cores): viapoint and viapoint-noisy
           (6,000 episodes), hole (4,000) and rosenbrock-8 (5,000) on instances 1-5,
           seed 0; the thesis's three MORE variants more-rls, more-ls and the original
           MORE as published, more-blr-published, CMA-ES,
           random search and BOBYQA. Instances 1-5 are tuning instances: a first look,
           not a reported result (that is protocol ``v1``: ``reach run v1``)
thesis     the thesis's comparison at its scale: rosenbrock-15 (20,000 evaluations),
           rosenbrock-8 (10,000) and viapoint (10,000 episodes) on the reporting
           instances 11-20, seed 0 (one run per instance); the MORE variants (with the
           pool-free Kalman more-kf), CMA-ES, random search and the model-based
           baselines users would pick (BOBYQA, NGOpt, lq-CMA-ES)
full       every reaching task (10,000 episodes), rosenbrock-8, its noisy variant
           (10,000) and rosenbrock-15 (20,000), sphere-10 (2,000) on the reporting
           instances 11-20, seed 0; every built-in optimiser whose dependencies are
           installed, read from the registry (:data:`more.OPTIMIZERS`) when the preset is
           read (less the cells the reference build skips as too costly,
           :func:`suite.runner.reference.skip_reason`); days on 2 cores
scaling   how cost grows with the policy (issue 20): viapoint and hole of the arm family
           at d = 25, 50, 100, 200 (5x5, 10x5, 20x5, 20x10 links x basis functions) on
           held-out instances 11-15, seed 100; CMA-ES, BOBYQA and the structured
           MORE variants more-ls-lowrank and more-ls-block at every d, the full-quadratic
           MORE variants and lq-CMA-ES at d <= 50 only (module doc, "scaling")
=========  ==========================================================================

Instances follow the protocol's rule (:mod:`suite.runner.protocol`): defaults are tuned on
instances 1-10 (:data:`~suite.runner.protocol.TUNING_INSTANCES`), results are reported on
11 and above. The versioned protocol itself is not a preset: ``reach run v1`` runs it.

Budgets come from measurement: each gives every reaching task a budget at which CMA-ES
reaches the headline target (1 cm) in most seeds, so that the leaderboard ranks. Measured
with today's defaults (``docs/results/budgets.md`` has the tables and commands): on viapoint
CMA-ES reached 1 cm in 20 of 20 seeds within 10,000 episodes (median 3,710, at most
4,501), so 6,000 leaves room and 10,000 more; with 8,000 episodes on seeds 0-2 every MORE
variant and CMA-ES solved viapoint (at most 4,501 episodes), viapoint-noisy (at most
4,429) and hole (at most 2,373; CMA-ES at most 924), and random search none. Rosenbrock
budgets are about twice CMA-ES's median evaluations to 1e-8 (3,485 at d = 8, 10,572 at
d = 15). Budgets are episodes (objective evaluations) per run.

Scaling. Budgets from CMA-ES on instances 2-4, seed 0, at each size
(``docs/results/arm-family.md`` has the table and the commands): on viapoint the budget
is about twice its slowest run to 1 cm (4,157, 8,851, 22,368 and about 52,990 episodes
at d = 25, 50, 100, 200); on hole it is the quick preset's 4,000 at every d, at least 4.6
times CMA-ES's slowest run (858, 702, 685, 678). The MORE variants fit a full quadratic
surrogate of ``D = 1 + d + d(d+1)/2`` features: at d = 50 one ask+tell costs 0.16-1.3 s of CPU, at
d = 100 6-16 s and 0.4-0.6 GB, at d = 200 (D = 20,301) 3.3 GB per matrix
(``docs/results/bench-scaling.md``), so a run of thousands of iterations at d >= 100 takes
hours to days: they run at d = 25 and 50 only. BOBYQA's model is quadratic too, but
its ask+tell stays below 0.1 ms at d = 50. ``lq-cmaes`` (:data:`SCALING_SURROGATE_CMA`)
runs at d <= 50 as well: its surrogate grows to a full quadratic model with the data and
already costs 40-83 ms of CPU per evaluation at d = 25 (issue 20); it was not measured at
d = 50 here. The structured MORE variants ``more-ls-lowrank`` and ``more-ls-block``
(:data:`SCALING_STRUCTURED`) fit ``O(d)`` coefficients and cost 2-40 ms per ask+tell up to
d = 200; they were the best MORE rows of the held-out boards at d = 50 and 100
(``docs/results/heldout-structured.md``), so they run at every d.
"""

from __future__ import annotations

import tomllib

from more import OPTIMIZERS
from more.registry import is_available
from suite.errors import ReachError, unknown_name
from suite.objectives import check_name
from suite.runner.config import SweepConfig, parse_config
from suite.runner.reference import skip_reason

BASELINES = ["more-rls", "more-ls", "more-blr-published", "cmaes", "random"]
THESIS_FUTURE_WORK = ["more-kf"]  # the pool-free Kalman surrogate (thesis 6.2)
MODEL_BASED = ["bobyqa", "ngopt", "lq-cmaes"]

SCALING_EVERY_D = ["cmaes", "bobyqa"]  # optimisers of every size of the scaling preset
SCALING_STRUCTURED = ["more-ls-lowrank", "more-ls-block"]  # every d: O(d) coefficients
SCALING_SURROGATE_CMA = ["lq-cmaes"]  # d <= 50 only: a full quadratic model too (module doc)
SCALING_MORE = ["more-rls", "more-kf", "more-ls", "more-blr-published"]  # d <= 50 only (module doc)
SCALING_SIZES = {  # d -> (viapoint task, its budget, hole task, its budget)
    25: ("viapoint", 10000, "hole", 4000),
    50: ("viapoint-10x5", 20000, "hole-10x5", 4000),
    100: ("viapoint-20x5", 50000, "hole-20x5", 4000),
    200: ("viapoint-20x10", 100000, "hole-20x10", 4000),
}


def _scaling() -> str:
    """The scaling preset's TOML: one sweep per task and size."""
    out = ['description = "arm family d = 25-200: viapoint and hole, held-out instances 11-15"',
           'seeds = "100"', 'instances = "11-15"']
    for d, (via, via_budget, hole_task, hole_budget) in SCALING_SIZES.items():
        optimizers = (SCALING_EVERY_D + SCALING_STRUCTURED
                      + (SCALING_SURROGATE_CMA + SCALING_MORE if d <= 50 else []))
        for task, budget in ((via, via_budget), (hole_task, hole_budget)):
            out += ["", "[[sweep]]", f"tasks = [{task!r}]", f"budget = {budget}",
                    f"optimizers = {optimizers!r}"]
    return "\n".join(out) + "\n"


def _builtins_at(dim: int) -> list[str]:
    """Every built-in optimiser of the registry (dependencies installed) that the reference
    roster runs at ``dim`` (:func:`suite.runner.reference.skip_reason`)."""
    return [n for n in OPTIMIZERS if is_available(n) and skip_reason(n, dim) is None]


PRESETS: dict[str, str] = {
    "quick": f"""
description = "reaching tasks and Rosenbrock-8, MORE variants, CMA-ES, BOBYQA, random; 5 instances"
seeds = "0"
instances = "1-5"
optimizers = {BASELINES + ["bobyqa"]!r}

[[sweep]]
tasks = ["viapoint", "viapoint-noisy"]
budget = 6000

[[sweep]]
tasks = ["hole"]
budget = 4000

[[sweep]]
tasks = ["rosenbrock-8"]
budget = 5000
""",
    "thesis": f"""
description = "the thesis's comparison: Rosenbrock-15, Rosenbrock-8, via-point; instances 11-20"
seeds = "0"
instances = "11-20"
optimizers = {BASELINES + THESIS_FUTURE_WORK + MODEL_BASED!r}

[[sweep]]
tasks = ["rosenbrock-15"]
budget = 20000

[[sweep]]
tasks = ["rosenbrock-8"]
budget = 10000

[[sweep]]
tasks = ["viapoint"]
budget = 10000
""",
    "full": f"""
description = "every reaching task and the Rosenbrock family, every built-in optimiser (days)"
seeds = "0"
instances = "11-20"

[[sweep]]
tasks = ["viapoint", "hole", "viapoint-noisy"]
budget = 10000

[[sweep]]
tasks = ["rosenbrock-8", "rosenbrock-8-noisy"]
budget = 10000
optimizers = {_builtins_at(8)!r}

[[sweep]]
tasks = ["rosenbrock-15"]
budget = 20000

[[sweep]]
tasks = ["sphere-10"]
budget = 2000
""",
    "scaling": _scaling(),
}


def _is_objective(name: object) -> bool:
    """Whether ``name`` is a task or a test function (``sphere-3``), without building it."""
    try:
        check_name(name)
    except ValueError:
        return False
    return True


def preset(name: str) -> SweepConfig:
    """The preset sweep ``name``; unknown names raise a ReachError with close matches."""
    if name not in PRESETS:
        error = unknown_name("preset", str(name), PRESETS)
        if _is_objective(name):  # `reach run viapoint`: a task where a preset goes
            error = ReachError(f"{error}; to run the task {name!r}, give --tasks {name}")
        raise error
    return parse_config(tomllib.loads(PRESETS[name]), name, f"preset {name!r}")


__all__ = ["PRESETS", "preset"]
