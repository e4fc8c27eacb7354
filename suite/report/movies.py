"""The movies of a results folder or of one weight vector: the suite gathers, renders draws.

This module replays episodes (each with its run's task, instance, objective options and
seed),
turns each into a :class:`renders.Movement` (joint and tip paths, the targets of the
task instance that produced it, labels) and hands it to :mod:`renders`, which knows no
task. Files: ``<task>_<optimiser>_overlay.png``, ``.mp4`` and ``.gif`` per (task,
optimiser) of a results folder and one ``<task>_sheet.png`` per task; for one weight
vector ``<stem>_overlay.png``, ``.mp4``, ``.gif``. Test-function runs (no arm, no
episode) are skipped without a word.

>>> from suite.report.movies import render_results, render_theta
>>> render_results("results/quick")          # best run of every (task, optimiser)
>>> render_theta("viapoint", theta, "out")   # one weight vector
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import suite
from renders.arm import ArmRenderer
from renders.files import OVERLAY_SIZE, VIDEO_SIZE, render_movement
from renders.movement import Movement, Target
from renders.output import prepare_out_dir
from renders.sheet import SheetPanel, render_sheet
from renders.video import save_video
from suite.errors import ReachError, as_finite_array, unknown_name
from suite.objectives import Episode, ReachingObjective
from suite.report.files import safe_name
from suite.runner.records import best_per_task
from suite.runner.store import open_results
from suite.tasks import TASKS, get_spec

RENDERS_DIR = "renders"
VIDEO_CHOICES = ("all", "best", "none")


def episode_caption(episode: Episode) -> str:
    """``return R (solved | collision at step c | unstable | not solved)``."""
    state = "solved" if episode.success else (
        f"collision at step {episode.collision_step}" if episode.collision_step is not None
        else "unstable" if episode.unstable else "not solved")
    return f"return {episode.episode_return:.4g} ({state})"


def episode_title(episode: Episode, label: str | None = None) -> str:
    """``task [/ label]: return R (state)``."""
    head = f"{episode.task} / {label}" if label else episode.task
    return f"{head}: {episode_caption(episode)}"


def movement(obj: ReachingObjective, episode: Episode) -> Movement:
    """What the renderer draws of ``episode`` of ``obj``: its paths and its task's targets.

    The targets are the waypoints of the objective's own task instance (``obj.spec``), so
    an episode is drawn with the targets it was scored against.
    """
    waypoints = obj.spec.waypoints
    targets = tuple(
        Target(position=tuple(map(float, wp.target)),
               label=(f"goal (step {wp.step})" if k == len(waypoints) - 1
                      else f"via-point (step {wp.step})"),
               final=k == len(waypoints) - 1)
        for k, wp in enumerate(waypoints)
    )
    return Movement(qpos=episode.qpos, tip=episode.tip, dt=obj.spec.control_timestep,
                    targets=targets, collision_step=episode.collision_step,
                    name=episode.task, caption=episode_caption(episode))


def task_objective(task: str, dim: int, seed: int | None = None,
                   instance: int = 1) -> ReachingObjective:
    """The objective of ``task`` for a weight vector of ``dim`` numbers (learned goal or not).

    Only for a bare weight vector (``reach render --theta``): runs of a results folder
    carry their objective options and are replayed with them.
    """
    base = suite.objective(task, seed=seed, instance=instance, nthread=1)
    if dim == base.dim:
        return base
    with_goal = ReachingObjective(task, seed=seed, instance=instance, nthread=1,
                                  learn_goal=True)
    if dim == with_goal.dim:
        base.close()
        return with_goal
    base.close()
    with_goal.close()
    raise ReachError(
        f"theta: expected {base.dim} numbers for task {task!r} ({with_goal.dim} with a learned "
        f"goal), got {dim}"
    )


def load_theta(path: str | Path) -> np.ndarray:
    """A weight vector from a ``.npy`` file (any shape with one row of real, finite numbers).

    Complex arrays are refused, as everywhere in the suite: converting them would drop the
    imaginary part and render another vector than the one given.
    """
    path = Path(path)
    try:
        theta = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ReachError(f"--theta {path}: cannot read a .npy array ({exc})") from None
    theta = np.asarray(theta)
    if theta.ndim == 2 and 1 in theta.shape:
        theta = theta.ravel()
    if theta.ndim != 1:
        raise ReachError(f"--theta {path}: expected a vector of numbers, got shape {theta.shape} "
                         f"of {theta.dtype}")
    return as_finite_array(theta, f"--theta {path}", (None,))


def render_theta(
    task: str,
    theta,
    out_dir: str | Path,
    *,
    stem: str | None = None,
    video: bool = True,
    seed: int | None = None,
    instance: int = 1,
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
        instance: the task's instance (its targets and scene; 1: as published).
    """
    get_spec(task, instance)  # unknown task or instance: a clear error before anything else
    theta = as_finite_array(np.ravel(theta), "theta", (None,))
    obj = task_objective(task, theta.size, seed=seed, instance=instance)
    try:
        episode = obj.episode(theta)
        out_dir = prepare_out_dir(out_dir)
        paths, _ = render_movement(obj.model, movement(obj, episode), out_dir,
                                   safe_name(stem or task), video=video,
                                   overlay_size=overlay_size, video_size=video_size)
    finally:
        obj.close()
    return paths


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
    The best run is the one with the smallest target error (comparable across instances).
    Episodes are replayed in the run's instance with its objective options; noisy tasks
    replay one episode with the run's seed. Runs of test functions are skipped. Returns the
    files written.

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
            key = (run.key.instance, run.key.objective_options, run.key.seed)
            if key not in objectives:
                objectives[key] = suite.objective(task, seed=run.key.seed,
                                                  instance=run.key.instance, nthread=1,
                                                  **run.key.objective_options_dict)
            obj = objectives[key]
            episode = obj.episode(run.summary.best_theta)
            drawn = movement(obj, episode)
            stem = f"{safe_name(task)}_{safe_name(run.key.optimizer)}"
            paths, overlay = render_movement(
                obj.model, drawn, target, stem,
                title=episode_title(episode, f"{run.key.optimizer} (instance "
                                             f"{run.key.instance}, seed {run.key.seed})"),
                video=videos == "all", overlay_size=overlay_size, video_size=video_size,
                renderers=renderers.setdefault(key, {}),
            )
            if videos == "best" and i == 0:
                cache = renderers[key]
                size = tuple(video_size)
                if size not in cache:
                    cache[size] = ArmRenderer(obj.model, *size)
                paths += save_video(obj.model, drawn, target / f"{stem}.mp4",
                                    renderer=cache[size])
            written += paths
            panels.append(SheetPanel(label=run.key.optimizer, overlay=overlay, movement=drawn))
        sheet = render_sheet(panels, title=f"{task}: best episode of each optimiser")
        written.append(sheet.save(target / f"{safe_name(task)}_sheet.png"))
    finally:
        for cache in renderers.values():
            for r in cache.values():
                r.close()
        for obj in objectives.values():
            obj.close()
    return written
