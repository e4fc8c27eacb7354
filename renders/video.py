"""Videos of a movement: an H.264 MP4 in real time and a small looping GIF.

Frames are the states of ``movement.qpos`` (``movement.dt`` apart; the suite's tasks:
0.01 s) rendered from the top camera with the tip's trail so far. The MP4 keeps every
``stride``-th state and plays at ``1 / (stride dt)`` frames per second (default 50 fps:
real time); the GIF keeps every second MP4 frame, at half the size (25 fps, real time
too). Both files appear under their names only when complete
(:func:`renders.output.writing`).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from renders.arm import ArmRenderer
from renders.gl import RenderError
from renders.movement import Movement
from renders.output import writing

DEFAULT_FPS = 50
GIF_EVERY = 2  # GIF frame = every 2nd video frame
GIF_SHRINK = 2  # GIF size = video size / 2


def frame_stride(dt: float, fps: int) -> int:
    """States per video frame so that ``fps`` frames per second play in real time."""
    stride = 1.0 / (dt * fps)
    if fps <= 0 or abs(stride - round(stride)) > 1e-9 or round(stride) < 1:
        allowed = [int(round(1 / (dt * s))) for s in (1, 2, 4, 5, 10)]
        raise RenderError(f"fps: expected a whole divisor of {round(1 / dt)} fps "
                         f"(e.g. {allowed}), got {fps}")
    return int(round(stride))


def frame_states(n_states: int, stride: int) -> range:
    """Indices of the states shown: ``0, stride, 2 stride, ... <= n_states - 1``."""
    return range(0, n_states, stride)


def movement_frames(renderer: ArmRenderer, movement: Movement,
                    stride: int = 2) -> Iterator[np.ndarray]:
    """RGB frames of ``movement``: every ``stride``-th state, with the tip's trail so far."""
    for s in frame_states(len(movement.qpos), stride):
        yield renderer.frame(movement.qpos[s], trail=movement.tip[: s + 1])


def shrink(frame: np.ndarray, factor: int) -> np.ndarray:
    """Downscale by an integer ``factor`` (box filter; the image is cropped to a multiple)."""
    h, w = (frame.shape[0] // factor) * factor, (frame.shape[1] // factor) * factor
    f = frame[:h, :w].reshape(h // factor, factor, w // factor, factor, -1).mean(axis=(1, 3))
    return np.round(f).astype(np.uint8)


def save_video(
    model,
    movement: Movement,
    mp4_path: str | Path,
    gif_path: str | Path | None = None,
    *,
    width: int = 480,
    height: int = 480,
    fps: int = DEFAULT_FPS,
    renderer: ArmRenderer | None = None,
) -> list[Path]:
    """Write ``movement`` as an MP4 (H.264, yuv420p) and optionally a GIF; returns the paths.

    ``width`` and ``height`` must be even (H.264 in yuv420p); they are ignored when an
    open ``renderer`` is given.
    """
    import imageio.v2 as imageio
    import imageio.v3 as iio

    if renderer is not None:
        width, height = renderer.width, renderer.height
    if width % 2 or height % 2:
        raise RenderError(f"video size: expected even width and height, got {width} x {height}")
    dt = float(movement.dt)
    stride = frame_stride(dt, fps)
    own = renderer is None
    arm = ArmRenderer(model, width, height) if own else renderer
    gif_frames: list[np.ndarray] = []
    mp4_path = Path(mp4_path)
    try:
        with writing(mp4_path) as tmp:
            writer = imageio.get_writer(
                tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264", quality=7,
                pixelformat="yuv420p", macro_block_size=2, ffmpeg_log_level="error",
            )
            try:
                for k, frame in enumerate(movement_frames(arm, movement, stride)):
                    writer.append_data(frame)
                    if gif_path is not None and k % GIF_EVERY == 0:
                        gif_frames.append(shrink(frame, GIF_SHRINK))
            finally:
                writer.close()
    finally:
        if own:
            arm.close()
    paths = [mp4_path]
    if gif_path is not None:
        gif_path = Path(gif_path)
        ms = int(round(1000 * stride * GIF_EVERY * dt))
        with writing(gif_path) as tmp:
            iio.imwrite(tmp, np.stack(gif_frames), extension=".gif", duration=ms, loop=0)
        paths.append(gif_path)
    return paths
