"""The physics fingerprint of a reaching task: one fixed episode's state trajectory, hashed.

Two folders, or a folder and an archive, can stand on one board only if their episodes
are the same problem *and* the same physics. The instance fingerprint
(:func:`suite.runner.manifest.instance_fingerprint`) covers the problem's definition; this
one covers what MuJoCo makes of it: a MuJoCo or dm-control release with other contact or
integrator numerics, another model file, another build or CPU whose floating point rounds
otherwise all change it.

The fixed episode: the task's instance 1 (as published), seed 0 (the noise of a noisy
task), the policy :func:`probe_policy` (the task's initial mean moved by one initial
sigma along a fixed pattern), on one thread; it ends where the task ends it (step 200,
or the first collision). Its fingerprint is 16 hex digits of SHA-256 over the joint
angles and velocities of every step (float64, little-endian): equal fingerprints mean
the simulation repeated bit for bit. A sweep records the fingerprint of each reaching task
it ran in its folder's manifest (``physics``); a protocol records its boards' (recorded
with the library versions of ``constraints-v1.txt``, by BLAS kernels: another instruction
set rounds otherwise), and ``reach leaderboard DIR
--reference v1`` says "physics identical" or names the boards where it differs
(:func:`physics_notes`). Test functions have no physics and no fingerprint.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

from suite.objectives import objective
from suite.objectives.targets import is_reaching_task

PROBE_INSTANCE = 1
PROBE_SEED = 0


def probe_policy(mean: np.ndarray, sigma: float) -> np.ndarray:
    """The fixed episode's DMP weights: the initial mean moved by ``sigma sin(k)`` in
    coordinate k = 1..d (a deterministic movement of every joint; at the mean alone a task
    without a demonstration holds the arm still)."""
    return mean + sigma * np.sin(np.arange(1, len(mean) + 1))


def physics_fingerprint(task: str) -> str | None:
    """The fingerprint of ``task``'s fixed episode (the module doc); None for a test
    function."""
    if not is_reaching_task(task):
        return None
    with objective(task, seed=PROBE_SEED, instance=PROBE_INSTANCE, nthread=1) as obj:
        episode = obj.episode(probe_policy(obj.initial_mean, obj.initial_sigma))
    states = np.ascontiguousarray(np.hstack([episode.qpos, episode.qvel]), dtype="<f8")
    return hashlib.sha256(states.tobytes()).hexdigest()[:16]


def physics_fingerprints(tasks: list[str]) -> dict[str, str]:
    """``{task: fingerprint}`` of every reaching task of ``tasks`` (one episode each)."""
    out = {}
    for task in sorted(set(tasks)):
        fingerprint = physics_fingerprint(task)
        if fingerprint is not None:
            out[task] = fingerprint
    return out


def physics_notes(recorded: dict[str, Any] | None, expected: dict[str, str], whose: str,
                  against: str, kernels: str | None = None,
                  pinned_on: tuple[str, ...] = ()) -> tuple[list[str], list[str]]:
    """``(notes, warnings)``: whether the fingerprints ``recorded`` (a manifest's
    ``physics``, of ``whose``) equal ``expected`` (``against``'s) on the tasks both have.

    One note "physics identical" when they all agree; a warning naming each board where
    they differ; a note when ``recorded`` is None (a folder of an older reach, whose
    manifest has no ``physics``); nothing when no reaching board is shared. ``expected``
    is ``against``'s pins on the BLAS ``kernels`` ``recorded`` was made on; where it has
    none there while ``recorded`` has boards, a note names the kernels it is pinned on
    (``pinned_on``)."""
    if recorded is None:
        return [f"The physics of {whose} was not fingerprinted (made by an older reach): "
                "whether its episodes repeat the protocol's to the bit is not known."], []
    if kernels is not None and recorded and not expected:
        return [f"The physics of {whose} ran on {kernels} BLAS kernels, where {against} "
                f"pins none (it pins {', '.join(pinned_on) or 'none'}): whether its "
                "episodes repeat the protocol's to the bit is not known."], []
    shared = sorted(set(recorded) & set(expected))
    differ = [t for t in shared if recorded[t] != expected[t]]
    if not differ:
        boards = ("the reaching board" if len(shared) == 1 else
                  f"each of the {len(shared)} reaching boards")
        return ([f"Physics identical: the fixed episode of {boards} of {whose} "
                 f"({', '.join(shared)}) repeats {against}'s bit for bit."]
                if shared else []), []
    same = [t for t in shared if t not in differ]
    return [], [f"The physics of {whose} differs from {against}'s on "
                f"{'board' if len(differ) == 1 else 'boards'} {', '.join(differ)}: the "
                "fixed episode's states are not bit for bit the same (another MuJoCo or "
                "dm-control release, model, build or CPU)"
                + (f"; identical on {', '.join(same)}" if same else "")
                + ". Its numbers there are not the archive's to the bit; compare the "
                "statistics (ranks and ratios of aRT)."]
