"""The reaching benchmark suite: tasks, objectives, runner, results, leaderboards."""

from __future__ import annotations

import os

# Off-screen rendering through EGL unless the user chose a GL backend; must be set before
# dm_control or mujoco's renderer is first imported (Mesa provides EGL without a GPU).
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"


# ``load`` and ``objective`` import their packages when called: ``import suite.errors`` (which
# ``renders`` does before it settles the GL backend) must not import MuJoCo.
def load(name: str, seed: int | None = None, instance: int = 1):
    """The dm_control environment of reaching task ``name`` (see :mod:`suite.tasks`)."""
    from suite import tasks
    from suite.errors import seed_value

    return tasks.load(name, seed=seed_value(seed), instance=instance)


def objective(name: str, seed: int | None = None, instance: int = 1, **options):
    """The black-box objective ``name`` (see :mod:`suite.objectives`)."""
    from suite.objectives import objective as make

    return make(name, seed=seed, instance=instance, **options)
