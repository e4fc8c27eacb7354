"""Rendering never changes the simulation's numbers."""

from __future__ import annotations

import numpy as np

from renders.overlay import render_overlay
from renders.video import save_video
from suite.report.movies import movement


def test_rendering_leaves_returns_and_model_alone(obj, solved_theta, collision_theta, tmp_path):
    thetas = np.stack([solved_theta, collision_theta, np.zeros(obj.dim)])
    before = obj(thetas)
    episode = obj.episode(solved_theta)
    model_before = {k: getattr(obj.model, k).copy() for k in
                    ("geom_rgba", "geom_pos", "geom_size", "body_pos", "qpos0", "site_pos",
                     "cam_pos", "actuator_gainprm")}
    overlay = render_overlay(obj.model, movement(obj, episode), width=64, height=64)
    save_video(obj.model, movement(obj, episode), tmp_path / "v.mp4", width=32, height=32, fps=10)
    assert overlay.image.any()
    after = obj(thetas)
    assert np.array_equal(before, after)
    again = obj.episode(solved_theta)
    assert again.episode_return == episode.episode_return
    assert np.array_equal(again.qpos, episode.qpos) and np.array_equal(again.tip, episode.tip)
    for k, v in model_before.items():
        assert np.array_equal(getattr(obj.model, k), v), k
