"""Analytic forward kinematics of the planar arm of any link count.

Joint angles are relative: the absolute angle of link i is the sum of joint angles
1..i, so the position of joint i+1 is ``sum_{k<=i} l_k (cos phi_k, sin phi_k)``.
This is the reference the MuJoCo model of every size is tested against
(tests/suite/test_tasks.py, tests/suite/test_arm_family.py).
"""

from __future__ import annotations

import numpy as np

ARM_LENGTH = 5.0  # metres: every arm of the family (suite.tasks.arm) is 5 m long
LINK_LENGTHS = np.ones(5)
"""Lengths of the five links in metres (thesis section 5.2.3: a 5-link arm of 1 m links)."""


def family_link_lengths(links: int) -> np.ndarray:
    """The ``links`` equal link lengths of the arm family's ``links``-link arm (5 m in all)."""
    return np.full(links, ARM_LENGTH / links)


def joint_positions(q: np.ndarray, link_lengths: np.ndarray | None = None) -> np.ndarray:
    """Positions of the base, the inner joints and the tip.

    Args:
        q: joint angles, shape ``(..., n)``.
        link_lengths: shape ``(n,)``; default the family's arm of ``n`` links (5 m long).

    Returns:
        Array of shape ``(..., n + 1, 2)``: row 0 is the base (origin), row n the tip.
    """
    q = np.asarray(q, dtype=np.float64)
    if link_lengths is None:
        link_lengths = family_link_lengths(q.shape[-1])
    link_lengths = np.asarray(link_lengths, dtype=np.float64)
    phi = np.cumsum(q, axis=-1)  # absolute link angles
    steps = np.stack([np.cos(phi), np.sin(phi)], axis=-1) * link_lengths[:, None]
    points = np.cumsum(steps, axis=-2)
    base = np.zeros(points.shape[:-2] + (1, 2))
    return np.concatenate([base, points], axis=-2)


def tip_position(q: np.ndarray, link_lengths: np.ndarray | None = None) -> np.ndarray:
    """Tip position ``(..., 2)`` for joint angles ``(..., n)``."""
    return joint_positions(q, link_lengths)[..., -1, :]


def resample_posture(q: np.ndarray, links: int) -> np.ndarray:
    """The posture of the ``links``-link arm that follows the shape of posture ``q``.

    Both arms are 5 m long; link j of the new arm takes the absolute angle the arm ``q``
    has at the middle of link j, so a 5-link posture maps onto 10 or 20 links exactly (each
    link split in two or four straight pieces: the same curve, the same tip). Used as the
    starting guess of inverse kinematics for any size.
    """
    q = np.asarray(q, dtype=np.float64)
    n = q.shape[-1]
    phi = np.cumsum(q, axis=-1)
    middle = (np.arange(links) + 0.5) * (ARM_LENGTH / links)
    which = np.minimum((middle / (ARM_LENGTH / n)).astype(int), n - 1)
    phi_new = phi[..., which]
    return np.concatenate([phi_new[..., :1], np.diff(phi_new, axis=-1)], axis=-1)
