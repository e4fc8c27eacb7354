"""Evaluations each optimiser needs to hit a task's target, over seeds: a markdown table.

Rosenbrock (``rosenbrock-8``, ``rosenbrock-15``): evaluations until the best sample has
``f < 1e-8`` (the functions are noise-free, ``f = -return``).  Reaching tasks
(``viapoint``): episodes until the best episode is within 1 cm of every waypoint
(``obj.evaluate(X).solved``).  A run stops at the target, before an iteration that would
pass its budget (as ``reach run``) or when the optimiser stops; ``ngopt`` is told the
budget.  One process, one rollout thread.

    .venv/bin/python scripts/baseline_efficiency.py --tasks rosenbrock-8:20000 \
        rosenbrock-15:40000 --optimizers bobyqa ngopt cmaes --seeds 0-9
    .venv/bin/python scripts/baseline_efficiency.py --tasks viapoint:3000 \
        --optimizers bobyqa --seeds 0-4
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
import warnings

os.environ.setdefault("MUJOCO_GL", "egl")
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core per run, like the runner's workers

import numpy as np  # noqa: E402

import suite  # noqa: E402
from more import make_optimizer  # noqa: E402
from suite.objectives.targets import is_reaching_task  # noqa: E402

TARGET = 1e-8

# nevergrad's meta-model line searches (scipy) overflow harmlessly, thousands of times a run
warnings.filterwarnings("ignore", category=RuntimeWarning, module=r"scipy\.optimize")
warnings.filterwarnings("ignore", category=RuntimeWarning, module=r"nevergrad")


def solved_flags(obj, X: np.ndarray, reaching: bool) -> tuple[np.ndarray, np.ndarray]:
    """Returns and whether each evaluation hit the target."""
    if reaching:
        result = obj.evaluate(X)
        returns, solved = (
            (result.returns, result.solved) if hasattr(result, "solved") else result
        )
        return np.asarray(returns), np.asarray(solved, dtype=bool)
    returns = obj(X)
    return returns, -returns < TARGET


def run(task: str, name: str, seed: int, budget: int) -> tuple[int | None, int, float]:
    """``(evaluations to the target or None, evaluations spent, seconds)`` of one run."""
    reaching = is_reaching_task(task)
    obj = suite.objective(task, seed=seed, **({"nthread": 1} if reaching else {}))
    opt = make_optimizer(
        name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=seed,
        budget=budget,
    )  # fmt: skip
    spent, hit, t0 = 0, None, time.perf_counter()
    while opt.stop() is None:
        X = opt.ask()
        if spent + len(X) > budget:  # as the runner: never a partial iteration
            break
        returns, solved = solved_flags(obj, X, reaching)
        if solved.any():
            hit = spent + int(np.argmax(solved)) + 1
            spent = hit
            break
        opt.tell(X, returns)
        spent += len(X)
    if hasattr(opt, "close"):
        opt.close()
    if hasattr(obj, "close"):
        obj.close()
    return hit, spent, time.perf_counter() - t0


def parse_seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", required=True, metavar="TASK:BUDGET")
    parser.add_argument("--optimizers", nargs="+", default=["bobyqa", "ngopt", "cmaes"])
    parser.add_argument("--seeds", default="0-9")
    args = parser.parse_args(argv)
    seeds = parse_seeds(args.seeds)
    rows = []
    for item in args.tasks:
        task, _, budget_text = item.partition(":")
        budget = int(budget_text)
        for name in args.optimizers:
            hits, seconds = [], []
            for seed in seeds:
                hit, spent, sec = run(task, name, seed, budget)
                hits.append(hit)
                seconds.append(sec)
                print(f"{task} {name} seed {seed}: {hit if hit else 'not solved'} "
                      f"({spent} evaluations, {sec:.1f} s)", file=sys.stderr, flush=True)
            ok = [h for h in hits if h is not None]
            median = f"{statistics.median(ok):,.0f}" if ok else "-"
            spread = f"{min(ok):,}-{max(ok):,}" if ok else "-"
            rows.append((task, budget, name, f"{len(ok)}/{len(hits)}", median, spread,
                         f"{statistics.median(seconds):.1f}"))
    print("| task | budget | optimiser | solved | median evaluations | range | median s/run |")
    print("|---|---:|---|---:|---:|---:|---:|")
    for row in rows:
        print("| " + " | ".join(str(c) for c in row) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
