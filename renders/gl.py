"""The OpenGL backend of off-screen rendering, and its errors.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported. :func:`select_backend`
sets it to ``egl`` when the user has not chosen (Mesa's EGL renders on the CPU without a
display or a GPU). If mujoco was already imported without a choice (it then defaults to
GLFW, which needs a display), the renderer's context class is switched to EGL's, which
is the same as having chosen ``egl`` before the import: no GL context exists before the
first renderer is made.

Every failure to get a GL context becomes a :class:`RenderError`, one line that names
the backend in force and the two that work off-screen (``MUJOCO_GL=egl``, ``osmesa``).
"""

from __future__ import annotations

import importlib
import os
import sys
import warnings
from types import ModuleType

DEFAULT_BACKEND = "egl"
BACKEND_HINT = (
    "set MUJOCO_GL=egl (EGL, e.g. Mesa's libEGL: no display or GPU needed) "
    "or MUJOCO_GL=osmesa (software rendering)"
)
_GL_CONTEXT_MODULE = "mujoco.rendering.classic.gl_context"
_backend_warnings: list[str] = []  # what the GL backend warned while loading (GLFW: no display)


class RenderError(ValueError):
    """Rendering cannot go on: no working GL backend, an image size the model refuses, a
    camera the model lacks, an output folder that cannot be written.

    A ``ValueError``, like every user error of the project (its CLI turns it into one
    line and exit code 2); ``renders`` imports nothing of the suite that uses it.
    """


def select_backend() -> str:
    """Choose ``MUJOCO_GL=egl`` unless the user chose a backend; return the one in force."""
    if not os.environ.get("MUJOCO_GL", "").strip():
        os.environ["MUJOCO_GL"] = DEFAULT_BACKEND
    backend = os.environ["MUJOCO_GL"].strip().lower()
    loaded = sys.modules.get(_GL_CONTEXT_MODULE)
    if loaded is not None and getattr(loaded, "_MUJOCO_GL", None) == "" and backend == "egl":
        # mujoco was imported before any choice (it picked GLFW); no context exists yet
        try:
            from mujoco.egl import GLContext

            loaded.GLContext = GLContext
        except (ImportError, OSError, AttributeError):  # pragma: no cover - no libEGL
            pass
    return backend


def no_backend_message(reason: str) -> str:
    """The one-line error for a GL backend that does not work, with ``reason`` in it."""
    backend = os.environ.get("MUJOCO_GL", "")
    reason = " ".join(str(reason).split()) or "unknown error"
    return (
        f"no working OpenGL backend for off-screen rendering (MUJOCO_GL={backend!r}): "
        f"{reason}; {BACKEND_HINT}"
    )


def import_mujoco() -> ModuleType:
    """``import mujoco`` with the backend chosen; a bad ``MUJOCO_GL`` is a RenderError.

    dm_control's renderer is loaded too, in the same way: GLFW without a display warns
    while these modules load; the warnings are kept for the error message instead of
    being printed.
    """
    select_backend()
    mujoco = _quiet_import("mujoco")
    try:
        _quiet_import("dm_control.mujoco")
    except RenderError:
        pass  # dm_control's own renderer is not needed for rendering here
    return mujoco


def _quiet_import(name: str) -> ModuleType:
    if name in sys.modules:
        return sys.modules[name]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            module = importlib.import_module(name)
        except Exception as exc:  # noqa: BLE001 - invalid MUJOCO_GL, or a backend that fails
            raise RenderError(no_backend_message(f"{type(exc).__name__}: {exc}")) from None
    for w in caught:
        if type(w.message).__name__ == "GLFWError":
            _backend_warnings.append(_text(w.message))
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return module


def check_backend() -> str:
    """Open (and close) a tiny off-screen context; returns the backend or raises RenderError."""
    mujoco = import_mujoco()
    renderer = open_renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 16, 16)
    renderer.close()
    return os.environ.get("MUJOCO_GL", "")


def _text(message) -> str:
    """A warning's text; GLFW's are ``(code) b'...'``: keep the words."""
    text = str(message)
    if "b'" in text:
        text = text.split("b'", 1)[1].rstrip("'")
    return " ".join(text.split())


def open_renderer(model, width: int, height: int):
    """A ``mujoco.Renderer`` of ``width`` x ``height`` pixels, or a one-line RenderError."""
    mujoco = import_mujoco()
    max_w, max_h = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
    if not (16 <= width <= max_w and 16 <= height <= max_h):
        raise RenderError(
            f"image size: expected 16..{max_w} x 16..{max_h} pixels (the model's off-screen "
            f"buffer), got {width} x {height}"
        )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            return mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:  # noqa: BLE001 - every backend fails differently
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            reason = f"{type(exc).__name__}: {first}"[:200]
            said = _backend_warnings + [_text(w.message) for w in caught]
            if said:
                reason = f"{said[0]} ({reason})"
            _silence_glfw_at_exit()
            raise RenderError(no_backend_message(reason)) from None


def _silence_glfw_at_exit() -> None:
    """GLFW warns again when it terminates at exit; after a failure that is noise."""
    try:
        import glfw

        warnings.filterwarnings("ignore", category=glfw.GLFWError)
    except Exception:  # noqa: BLE001 - glfw absent or broken: nothing to silence
        pass
