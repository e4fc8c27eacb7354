"""The renderer assumes nothing of the suite's arm: any number of links, any targets.

A chain of ``n`` links built here (not one of the project's models), drawn with targets
the test chooses: each posture is where planar kinematics puts it, and each target's
marker is where the camera projects it.
"""

from __future__ import annotations

import numpy as np
import pytest

from renders.gl import import_mujoco
from renders.movement import Movement, Target
from renders.overlay import GOAL_COLOUR, overlay_figure, render_overlay

LINK = 0.4  # metres


def chain_xml(n: int) -> str:
    """``n`` hinged capsules of LINK metres in the plane, a top camera framing them."""
    body = ""
    for k in reversed(range(n)):
        pos = "0 0 0" if k == 0 else f"{LINK} 0 0"
        body = (f'<body name="l{k}" pos="{pos}"><joint type="hinge" axis="0 0 1"/>'
                f'<geom type="capsule" fromto="0 0 0 {LINK} 0 0" size="0.05"/>{body}</body>')
    height = 2.6 * n * LINK
    return (f'<mujoco><visual><global offwidth="800" offheight="800"/></visual><worldbody>'
            f'<light pos="0 0 {height}" dir="0 0 -1"/>'
            f'<camera name="top" pos="0 0 {height}"/>{body}</worldbody></mujoco>')


def joints(q: np.ndarray) -> np.ndarray:
    """Base, joint and tip positions ``(n + 1, 2)`` of the chain at angles ``q``."""
    angles = np.cumsum(q)
    steps = LINK * np.column_stack([np.cos(angles), np.sin(angles)])
    return np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])


@pytest.mark.parametrize("n", [3, 12, 20])
def test_postures_of_any_chain_are_where_kinematics_says(n):
    mujoco = import_mujoco()
    model = mujoco.MjModel.from_xml_string(chain_xml(n))
    t = np.linspace(0.0, 1.0, 25)[:, None]
    qpos = t * np.linspace(0.6, 0.05, n)[None, :]  # curls up over the movement
    tip = np.stack([joints(q)[-1] for q in qpos])
    goal = joints(qpos[-1])[-1] + np.array([0.0, 0.3])
    movement = Movement(qpos, tip, dt=0.04, name=f"chain of {n}",
                        targets=[Target(tuple(goal), "goal", final=True)])
    overlay = render_overlay(model, movement, width=320, height=320, intervals=6)
    for s in overlay.steps:
        j = joints(qpos[s])
        uv = overlay.project((j[:-1] + j[1:]) / 2)  # the middle of every link
        rows, cols = np.floor(uv[:, 1]).astype(int), np.floor(uv[:, 0]).astype(int)
        assert overlay.arm_mask[rows, cols].all(), f"posture at row {s} not where projected"
    # the goal marker (a red star) is drawn where the caller's target projects
    figure = overlay_figure(overlay, movement)
    head = figure.shape[0] - overlay.image.shape[0]  # the title band above the image
    u, v = overlay.project([goal])[0]
    red = np.array([int(GOAL_COLOUR[i:i + 2], 16) for i in (1, 3, 5)])
    patch = figure[head + int(v) - 3 : head + int(v) + 4, int(u) - 3 : int(u) + 4]
    assert (np.abs(patch.astype(int) - red).sum(-1) < 60).any()
