"""The files of one movement: the overlay PNG and, optionally, the MP4 and the GIF.

``<stem>_overlay.png`` (the annotated overlay), ``<stem>.mp4`` (real time, H.264) and
``<stem>.gif`` (small, for a README), each under its name only when complete.
"""

from __future__ import annotations

from pathlib import Path

from renders.arm import ArmRenderer
from renders.movement import Movement
from renders.overlay import Overlay, render_overlay, save_overlay
from renders.video import save_video

OVERLAY_SIZE = (600, 600)
VIDEO_SIZE = (480, 480)


def render_movement(
    model,
    movement: Movement,
    out_dir: str | Path,
    stem: str,
    *,
    title: str | None = None,
    video: bool = True,
    overlay_size: tuple[int, int] = OVERLAY_SIZE,
    video_size: tuple[int, int] = VIDEO_SIZE,
    renderers: dict | None = None,
) -> tuple[list[Path], Overlay]:
    """Write the overlay PNG (and the MP4 + GIF) of ``movement``; returns ``(paths, overlay)``.

    Args:
        model: the ``MjModel`` whose arm moved; only read.
        movement: what to draw (joint and tip paths, targets, labels).
        out_dir: an existing folder.
        stem: file-name stem.
        title: the overlay's title (default: ``movement.title``).
        video: also write the MP4 and the GIF.
        renderers: optional cache of open :class:`ArmRenderer` by size; the caller closes
            them.
    """
    out_dir = Path(out_dir)
    cache = {} if renderers is None else renderers

    def renderer(size: tuple[int, int]) -> ArmRenderer:
        if size not in cache:
            cache[size] = ArmRenderer(model, *size)
        return cache[size]

    try:
        overlay = render_overlay(model, movement, renderer=renderer(tuple(overlay_size)))
        paths = [save_overlay(out_dir / f"{stem}_overlay.png", overlay, movement, title)]
        if video:
            paths += save_video(model, movement, out_dir / f"{stem}.mp4", out_dir / f"{stem}.gif",
                                renderer=renderer(tuple(video_size)))
    finally:
        if renderers is None:
            for r in cache.values():
                r.close()
    return paths, overlay
