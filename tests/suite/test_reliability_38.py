"""Sweeps that end (issue 38): the record stream never blocks the driver.

Both faults here hung ``reach run`` before the record pipe
(:mod:`suite.runner.engines.record_pipe`): a worker killed after the length of a
message and before its body left the driver's ``Queue.get_nowait`` waiting for the rest
for ever, and a worker that queued more than the pipe's 64 KiB after the driver's last
read blocked the shutdown in ``Queue._finalize_join``. Each sweep runs in a subprocess
with a timeout, so that a hang fails the test instead of hanging the suite.
"""

from __future__ import annotations

import sqlite3
import subprocess
import textwrap

import pytest
from test_reliability_30 import reach

# Fault injection through the worker's own record writer (the engine's module global):
# ``cut`` writes the length of a 1 MB message and 100 bytes of it, then the process dies;
# ``flood`` sends 20,000 batches of 1 kB under a token no run has (the driver ignores
# them) at the end of the run, after which the run ends normally: the driver's last read
# finds the pipe empty for a moment long before the 20 MB have passed.
FAULTS = textwrap.dedent("""
    import os, struct
    import numpy as np
    import suite.runner.engines.local as local

    def _fd(sink):
        writer = getattr(sink, "_writer", None) or getattr(sink, "_connection")
        return writer.fileno()

    class Opt:
        def __init__(self, dim, how):
            self.dim, self.how, self.asks = dim, how, 0
            self.mean, self.cov = np.zeros(dim), np.eye(dim)
        def ask(self):
            self.asks += 1
            if self.how == "cut" and self.asks == 4 and local._SINK is not None:
                os.write(_fd(local._SINK), struct.pack("!q", 1 << 20) + b"x" * 100)
                os._exit(7)
            return np.full((4, self.dim), 3.0)
        def tell(self, X, returns):
            if self.how == "flood" and self.asks == 5 and local._SINK is not None:
                for _ in range(20000):
                    local._SINK.put((-1, [b"x" * 1000]))
        def stop(self):
            return "done" if self.asks >= 5 else None

    def cut(dim, mean, sigma, seed): return Opt(dim, "cut")
    def flood(dim, mean, sigma, seed): return Opt(dim, "flood")
""")

SWEEP = ["run", "--tasks", "sphere-2", "--seeds", "0", "--instances", "1", "--budget",
         "400", "--workers", "2", "--no-render"]


def _statuses(out) -> dict[str, str]:
    db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True)
    try:
        return dict(db.execute("SELECT optimizer, status FROM runs"))
    finally:
        db.close()


@pytest.fixture()
def faults(tmp_path):
    (tmp_path / "faults38.py").write_text(FAULTS)
    return tmp_path


def test_a_worker_killed_between_a_messages_length_and_its_body_fails_alone(faults):
    out = faults / "cut"
    try:
        done = reach(*SWEEP, "--optimizers", "cmaes", "faults38:cut", "--out", str(out),
                     path=faults, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("the sweep hung on a message cut off by its writer's death")
    assert done.returncode == 1, done.stderr
    assert "Traceback" not in done.stderr
    statuses = _statuses(out)
    assert statuses["cmaes"] == "finished", statuses
    assert statuses["faults38:cut"] == "failed", statuses


def test_a_sweep_ends_when_a_worker_queued_more_than_the_pipe_holds(faults):
    out = faults / "flood"
    try:
        done = reach(*SWEEP, "--optimizers", "faults38:flood", "random", "--out", str(out),
                     path=faults, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("the sweep hung at shutdown with more than a pipe's worth queued")
    assert done.returncode == 0, done.stderr
    assert set(_statuses(out).values()) == {"finished"}
