"""Throughput of the batched objective against its references (``reach bench throughput``).

For each batch size the same controls run through

* ``obj(thetas)``: the objective (DMP + ``mujoco.rollout`` + rewards);
* raw ``mujoco.rollout`` of the same model with the same controls, threads and a
  persistent pool: the physical limit of this machine;
* the dm_control ``Environment`` step loop (timed on a few episodes; it is per-step Python).

Printed as episodes per second and as ratios, with the peak memory of the objective's call
(``tracemalloc``: numpy's buffers are traced; MuJoCo's per-thread ``MjData`` are allocated
once at construction and not counted).
"""

from __future__ import annotations

import argparse
import os
import time
import tracemalloc

import mujoco
import numpy as np
from mujoco import rollout

import suite
from suite.errors import OneLineArgumentParser, int_in
from suite.objectives.reaching import ReachingObjective
from suite.tasks.spec import EPISODE_STEPS


def _best_times(fns, repeats: int) -> list[float]:
    """Best-of-``repeats`` wall time of each function, the functions interleaved so that a
    burst of load from elsewhere hits them alike."""
    best = [np.inf] * len(fns)
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def _dm_control_rate(task: str, controls: np.ndarray) -> float:
    env = suite.load(task)
    env.reset()
    env.step(controls[0, 0])  # warm-up
    t0 = time.perf_counter()
    for episode in controls:
        ts = env.reset()
        for action in episode:
            ts = env.step(action)
            if ts.last():
                break
    return len(controls) / (time.perf_counter() - t0)


def measure(task: str, batch_sizes: list[int], nthread: int, repeats: int, dm_episodes: int):
    """Rows of (batch, obj eps/s, raw eps/s, dm_control eps/s, peak MiB)."""
    rows = []
    with ReachingObjective(task, nthread=nthread) as obj:
        data = [mujoco.MjData(obj.model) for _ in range(nthread)]
        pool = rollout.Rollout(nthread=nthread)
        rng = np.random.default_rng(0)
        try:
            for batch in batch_sizes:
                thetas = rng.normal(0.0, obj.initial_sigma, (batch, obj.dim))
                controls = obj.controls(thetas)
                initial = obj._initial_state[None]  # broadcast by rollout, as in obj
                obj(thetas)  # warm-up: threads started, caches filled
                pool.rollout(obj.model, data, initial, controls, nstep=EPISODE_STEPS)
                t_obj, t_raw = _best_times(
                    [
                        lambda t=thetas: obj(t),
                        lambda i=initial, c=controls: pool.rollout(
                            obj.model, data, i, c, nstep=EPISODE_STEPS
                        ),
                    ],
                    repeats,
                )
                dm_rate = _dm_control_rate(task, controls[:dm_episodes])
                tracemalloc.start()
                obj(thetas)
                peak = tracemalloc.get_traced_memory()[1] / 2**20
                tracemalloc.stop()
                rows.append((batch, batch / t_obj, batch / t_raw, dm_rate, peak))
        finally:
            pool.close()
    return rows


def format_table(task: str, nthread: int, rows) -> str:
    lines = [
        f"task {task}, {nthread} rollout threads, {EPISODE_STEPS} steps per episode",
        "",
        "| batch | obj eps/s | raw rollout eps/s | dm_control eps/s | obj / raw | obj / dm_control "
        "| peak MiB |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for batch, obj_rate, raw_rate, dm_rate, peak in rows:
        lines.append(
            f"| {batch} | {obj_rate:,.0f} | {raw_rate:,.0f} | {dm_rate:,.0f} | "
            f"{obj_rate / raw_rate:.2f}x | {obj_rate / dm_rate:.1f}x | {peak:.1f} |"
        )
    return "\n".join(lines)


MAX_BATCH = 16384  # about 75 KiB of rollout output per episode: 1.2 GiB at this size
MAX_THREADS = 256


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The benchmark's arguments; counts out of their bounds are one-line errors."""
    parser = OneLineArgumentParser(prog="reach bench throughput", description=__doc__)
    parser.add_argument("--task", default="viapoint")
    parser.add_argument("--batch", type=int_in("--batch", 1, MAX_BATCH), nargs="+",
                        default=[64, 256, 1024], help=f"batch sizes (1 to {MAX_BATCH})")
    parser.add_argument("--threads", type=int_in("--threads", 1, MAX_THREADS),
                        default=os.cpu_count() or 1, help="rollout threads")
    parser.add_argument("--repeats", type=int_in("--repeats", 1, 1000), default=9)
    parser.add_argument("--dm-episodes", type=int_in("--dm-episodes", 1, 10000), default=20,
                        help="episodes of the dm_control loop (at most the batch)")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    suite.tasks.get_spec(args.task)  # clear error for unknown names
    rows = measure(args.task, args.batch, args.threads, args.repeats, args.dm_episodes)
    print(format_table(args.task, args.threads, rows))
    return 0
