"""The manifest of an output folder: what produced its results, so nothing mixes silently.

A sweep writes into its folder's results file the configuration it ran (name,
description, the exact list of runs), the protocol it ran (:mod:`suite.runner.protocol`,
if any), the versions of the suite and of the libraries that decide the numbers, the
commit of the checkout (:func:`git_commit`), the command line, the target ladder of each
task and a fingerprint of each (task, instance) it ran (:func:`instance_fingerprint`). A
later sweep into the same folder resumes it (finished runs are skipped) or adds to it:
runs of new optimisers, instances or seeds are added when they are compatible with the
folder's runs (:func:`first_difference`: same versions and protocol, tasks the folder
has (any board of its protocol, in a folder of one) with their budgets and objective
options, the same ladders and instance definitions); otherwise the sweep is refused in
one line naming the first difference. The rows already there are never touched. The
manifest keeps the history: ``sweeps`` lists every sweep that wrote to the folder
(configuration, command, time, versions, machine, runs planned); its other fields are
the first sweep's, with ``runs``, ``ladders`` and ``instances`` the union of all. The
leaderboard prints the manifest in its header.

It also records the machine (:func:`machine`): the CPU model and the BLAS library with the
kernels it chose at run time. Numbers repeat bit for bit on one machine; on another CPU
the BLAS may pick other kernels, whose rounding differs, and a search that branches on
its samples then drifts apart (same statistics, other numbers). The machine is recorded,
not compared: a resume on another machine is allowed, and the manifest says so.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import platform
import re
import subprocess
import time
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np  # also loads the BLAS that threadpool_info reports
from threadpoolctl import threadpool_info

import suite
from suite.errors import ReachError
from suite.objectives import check_name, ladder, objective
from suite.objectives.targets import is_reaching_task
from suite.runner.spec import RunSpec
from suite.tasks.instances import instance_spec

VERSIONED = ("mujoco", "dm-control", "cmaes", "numpy", "scipy", "nlopt", "nevergrad")


def versions() -> dict[str, str]:
    """Versions of the suite, Python and the libraries that decide a run's numbers."""
    out = {"suite": suite.__version__, "python": platform.python_version()}
    for dist in VERSIONED:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "missing"
    return out


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def same_blas(a: str | None, b: str | None) -> bool:
    """Whether two :func:`machine` BLAS descriptions name the same libraries and kernels (in
    any order: a manifest of an older reach kept the load order)."""
    return sorted((a or "").split("; ")) == sorted((b or "").split("; "))


def blas_kernels(blas: str | None) -> str:
    """The kernel families a :func:`machine` BLAS description names, e.g. ``SkylakeX``
    (sorted, ``+``-joined where the libraries chose different ones); ``unknown`` where it
    names none. What bit-for-bit pins are keyed by: OpenBLAS picks its kernels by the
    CPU's instruction set, and the same instruction set gives the same rounding."""
    found = sorted(set(re.findall(r"\((\S+) kernels", blas or "")))
    return "+".join(found) or "unknown"


AVX512_KERNELS = ("SkylakeX", "Cooperlake", "SapphireRapids")
"""OpenBLAS's kernel families that use AVX-512 themselves (on a CPU where numpy's loops do)."""


def numpy_simd() -> str:
    """The widest x86 vector extension that numpy's own loops dispatch to on this machine:
    ``AVX-512`` (numpy's ``AVX512_SKX`` group), ``AVX2``, or ``baseline`` (older x86, other
    architectures). numpy picks it at import, apart from the BLAS."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as features
    if features.get("AVX512_SKX"):
        return "AVX-512"
    return "AVX2" if features.get("AVX2") else "baseline"


def numeric_platform(host: dict[str, Any]) -> str:
    """What bit-for-bit pins are keyed by, of a :func:`machine` record ``host``: the BLAS
    kernels (:func:`blas_kernels`), and ``+numpy-AVX-512`` where numpy's own loops run
    AVX-512 beside kernels that do not (:data:`AVX512_KERNELS`).

    The kernels alone do not decide the rounding: OpenBLAS 0.3.30 does not know the AMD
    EPYC of the Zen 5 family and gives it its ``Haswell`` kernels, while numpy uses the
    CPU's AVX-512 (its AVX-512 ``exp``, ``log``, ... round otherwise than its AVX2 ones), and
    there the episodes and the optimisers' iterations differ in their last bits from those
    of an AMD EPYC without AVX-512 on the same kernels.  A record without ``simd`` (a
    manifest of an older reach) is keyed by its kernels, as it was."""
    kernels = blas_kernels(host.get("blas"))
    own = set(kernels.split("+")) & set(AVX512_KERNELS)
    if host.get("simd") == "AVX-512" and not own and kernels != "unknown":
        return kernels + "+numpy-AVX-512"
    return kernels


MACHINE_FIELDS = ("CPU", "BLAS")  # what comparable() names beside the libraries


def comparable(a: dict[str, Any], b: dict[str, Any], machine: bool = True) -> list[str]:
    """What differs between the manifests ``a`` and ``b`` in what decides a run's numbers:
    the names of the libraries of ``b`` whose versions differ (python aside) and, with
    ``machine``, ``"CPU"`` (the model) and ``"BLAS"`` (libraries and kernels,
    :func:`same_blas`, and numpy's vector extension where both record it). Empty: the
    numbers repeat bit for bit. The one rule of the sweep
    (a folder takes runs of the same versions, from any machine: a Ray cluster's are
    many), the archive's build (one machine) and the merge with an archive (a warning per
    difference)."""
    ours, theirs = a.get("versions", {}), b.get("versions", {})
    out = [k for k in theirs if k != "python" and ours.get(k) != theirs.get(k)]
    if machine:
        mine, other = a.get("machine", {}), b.get("machine", {})
        if mine.get("cpu") != other.get("cpu"):
            out.append("CPU")
        simd = (mine.get("simd"), other.get("simd"))  # older manifests do not record it
        if not same_blas(mine.get("blas"), other.get("blas")) or (
                None not in simd and simd[0] != simd[1]):
            out.append("BLAS")
    return out


def machine() -> dict[str, Any]:
    """The CPU model, architecture, core count, the BLAS in use (library, version, the
    kernels it chose for this CPU, threads), as ``threadpoolctl`` reads them, and the vector
    extension of numpy's own loops (:func:`numpy_simd`)."""
    blas = sorted(f"{i.get('internal_api')} {i.get('version')} ({i.get('architecture')} "
                  f"kernels, {i.get('num_threads')} threads)" for i in threadpool_info()
                  if i.get("user_api") == "blas")  # sorted: the load order varies
    return {"cpu": _cpu_model(), "architecture": platform.machine(),
            "cores": os.cpu_count() or 0, "blas": "; ".join(blas) or "unknown",
            "simd": numpy_simd()}


def git_commit(where: Path | None = None) -> str:
    """The commit of the checkout holding ``where`` (default: this module; ``-dirty`` with
    local changes to tracked files), or ``unknown`` outside a git checkout."""
    where = where or Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=where, capture_output=True, text=True, timeout=10,
                               check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")


def instance_fingerprint(task: str, instance: int) -> str:
    """16 hex digits of SHA-256 over what defines ``instance`` of ``task``: the reaching
    task's spec (waypoints, hole, arm, noise: :func:`suite.tasks.instances.instance_spec`)
    or the test function's dimension and shift. Equal fingerprints: the same problem."""
    if is_reaching_task(task):
        text = json.dumps(dataclasses.asdict(instance_spec(task, instance)), sort_keys=True,
                          default=str)
        data = text.encode()
    else:
        obj = objective(task, instance=instance)
        data = f"{task}/{obj.dim}/".encode() + np.ascontiguousarray(obj.shift, "<f8").tobytes()
    return hashlib.sha256(data).hexdigest()[:16]


def instance_fingerprints(specs: list[RunSpec]) -> dict[str, str]:
    """``{"task/instance": fingerprint}`` of every (task, instance) of ``specs`` (a reaching
    instance's draw solves inverse kinematics: about 0.1-0.3 s of CPU each)."""
    pairs = sorted({(s.task, int(s.instance)) for s in specs})
    return {f"{t}/{k}": instance_fingerprint(t, k) for t, k in pairs}


def _known(task: str) -> bool:
    """Whether the suite knows ``task`` (:func:`suite.objectives.check_name`)."""
    try:
        check_name(task)
    except (ReachError, ValueError):
        return False
    return True


@dataclass(frozen=True)
class Manifest:
    """What a sweep is: its configuration, its runs, versions and command line, the protocol
    it ran, the ladders of its tasks and the fingerprints of its instances."""

    config: str
    description: str
    runs: list[dict[str, Any]]
    versions: dict[str, str] = field(default_factory=versions)
    command: str = ""
    created: float = field(default_factory=time.time)
    machine: dict[str, Any] = field(default_factory=machine)
    protocol: str | None = None
    commit: str = field(default_factory=git_commit)
    ladders: dict[str, list[float]] = field(default_factory=dict)
    instances: dict[str, str] = field(default_factory=dict)  # "task/instance" -> fingerprint
    code: dict[str, dict[str, str]] = field(default_factory=dict)  # optimiser -> its code's
    # fingerprint (suite.runner.code)
    physics: dict[str, str] = field(default_factory=dict)  # reaching task -> the fingerprint
    # of its fixed episode (suite.runner.physics)

    @classmethod
    def of(cls, config: str, description: str, specs: list[RunSpec],
           command: str = "", protocol: str | None = None) -> Manifest:
        """The manifest of ``specs``; its ``instances`` are filled by the sweep
        (:func:`instance_fingerprints`, while the budget check runs in a worker). A task the
        suite does not know has no ladder here: the sweep refuses it, naming the flag or
        file key that gave it (:func:`suite.runner.sweep.check_runs`)."""
        runs = sorted((s.key.as_dict() for s in specs), key=_run_order)
        tasks = sorted({s.task for s in specs if _known(s.task)})
        return cls(config, description, runs, command=command, protocol=protocol,
                   ladders={t: list(ladder(t).targets) for t in tasks})

    def as_dict(self) -> dict[str, Any]:
        """The manifest as plain data (what the results file stores as JSON)."""
        return asdict(self)

    def sweep_entry(self) -> dict[str, Any]:
        """This sweep as an entry of a folder's history (``sweeps``)."""
        return {"config": self.config, "description": self.description,
                "command": self.command, "created": self.created, "versions": self.versions,
                "machine": self.machine, "protocol": self.protocol, "commit": self.commit,
                "runs": len(self.runs)}


def _run_order(run: dict[str, Any]) -> tuple:
    return tuple(str(run[k]) for k in sorted(run))


def _boards(runs: list[dict[str, Any]]) -> dict[str, set[tuple[str, int]]]:
    """task -> its (objective options, budget) pairs."""
    out: dict[str, set[tuple[str, int]]] = {}
    for r in runs:
        out.setdefault(r["task"], set()).add((r["objective_options"], int(r["budget"])))
    return out


def first_difference(stored: dict[str, Any], new: Manifest) -> str | None:
    """The first way the sweep ``new`` differs from the folder whose manifest is ``stored``,
    in words, or None when its runs can be added: versions, protocol, a task the folder
    lacks (allowed in a folder of a protocol: its boards are fixed), a budget or objective
    options its task has not, a ladder, an instance's definition (fields a manifest of an
    older reach lacks are not compared)."""
    old_versions = stored.get("versions", {})
    changed = [f"{k} {old_versions.get(k)} -> {new.versions[k]}"
               for k in comparable(stored, {"versions": new.versions}, machine=False)]
    if changed:
        return f"its results were made with other versions ({', '.join(changed)})"
    old_protocol = stored.get("protocol")
    if old_protocol != new.protocol:
        def name(p: str | None) -> str:
            return f"protocol {p!r}" if p else "no protocol"
        return f"it holds runs of {name(old_protocol)}, this sweep is of {name(new.protocol)}"
    boards = _boards(stored.get("runs", []))
    for run in new.runs:
        task, options, budget = run["task"], run["objective_options"], int(run["budget"])
        if task not in boards:
            if new.protocol is not None:  # a board of the same protocol: its budget is fixed
                continue
            return (f"task {task!r}: the folder has no runs of it (its tasks: "
                    f"{', '.join(sorted(boards))}); a folder takes new optimisers, instances "
                    "and seeds of its tasks")
        if (options, budget) not in boards[task]:
            budgets = sorted({b for _, b in boards[task]})
            if budget not in budgets:
                return (f"task {task!r}: budget {budget}, the folder's runs of it have "
                        f"{', '.join(map(str, budgets))}")
            kinds = sorted({o for o, b in boards[task] if b == budget})
            return (f"task {task!r}: objective options {options}, the folder's runs of it "
                    f"have {' or '.join(kinds)}")
    old_ladders = stored.get("ladders", {})
    for task, targets in new.ladders.items():
        if task in old_ladders and [float(t) for t in old_ladders[task]] != targets:
            return (f"task {task!r}: target ladder {targets}, the folder's runs were scored on "
                    f"{old_ladders[task]}")
    old_instances = stored.get("instances", {})
    for key, fingerprint in new.instances.items():
        if key in old_instances and old_instances[key] != fingerprint:
            task, instance = key.rsplit("/", 1)
            return (f"task {task!r} instance {instance}: defined otherwise than when the "
                    f"folder's runs were made (fingerprint {old_instances[key]} -> "
                    f"{fingerprint}: the instance code changed)")
    return None


def check_compatible(stored: dict[str, Any], new: Manifest, where: str) -> None:
    """Refuse ``new`` in one line naming the first difference when its runs cannot join the
    folder whose manifest is ``stored`` (:func:`first_difference`)."""
    if not stored:
        return
    difference = first_difference(stored, new)
    if difference is not None:
        raise ReachError(f"{where}: cannot add this sweep to the folder: {difference}; use "
                         "another output folder")


def merge_manifests(stored: dict[str, Any], new: Manifest, where: str) -> dict[str, Any]:
    """The folder's manifest once ``new`` has joined it (refused as :func:`check_compatible`
    says): the first sweep's fields, the union of runs, ladders, instances, code and physics
    fingerprints, and the
    history ``sweeps`` with ``new`` appended."""
    if not stored:
        return {**new.as_dict(), "sweeps": [new.sweep_entry()]}
    check_compatible(stored, new, where)
    history = list(stored.get("sweeps") or [{  # a folder of an older reach: its one sweep
        k: stored.get(k) for k in ("config", "description", "command", "created",
                                   "versions", "machine", "protocol")}
        | {"runs": len(stored.get("runs", []))}])
    runs = {tuple(sorted(r.items())): r for r in [*stored.get("runs", []), *new.runs]}
    return {**stored, "runs": sorted(runs.values(), key=_run_order),
            "ladders": {**stored.get("ladders", {}), **new.ladders},
            "instances": {**stored.get("instances", {}), **new.instances},
            "code": {**stored.get("code", {}), **new.code},
            # the first sweep's physics stays: the folder's runs were made with it
            "physics": {**new.physics, **stored.get("physics", {})},
            "protocol": stored.get("protocol"), "sweeps": [*history, new.sweep_entry()]}


__all__ = ["Manifest", "check_compatible", "first_difference", "git_commit",
           "instance_fingerprint", "machine", "same_blas",
           "instance_fingerprints", "merge_manifests", "versions"]
