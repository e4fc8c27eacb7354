"""Benchmark every registered optimiser side by side on Rosenbrock (``reach bench optimizers``).

For each dimension (default 8 and 15) and seed (default 10 seeds) every optimiser runs
until its budget of evaluations, ``stop()``, or until both its mean and its best sample
reach ``f < 1e-8``.  Reported per optimiser: median [IQR] evaluations until the *mean*
of the search distribution first has ``f < 1, 1e-2, 1e-4, 1e-8`` (checked after every
``tell``; the check's evaluation is not counted), the success rate at ``1e-8``, the same
for the *best sample* at ``1e-8``, and the optimiser's own wall time per iteration
(``ask`` + ``tell``, objective excluded).  A separate timing run measures that wall
time at ``d = 25`` (default ``--time-dims 15 25``).  Medians count unsuccessful runs as
infinite (printed ``-`` when more than half failed).
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from more import OPTIMIZERS, make_optimizer
from suite.errors import ReachError
from suite.objectives.testfunctions import make_test_function
from suite.runner.config import MAX_BUDGET, MAX_SEED
from suite.runner.loop import iterate
from suite.runner.spec import derive_seeds

THRESHOLDS = (1.0, 1e-2, 1e-4, 1e-8)
DEFAULT_BUDGET = {8: 15_000, 15: 25_000}


def _budget(dim: int, budget: int | None) -> int:
    return budget if budget is not None else DEFAULT_BUDGET.get(dim, 1500 * dim)


def run_one(task: tuple[str, str, int, int]) -> dict:
    """One run: evaluations to each threshold (mean and best sample), time per iteration.

    The run is the runner's: :func:`suite.runner.loop.iterate`, with the optimiser seeded
    by ``derive_seeds(seed)`` exactly as ``reach run --seeds`` seeds it, so seed ``s`` here
    is the optimiser stream of seed ``s`` in a sweep.
    """
    opt_name, fn_name, seed, budget = task
    obj = make_test_function(fn_name)
    _, optimizer_seed = derive_seeds(seed)
    opt = make_optimizer(
        opt_name, dim=obj.dim, mean=obj.initial_mean, sigma=obj.initial_sigma,
        seed=optimizer_seed,
    )
    hits_mean: dict[float, int] = {}
    loop = iterate(opt, obj, budget)
    for record in loop:
        f_mean = float(obj.f(np.asarray(opt.mean)[None])[0])  # not counted as an evaluation
        for th in THRESHOLDS:
            if f_mean < th and th not in hits_mean:
                hits_mean[th] = record.episodes
        if THRESHOLDS[-1] in hits_mean and loop.solved_at is not None:
            break
    return {
        "optimizer": opt_name,
        "function": fn_name,
        "seed": seed,
        "hits": hits_mean,
        "best_hit": loop.solved_at,
        "ms_per_iter": 1e3 * loop.time_optimizer / max(loop.iterations, 1),
        "evals": loop.episodes,
    }


WARM_UP_ITERATIONS = 5


def time_one(task: tuple[str, int, int]) -> float:
    """Milliseconds per ask+tell(+stop) after the warm-up (first fits, caches), over
    ``iterations`` iterations on Rosenbrock-``dim``."""
    opt_name, dim, iterations = task
    obj = make_test_function(f"rosenbrock-{dim}")
    opt = make_optimizer(opt_name, dim=dim, mean=obj.initial_mean, sigma=obj.initial_sigma,
                         seed=derive_seeds(0)[1])
    loop = iterate(opt, obj, MAX_BUDGET)
    start, counted = 0.0, 0
    for record in loop:
        if record.iteration + 1 == WARM_UP_ITERATIONS:
            start = loop.time_optimizer
        elif record.iteration + 1 > WARM_UP_ITERATIONS:
            counted += 1
        if record.iteration + 1 >= iterations:
            break
    return 1e3 * (loop.time_optimizer - start) / max(counted, 1)


def _median_iqr(values: list[float]) -> str:
    arr = np.array(values, dtype=float)
    if np.sum(np.isfinite(arr)) * 2 <= len(arr):
        return "-"
    q1, med, q3 = np.percentile(arr, [25, 50, 75])
    fmt = lambda v: "inf" if not math.isfinite(v) else f"{v:.0f}"  # noqa: E731
    return f"{fmt(med)} [{fmt(q1)}-{fmt(q3)}]"


def table(results: list[dict], optimizers: list[str], fn_name: str) -> str:
    """Markdown table for one function."""
    head = (
        ["optimiser"]
        + [f"mean f<{t:g}" for t in THRESHOLDS]
        + ["success (mean)", "best sample f<1e-8", "success (best)", "ms/iter"]
    )
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name in optimizers:
        rs = [r for r in results if r["optimizer"] == name and r["function"] == fn_name]
        if not rs:
            continue
        cells = [name]
        for th in THRESHOLDS:
            cells.append(_median_iqr([r["hits"].get(th, math.inf) for r in rs]))
        ok = sum(THRESHOLDS[-1] in r["hits"] for r in rs)
        cells.append(f"{ok}/{len(rs)}")
        cells.append(_median_iqr([r["best_hit"] or math.inf for r in rs]))
        cells.append(f"{sum(r['best_hit'] is not None for r in rs)}/{len(rs)}")
        cells.append(f"{np.median([r['ms_per_iter'] for r in rs]):.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _csv(value: str, kind) -> list:
    return [kind(v) for v in value.split(",") if v.strip()]


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="reach bench optimizers", description=__doc__.split("\n")[0])
    p.add_argument("--dims", default="8,15", help="Rosenbrock dimensions (default 8,15)")
    p.add_argument("--seeds", type=int, default=10, help="seeds per optimiser (default 10)")
    p.add_argument(
        "--first-seed",
        type=int,
        default=0,
        help="seeds are first-seed .. first-seed + seeds - 1 (default 0): check defaults "
        "on seeds they were not chosen on",
    )
    p.add_argument(
        "--budget",
        type=int,
        default=None,
        help="evaluations per run (default 15000 at d=8, 25000 at d=15, 1500 d else)",
    )
    p.add_argument(
        "--optimizers",
        default=",".join(OPTIMIZERS),
        help=f"comma-separated (default all: {','.join(OPTIMIZERS)})",
    )
    p.add_argument("--time-dims", default="15,25", help="dimensions of the timing runs")
    p.add_argument(
        "--time-iterations", type=int, default=60, help="iterations per timing run (default 60)"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=min(2, os.cpu_count() or 1),
        help="processes over runs (default 2)",
    )
    return p.parse_args(argv)


def _check_bounds(args: argparse.Namespace, dims: list[int]) -> None:
    """One-line errors for numbers outside what the benchmark can run."""
    checks = [
        ("--seeds", args.seeds, 1, 10_000),
        ("--first-seed", args.first_seed, 0, MAX_SEED - args.seeds),
        ("--time-iterations", args.time_iterations, WARM_UP_ITERATIONS + 1, 100_000),
        ("--workers", args.workers, 1, os.cpu_count() or 1),
    ]
    if args.budget is not None:
        checks.append(("--budget", args.budget, 1, MAX_BUDGET))
    checks += [("--dims", d, 2, 1000) for d in dims]
    for flag, value, lo, hi in checks:
        if not lo <= value <= hi:
            raise ReachError(f"{flag}: expected an integer in {lo}..{hi}, got {value}")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print markdown tables; returns the exit code."""
    args = parse_args(argv)
    try:
        dims = _csv(args.dims, int)
        tdims = _csv(args.time_dims, int)
    except ValueError as exc:
        raise ReachError(f"--dims/--time-dims: expected comma-separated integers ({exc})") from exc
    optimizers = _csv(args.optimizers, str)
    for name in optimizers:
        make_optimizer(name, dim=2)  # validates names (ValueError with close matches)
    _check_bounds(args, dims + tdims)
    tasks = [
        (o, f"rosenbrock-{d}", s, _budget(d, args.budget))
        for d in dims
        for o in optimizers
        for s in range(args.first_seed, args.first_seed + args.seeds)
    ]
    print(f"seeds {args.first_seed}-{args.first_seed + args.seeds - 1}: optimiser streams as in "
          "`reach run --seeds` (derive_seeds), so a run here repeats that sweep's run")
    t0 = time.perf_counter()
    # Workers are spawned with single-threaded BLAS: the optimisers' matrices are small
    # (D = 351 at d = 25), where OpenBLAS threads cost more than they bring, and the
    # processes already use the cores.  Spawned children read the variable at start.
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=max(1, args.workers), mp_context=ctx) as pool:
        results = list(pool.map(run_one, tasks, chunksize=1))
    # timing runs one at a time (one worker) so that they do not compete for the cores
    ttasks = [(o, d, args.time_iterations) for d in tdims for o in optimizers]
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        timings = dict(zip([(o, d) for o, d, _ in ttasks], pool.map(time_one, ttasks), strict=True))
    for d in dims:
        print(
            f"\n### Rosenbrock-{d}: evaluations, median [IQR] over {args.seeds} seeds, "
            f"budget {_budget(d, args.budget)}\n"
        )
        print(table(results, optimizers, f"rosenbrock-{d}"))
    if tdims:
        print("\n### Optimiser wall time per iteration (ask + tell, objective excluded), ms\n")
        print("| optimiser | " + " | ".join(f"d={d}" for d in tdims) + " |")
        print("|---|" + "---|" * len(tdims))
        for o in optimizers:
            print(f"| {o} | " + " | ".join(f"{timings[(o, d)]:.2f}" for d in tdims) + " |")
    print(f"\ntotal wall time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
