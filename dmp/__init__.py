"""Discrete dynamic movement primitives (Ijspeert et al. 2013) for policy search.

Plain numpy/scipy; knows nothing about MuJoCo or the suite. See :class:`DMP`.

>>> from dmp import arm_dmp
>>> d = arm_dmp(start=[1.57, 0, 0, 0, 0], dt=0.01, n_steps=200)  # 5 x 5 basis, g = start
>>> d.n_params
25
>>> d.rollout(d.zeros()).pos.shape   # steps 1..200
(200, 5)
"""

from dmp.core import (
    DEFAULT_ALPHA_X,
    DEFAULT_ALPHA_Z,
    DEFAULT_WEIGHT_SCALE,
    DMP,
    Trajectory,
    arm_dmp,
)

__all__ = [
    "DEFAULT_ALPHA_X",
    "DEFAULT_ALPHA_Z",
    "DEFAULT_WEIGHT_SCALE",
    "DMP",
    "Trajectory",
    "arm_dmp",
]
