"""Faults and bad input, third pass (issue 30): real processes, real SQLite, real MuJoCo.

Each test here failed before its fix: a worker that died in a run broke the process pool
and failed the healthy runs beside it (for good: they failed again on resume), a refused
sweep left its ``--out`` folder with a ``.lock``, ``--instance 99`` printed an empty
board, killed renders left hidden partial files, four optimisers could not run on a d
that 5 does not divide, and six messages named the wrong thing.
"""

from __future__ import annotations

import os
import re
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from test_lock import stored_numbers

REPO = Path(__file__).resolve().parents[2]

# dies on the 4th ask() of a run (the budget check asks a throw-away instance once)
CRASHER = textwrap.dedent("""
    import ctypes, os
    import numpy as np

    class Opt:
        def __init__(self, dim, how):
            self.dim, self.how, self.asks = dim, how, 0
            self.mean, self.cov = np.zeros(dim), np.eye(dim)
        def ask(self):
            self.asks += 1
            if self.asks == 4:
                if self.how == "segv":
                    ctypes.string_at(0)
                os._exit(7)
            return np.full((4, self.dim), 3.0)  # far from any optimum: no early stop
        def tell(self, X, returns):
            pass
        def stop(self):
            return None

    def exit4(dim, mean, sigma, seed): return Opt(dim, "exit")
    def segv4(dim, mean, sigma, seed): return Opt(dim, "segv")
""")


def reach(*args: str, path: Path | None = None, timeout: float = 300,
          **kwargs) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(REPO)] + ([str(path)] if path else []))}
    return subprocess.run([sys.executable, "-m", "suite.cli", *args], capture_output=True,
                          text=True, timeout=timeout, env=env, **kwargs)


def error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip() and "GLFW" not in line]


def _runs(out: Path) -> dict[str, tuple[str, str | None]]:
    db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True)
    try:
        return {f"{t}/{o}": (s, e) for t, o, s, e in
                db.execute("SELECT task, optimizer, status, error FROM runs")}
    finally:
        db.close()


def _numbers_of(out: Path, optimizer: str) -> dict[str, list]:
    """The stored numbers (runs, iterations, hits) of ``optimizer``'s runs only."""
    tables = stored_numbers(out)
    return {t: [row for row in tables[t] if repr(optimizer) in row[0]]
            for t in ("runs", "iterations", "target_hits")}


# -- a worker that dies fails its own run only -------------------------------------------
def test_a_worker_death_fails_only_its_run_and_the_runs_beside_it_finish(tmp_path):
    """With two workers, the plug-ins die (os._exit(7), SIGSEGV) on their 4th ask() while a
    CMA-ES run of a reaching task is in flight beside them: before issue 30 that run was
    stored as failed (BrokenProcessPool) and failed again on every resume."""
    (tmp_path / "crash30.py").write_text(CRASHER)
    sweep = ["run", "--tasks", "viapoint", "sphere-2", "--optimizers", "cmaes",
             "crash30:exit4", "crash30:segv4", "--seeds", "0", "--instances", "1",
             "--budget", "400", "--workers", "2", "--no-render"]
    out = tmp_path / "disturbed"
    done = reach(*sweep, "--out", str(out), path=tmp_path)
    assert done.returncode == 1, done.stderr  # a sweep with failed runs
    assert "Traceback" not in done.stderr
    runs = _runs(out)
    assert len(runs) == 6
    for label, (status, error) in runs.items():
        if label.endswith("/cmaes"):
            assert status == "finished", (label, error)
        else:
            assert status == "failed", label
            death = "killed by SIGSEGV" if "segv4" in label else "exited with code 7"
            assert death in error and "BrokenProcessPool" not in error, (label, error)

    clean = tmp_path / "undisturbed"
    alone = reach(*[a for a in sweep if not a.startswith("crash30:")], "--out", str(clean),
                  path=tmp_path)
    assert alone.returncode == 0, alone.stderr
    assert _numbers_of(out, "cmaes") == _numbers_of(clean, "cmaes")
    assert _numbers_of(out, "cmaes")["iterations"]  # the comparison compares something

    again = reach(*sweep, "--out", str(out), path=tmp_path)  # resume: the culprits only
    assert again.returncode == 1, again.stderr
    assert re.search(r"runs: 2 already finished", again.stderr), again.stderr
    assert _numbers_of(out, "cmaes") == _numbers_of(clean, "cmaes")
