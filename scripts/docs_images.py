"""The task pictures of ``docs/index.md``: one small overlay per task, by the suite's renderer.

Each picture is a learned movement of the task: CMA-ES (the ``cmaes`` package through
:func:`more.make_optimizer`), seed 0, run through the suite's loop
(:func:`suite.runner.loop.iterate`) until an episode is within 1 mm of every target (the
ladder's final target) or the budget is spent; the episode of the best return is
replayed and drawn by :func:`suite.report.movies.render_theta` (the path of ``reach
render --theta``).
Noisy tasks are drawn with noise seed 0.

    .venv/bin/python scripts/docs_images.py [--out docs/images] [--size 320]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

import suite  # noqa: E402
from more import make_optimizer  # noqa: E402
from suite.report.movies import render_theta  # noqa: E402
from suite.runner.loop import iterate  # noqa: E402
from suite.tasks import TASKS  # noqa: E402

BUDGET = 10_000


def learned_theta(task: str, seed: int = 0) -> tuple[np.ndarray, int]:
    """CMA-ES's best weights on ``task`` and the episodes it took."""
    obj = suite.objective(task, seed=seed)
    try:
        opt = make_optimizer("cmaes", dim=obj.dim, mean=obj.initial_mean,
                             sigma=obj.initial_sigma, seed=seed)
        loop = iterate(opt, obj, budget=BUDGET, ladder=obj.ladder, stop_at_final_target=True)
        for _ in loop:
            pass
        return np.asarray(loop.best_theta), loop.episodes
    finally:
        obj.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="docs/images", help="folder (default docs/images)")
    parser.add_argument("--size", type=int, default=320, help="overlay side in pixels")
    args = parser.parse_args(argv)
    out = Path(args.out)
    for task in TASKS:
        theta, episodes = learned_theta(task)
        (path,) = render_theta(task, theta, out, stem=task, video=False, seed=0,
                               overlay_size=(args.size, args.size))
        print(f"{path}: cmaes seed 0, {episodes} episodes", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
