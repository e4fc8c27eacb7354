"""``reach bench rendering``: speed of the renderer against raw ``mujoco.Renderer``.

Measures, in one process on the same scene (the via-point task, top camera, the arm
moving through a 200-step episode):

* frames per second at WIDTHxHEIGHT (default 640x480) of :meth:`ArmRenderer.frame`
  (posture by kinematics, scene update, render) against a raw ``mujoco.Renderer`` loop
  doing the same (``qpos``, ``mj_kinematics`` + ``mj_camlight``, ``update_scene``,
  ``render``), both with the renderer's settings (no shadows), and the raw loop with the
  scene's default settings (shadows on) for reference;
* seconds to produce the annotated overlay PNG of a 200-step episode (render + figure).

Run: ``reach bench rendering [--frames N] [--size 640x480]`` or
``python -m suite.bench.rendering``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import suite
from renders.arm import ArmRenderer
from renders.gl import import_mujoco
from renders.overlay import render_overlay, save_overlay
from suite.errors import OneLineArgumentParser, bounded_int, int_in
from suite.report.movies import movement

MAX_FRAMES = 100_000
MAX_SIDE = 4096  # pixels per side of the off-screen frame


def _raw_fps(model, qpos: np.ndarray, width: int, height: int, shadows: bool) -> float:
    mujoco = import_mujoco()
    renderer = mujoco.Renderer(model, height=height, width=width)
    data = mujoco.MjData(model)
    try:
        renderer.update_scene(data, camera="top")
        renderer.render()  # warm-up
        shadow = mujoco.mjtRndFlag.mjRND_SHADOW
        start = time.perf_counter()
        for q in qpos:
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            renderer.update_scene(data, camera="top")
            renderer.scene.flags[shadow] = shadows
            renderer.render()
        return len(qpos) / (time.perf_counter() - start)
    finally:
        renderer.close()


def _ours_fps(model, qpos: np.ndarray, width: int, height: int) -> float:
    with ArmRenderer(model, width, height) as arm:
        arm.frame(qpos[0])  # warm-up
        start = time.perf_counter()
        for q in qpos:
            arm.frame(q)
        return len(qpos) / (time.perf_counter() - start)


def _episode(obj):
    """A 200-step via-point movement (DMP weights that sweep the arm, no collision)."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        ep = obj.episode(rng.normal(0.0, 0.7, obj.dim))
        if ep.collision_step is None:
            return ep
    return obj.episode(np.zeros(obj.dim))


def measure(frames: int = 100, width: int = 640, height: int = 480, repeats: int = 3) -> dict:
    """The numbers of the benchmark as a dict (best of ``repeats`` for each loop)."""
    obj = suite.objective("viapoint", nthread=1)
    try:
        ep = movement(obj, _episode(obj))
        idx = np.linspace(0, len(ep.qpos) - 1, frames).round().astype(int)
        qpos = ep.qpos[idx]
        out = {"size": f"{width}x{height}", "frames": frames}
        raw, ours, raw_shadow = [], [], []
        for _ in range(repeats):  # interleaved, so drifts of the machine hit both
            raw.append(_raw_fps(obj.model, qpos, width, height, shadows=False))
            ours.append(_ours_fps(obj.model, qpos, width, height))
            raw_shadow.append(_raw_fps(obj.model, qpos, width, height, shadows=True))
        out["raw_fps"], out["ours_fps"] = max(raw), max(ours)
        out["raw_default_fps"] = max(raw_shadow)
        out["ratio"] = out["ours_fps"] / out["raw_fps"]
        times = []
        with tempfile.TemporaryDirectory() as tmp:
            for _ in range(repeats):
                start = time.perf_counter()
                overlay = render_overlay(obj.model, ep)
                save_overlay(Path(tmp) / "overlay.png", overlay, ep)
                times.append(time.perf_counter() - start)
        out["overlay_s"] = min(times)
        out["overlay_steps"] = len(ep.qpos) - 1
        return out
    finally:
        obj.close()


def parse_size(text: str) -> tuple[int, int]:
    """``"640x480"`` -> ``(640, 480)``; anything else is a ValueError naming the input."""
    try:
        w, h = (int(x) for x in str(text).lower().split("x"))
    except ValueError:
        raise ValueError(f"size: expected WIDTHxHEIGHT like 640x480, got {text!r}") from None
    return w, h


def _size(text: str) -> tuple[int, int]:
    try:
        return parse_size(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def main(argv: list[str] | None = None) -> int:
    """Print the rendering benchmark; returns the exit code."""
    parser = OneLineArgumentParser(prog="reach bench rendering",
                                   description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int_in("--frames", 1, MAX_FRAMES), default=100,
                        help=f"frames per loop (default 100, at most {MAX_FRAMES})")
    parser.add_argument("--size", type=_size, default=(640, 480), metavar="WxH",
                        help=f"frame size (default 640x480, sides 1 to {MAX_SIDE})")
    parser.add_argument("--repeats", type=int_in("--repeats", 1, 100), default=3,
                        help="repeats, best kept (default 3)")
    args = parser.parse_args(argv)
    for side in args.size:
        bounded_int(side, f"--size {args.size[0]}x{args.size[1]}: a side", 1, MAX_SIDE)
    r = measure(args.frames, *args.size, repeats=args.repeats)
    print(f"rendering at {r['size']}, {r['frames']} frames of a via-point episode, best of "
          f"{args.repeats}")
    print(f"  raw mujoco.Renderer (no shadows)    {r['raw_fps']:7.1f} frames/s")
    print(f"  renders.ArmRenderer.frame           {r['ours_fps']:7.1f} frames/s "
          f"({r['ratio']:.2f}x raw)")
    print(f"  raw mujoco.Renderer (scene default, shadows) {r['raw_default_fps']:7.1f} frames/s")
    print(f"  overlay PNG of a {r['overlay_steps']}-step episode: {r['overlay_s']:.2f} s")
    return 0



if __name__ == "__main__":
    raise SystemExit(main())
