"""Shared fixtures of the rendering tests: the via-point objective and two episodes.

``data/viapoint_solved.npy`` solves the via-point task (CMA-ES, return -0.72);
``data/viapoint_collision.npy`` collides with itself at step 87. ``solved`` and
``collided`` are what the renderer is handed: :class:`renders.Movement`, gathered by the
suite from the episodes (:func:`suite.report.movies.movement`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def obj():
    import suite

    objective = suite.objective("viapoint", nthread=1)
    yield objective
    objective.close()


@pytest.fixture(scope="session")
def solved_theta() -> np.ndarray:
    return np.load(DATA / "viapoint_solved.npy")


@pytest.fixture(scope="session")
def collision_theta() -> np.ndarray:
    return np.load(DATA / "viapoint_collision.npy")


@pytest.fixture(scope="session")
def solved(obj, solved_theta):
    from suite.report.movies import movement

    return movement(obj, obj.episode(solved_theta))


@pytest.fixture(scope="session")
def collided(obj, collision_theta):
    from suite.report.movies import movement

    return movement(obj, obj.episode(collision_theta))


@pytest.fixture(scope="session")
def arm(obj):
    from renders.arm import ArmRenderer

    with ArmRenderer(obj.model, 200, 200) as renderer:
        yield renderer
