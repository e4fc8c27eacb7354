"""How often MORE's trust regions bind: per update, is the KL bound or the entropy bound active?

Usage: ``python scripts/bound_activity.py TASK OPTIMIZER SEED BUDGET``, e.g.
``python scripts/bound_activity.py viapoint more-rls 100 6000``. The run is the runner's
(``derive_seeds``, ``build_optimizer``, stop at the ladder's final target). An update counts
as KL-bound when its KL is at least 0.99 epsilon, as entropy-bound when the new entropy is
within 1e-3 nats of the bound beta. When both bind in nearly every update, the trust regions,
not the surrogate, set the search's speed (``docs/lab/more-tuning.md``).
"""

from __future__ import annotations

import sys

from suite.errors import ReachError
from suite.runner import RunSpec, derive_seeds
from suite.runner.execute import build_objective, build_optimizer
from suite.runner.loop import iterate


def activity(task: str, optimizer: str, seed: int, budget: int) -> tuple[int, float, float]:
    """``(updates, fraction KL-bound, fraction entropy-bound)`` of one run."""
    spec = RunSpec(task, optimizer, seed, budget)
    objective_seed, optimizer_seed = derive_seeds(seed)
    obj = build_objective(task, objective_seed)
    opt = build_optimizer(spec, obj, optimizer_seed)
    if not hasattr(opt, "last_update_info"):
        raise ReachError(f"{optimizer} is not a MORE variant")
    updates = kl_bound = entropy_bound = 0
    for _ in iterate(opt, obj, budget, stop_at_final_target=True):
        info = opt.last_update_info
        if not info.get("updated"):
            continue
        updates += 1
        kl_bound += info["kl"] >= 0.99 * opt.epsilon
        # info["entropy"]: the new distribution's entropy, as the update recorded it
        entropy_bound += info.get("beta") is not None and info["entropy"] <= info["beta"] + 1e-3
    if hasattr(obj, "close"):
        obj.close()
    return updates, kl_bound / max(updates, 1), entropy_bound / max(updates, 1)


def main(argv: list[str]) -> int:
    if len(argv) != 5:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    try:
        task, optimizer, seed, budget = argv[1], argv[2], int(argv[3]), int(argv[4])
        n, kl, ent = activity(task, optimizer, seed, budget)
    except (ReachError, ValueError) as exc:
        print(f"bound_activity: {exc}", file=sys.stderr)
        return 2
    print(f"{task} {optimizer} seed {seed}: {n} updates, KL bound active {kl:.0%}, "
          f"entropy bound active {ent:.0%}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
