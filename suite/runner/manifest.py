"""The manifest of an output folder: what produced its results, so nothing mixes silently.

A sweep writes into its folder's results file the configuration it ran (name,
description, the exact list of runs), the versions of the suite and of the libraries
that decide the numbers, and the command line. A later sweep into the same folder must
have the same runs and versions: then it resumes (finished runs are skipped); otherwise
it is refused with one line, never merged. The leaderboard prints the manifest in its
header.

It also records the machine (:func:`machine`): the CPU model and the BLAS library with the
kernels it chose at run time. Numbers repeat bit for bit on one machine; on another CPU
the BLAS may pick other kernels, whose rounding differs, and a search that branches on
its samples then drifts apart (same statistics, other numbers). The machine is recorded,
not compared: a resume on another machine is allowed, and the manifest says so.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import asdict, dataclass, field
from importlib import metadata
from typing import Any

import numpy  # noqa: F401 - loads the BLAS that threadpool_info reports
from threadpoolctl import threadpool_info

import suite
from suite.errors import ReachError
from suite.runner.spec import RunSpec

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


def machine() -> dict[str, Any]:
    """The CPU model, architecture, core count and the BLAS in use (library, version, the
    kernels it chose for this CPU, threads), as ``threadpoolctl`` reads them."""
    blas = [f"{i.get('internal_api')} {i.get('version')} ({i.get('architecture')} kernels, "
            f"{i.get('num_threads')} threads)" for i in threadpool_info()
            if i.get("user_api") == "blas"]
    return {"cpu": _cpu_model(), "architecture": platform.machine(),
            "cores": os.cpu_count() or 0, "blas": "; ".join(blas) or "unknown"}


@dataclass(frozen=True)
class Manifest:
    """What a sweep is: its configuration, its runs, versions and command line."""

    config: str
    description: str
    runs: list[dict[str, Any]]
    versions: dict[str, str] = field(default_factory=versions)
    command: str = ""
    created: float = field(default_factory=time.time)
    machine: dict[str, Any] = field(default_factory=machine)

    @classmethod
    def of(cls, config: str, description: str, specs: list[RunSpec],
           command: str = "") -> Manifest:
        """The manifest of a sweep of ``specs``, its runs' keys in a fixed order."""
        runs = sorted((s.key.as_dict() for s in specs),
                      key=lambda d: tuple(str(d[k]) for k in sorted(d)))
        return cls(config, description, runs, command=command)

    def as_dict(self) -> dict[str, Any]:
        """The manifest as plain data (what the results file stores as JSON)."""
        return asdict(self)


def check_compatible(stored: dict[str, Any], new: Manifest, where: str) -> None:
    """Refuse ``new`` when the folder's ``stored`` manifest describes another sweep."""
    if not stored:
        return
    old_runs = {tuple(sorted(r.items())) for r in stored.get("runs", [])}
    new_runs = {tuple(sorted(r.items())) for r in new.runs}
    if old_runs != new_runs:
        added, dropped = len(new_runs - old_runs), len(old_runs - new_runs)
        raise ReachError(
            f"{where}: holds another sweep ({stored.get('config')!r}, {len(old_runs)} runs; "
            f"this one has {added} runs it lacks and lacks {dropped} of its); use another "
            "output folder, or delete this one to start over"
        )
    old_versions = stored.get("versions", {})
    changed = [f"{k} {old_versions.get(k)} -> {v}" for k, v in new.versions.items()
               if k != "python" and old_versions.get(k) != v]
    if changed:
        raise ReachError(
            f"{where}: its results were made with other versions ({', '.join(changed)}); "
            "use another output folder"
        )


__all__ = ["Manifest", "check_compatible", "versions"]
