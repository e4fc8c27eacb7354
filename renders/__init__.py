"""Off-screen rendering of arm movements (MuJoCo's renderer on EGL).

The renderer draws what it is given: an ``MjModel``, a :class:`Movement` (joint paths,
the tip's path, target markers, labels) and file names. It imports nothing of the suite
and knows no task, number of links or target position, as ``mujoco.Renderer`` stands
below dm_control; the suite gathers episodes, task instances and results and hands them
over (:mod:`suite.report.movies`).

>>> import renders
>>> goal = renders.Target((5.0, 0.0), "goal (step 200)", final=True)
>>> movement = renders.Movement(qpos, tip, dt=0.01, targets=[goal], name="viapoint")
>>> renders.render_movement(model, movement, "out", "best")
([PosixPath('out/best_overlay.png'), PosixPath('out/best.mp4'), PosixPath('out/best.gif')], ...)

Importing this package chooses ``MUJOCO_GL=egl`` when the user has not chosen a GL
backend (see :mod:`renders.gl`); it does not import mujoco itself, so that a broken GL
setting becomes one clear :class:`~renders.gl.RenderError` when rendering starts.

Modules: :mod:`~renders.gl` (backend, errors), :mod:`~renders.movement` (what is drawn),
:mod:`~renders.camera` (projection of world points to pixels), :mod:`~renders.arm` (the
arm renderer), :mod:`~renders.overlay` (movement overlays), :mod:`~renders.video` (MP4,
GIF), :mod:`~renders.sheet` (one image of several movements), :mod:`~renders.files` (the
files of one movement), :mod:`~renders.output` (files complete or not at all).
"""

from __future__ import annotations

import importlib

from renders.gl import RenderError, select_backend

select_backend()

_EXPORTS = {
    "ArmRenderer": "renders.arm",
    "CameraProjection": "renders.camera",
    "Movement": "renders.movement",
    "Target": "renders.movement",
    "Overlay": "renders.overlay",
    "render_overlay": "renders.overlay",
    "overlay_figure": "renders.overlay",
    "save_overlay": "renders.overlay",
    "Sheet": "renders.sheet",
    "SheetPanel": "renders.sheet",
    "render_sheet": "renders.sheet",
    "save_video": "renders.video",
    "movement_frames": "renders.video",
    "render_movement": "renders.files",
    "writing": "renders.output",
    "prepare_out_dir": "renders.output",
}


def __getattr__(name: str):
    """Import the public API lazily (mujoco is imported on first use, not with the package)."""
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'renders' has no attribute {name!r}")


__all__ = ["RenderError", "select_backend", *_EXPORTS]
