"""Render episodes to files: one weight vector, or the best runs of a results folder.

Files of one episode (``stem`` = ``<task>_<optimiser>`` for results):
``<stem>_overlay.png`` (the movement overlay), ``<stem>.mp4`` (real time, H.264) and
``<stem>.gif`` (small, for a README); plus one ``<task>_sheet.png`` per task of a results
folder. Test-function runs (no arm, no episode) are skipped without a word.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import suite
from renders.arm import ArmRenderer
from renders.overlay import episode_title, render_overlay, save_overlay
from renders.paths import prepare_out_dir
from renders.sheet import SheetPanel, render_sheet
from renders.video import save_video
from suite.errors import ReachError, unknown_name
from suite.objectives import ReachingObjective
from suite.report.files import safe_name
from suite.runner.store import best_per_task, open_results
from suite.tasks import TASKS, get_spec

RENDERS_DIR = "renders"
OVERLAY_SIZE = (600, 600)
VIDEO_SIZE = (480, 480)


def parse_size(text: str) -> tuple[int, int]:
    """``"640x480"`` -> ``(640, 480)``; anything else is a ValueError naming the input."""
    try:
        w, h = (int(x) for x in str(text).lower().split("x"))
    except ValueError:
        raise ValueError(f"size: expected WIDTHxHEIGHT like 640x480, got {text!r}") from None
    return w, h


def task_objective(task: str, dim: int, seed: int | None = None):
    """The objective of ``task`` for a weight vector of ``dim`` numbers (learned goal or not).

    Only for a bare weight vector (``reach render --theta``): runs of a results folder
    carry their objective options and are replayed with them.
    """
    base = suite.objective(task, seed=seed, nthread=1)
    if dim == base.dim:
        return base
    with_goal = ReachingObjective(task, seed=seed, nthread=1, learn_goal=True)
    if dim == with_goal.dim:
        base.close()
        return with_goal
    base.close()
    with_goal.close()
    raise ReachError(
        f"theta: expected {base.dim} numbers for task {task!r} ({with_goal.dim} with a learned "
        f"goal), got {dim}"
    )


def render_episode(
    model,
    episode,
    out_dir: str | Path,
    stem: str,
    *,
    title: str | None = None,
    video: bool = True,
    overlay_size: tuple[int, int] = OVERLAY_SIZE,
    video_size: tuple[int, int] = VIDEO_SIZE,
    renderers: dict | None = None,
):
    """Write the overlay PNG (and the MP4 + GIF) of ``episode``; returns ``(paths, overlay)``.

    ``renderers`` (optional) caches open :class:`ArmRenderer` by size; the caller closes them.
    """
    out_dir = Path(out_dir)
    cache = {} if renderers is None else renderers

    def renderer(size: tuple[int, int]) -> ArmRenderer:
        if size not in cache:
            cache[size] = ArmRenderer(model, *size)
        return cache[size]

    try:
        overlay = render_overlay(model, episode, renderer=renderer(tuple(overlay_size)))
        paths = [save_overlay(out_dir / f"{stem}_overlay.png", overlay, episode, title)]
        if video:
            paths += save_video(model, episode, out_dir / f"{stem}.mp4", out_dir / f"{stem}.gif",
                                renderer=renderer(tuple(video_size)))
    finally:
        if renderers is None:
            for r in cache.values():
                r.close()
    return paths, overlay


def load_theta(path: str | Path) -> np.ndarray:
    """A weight vector from a ``.npy`` file (any shape with one row of numbers)."""
    path = Path(path)
    try:
        theta = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ReachError(f"--theta {path}: cannot read a .npy array ({exc})") from None
    theta = np.asarray(theta)
    if theta.ndim == 2 and 1 in theta.shape:
        theta = theta.ravel()
    if theta.ndim != 1 or not np.issubdtype(theta.dtype, np.number):
        raise ReachError(f"--theta {path}: expected a vector of numbers, got shape {theta.shape} "
                         f"of {theta.dtype}")
    return theta.astype(np.float64)


def render_theta(
    task: str,
    theta,
    out_dir: str | Path,
    *,
    stem: str | None = None,
    video: bool = True,
    seed: int | None = None,
    overlay_size: tuple[int, int] = OVERLAY_SIZE,
    video_size: tuple[int, int] = VIDEO_SIZE,
) -> list[Path]:
    """Render one episode of ``task`` with weight vector ``theta``; returns the files written.

    Args:
        task: a reaching task (``viapoint``, ``hole``, ...).
        theta: the DMP weights (``obj.dim`` numbers, or ``obj.dim + 5`` with a learned goal).
        out_dir: folder for the files (created).
        stem: file-name stem (default ``<task>``).
        video: also write the MP4 and the GIF.
        seed: seeds the actuation noise of noisy tasks.
    """
    get_spec(task)  # unknown task: a clear error before anything else
    theta = np.asarray(theta, dtype=np.float64).ravel()
    obj = task_objective(task, theta.size, seed=seed)
    try:
        episode = obj.episode(theta)
        out_dir = prepare_out_dir(out_dir)
        paths, _ = render_episode(obj.model, episode, out_dir, safe_name(stem or task),
                                  video=video, overlay_size=overlay_size, video_size=video_size)
    finally:
        obj.close()
    return paths


VIDEO_CHOICES = ("all", "best", "none")


def render_results(
    out_dir: str | Path,
    task: str | None = None,
    optimizer: str | None = None,
    *,
    videos: str = "all",
    renders_dir: str | Path | None = None,
    overlay_size: tuple[int, int] = OVERLAY_SIZE,
    video_size: tuple[int, int] = VIDEO_SIZE,
) -> list[Path]:
    """Render the best run of each (task, optimiser) of results folder ``out_dir``.

    Writes into ``renders_dir`` (default ``out_dir/renders``): per (task, optimiser) an
    overlay PNG and per task a sheet with one panel per optimiser; videos by ``videos``:
    ``all`` an MP4 and a GIF per (task, optimiser), ``best`` one MP4 of the best run per
    task (what a quick sweep needs; ``reach render DIR`` does the rest), ``none`` none.
    Episodes are replayed with the run's objective options; noisy tasks replay one episode
    with the run's seed. Runs of test functions are skipped. Returns the files written.

    Raises:
        ReachError: no such results folder, or no finished run (matching the filters).
    """
    if videos not in VIDEO_CHOICES:
        raise unknown_name("videos choice", str(videos), VIDEO_CHOICES)
    with open_results(out_dir) as store:
        rows = store.runs(task=task, optimizer=optimizer, status="finished")
    best = best_per_task(rows)
    if not best:
        which = " ".join(f"--{k} {v}" for k, v in (("task", task), ("optimizer", optimizer)) if v)
        raise ReachError(
            f"{out_dir}: no finished runs{' matching ' + which if which else ''} to render"
        )
    target = prepare_out_dir(renders_dir or Path(out_dir) / RENDERS_DIR, "renders folder")
    written: list[Path] = []
    for name in sorted({t for t, _ in best}):
        if name not in TASKS:
            continue  # a test function: nothing to render
        chosen = sorted((best[k] for k in best if k[0] == name),
                        key=lambda r: (-r.summary.best_return, r.key.optimizer))
        written += _render_task(name, chosen, target, videos, overlay_size, video_size)
    return written


def _render_task(task, runs, target: Path, videos, overlay_size, video_size) -> list[Path]:
    """Overlays (and videos) of ``runs`` of one task, best first, and the task's sheet."""
    written: list[Path] = []
    panels: list[SheetPanel] = []
    renderers: dict = {}
    objectives: dict = {}
    try:
        for i, run in enumerate(runs):
            key = (run.key.objective_options, run.key.seed)
            if key not in objectives:
                objectives[key] = suite.objective(task, seed=run.key.seed, nthread=1,
                                                  **run.key.objective_options_dict)
            obj = objectives[key]
            episode = obj.episode(run.summary.best_theta)
            stem = f"{safe_name(task)}_{safe_name(run.key.optimizer)}"
            paths, overlay = render_episode(
                obj.model, episode, target, stem,
                title=episode_title(episode, f"{run.key.optimizer} (seed {run.key.seed})"),
                video=videos == "all", overlay_size=overlay_size, video_size=video_size,
                renderers=renderers.setdefault(key, {}),
            )
            if videos == "best" and i == 0:
                cache = renderers[key]
                size = tuple(video_size)
                if size not in cache:
                    cache[size] = ArmRenderer(obj.model, *size)
                paths += save_video(obj.model, episode, target / f"{stem}.mp4",
                                    renderer=cache[size])
            written += paths
            panels.append(SheetPanel(label=run.key.optimizer, overlay=overlay, episode=episode))
        written.append(render_sheet(panels).save(target / f"{safe_name(task)}_sheet.png"))
    finally:
        for cache in renderers.values():
            for r in cache.values():
                r.close()
        for obj in objectives.values():
            obj.close()
    return written
