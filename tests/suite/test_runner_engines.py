"""Engines and restarts: local processes and Ray give the same numbers; a sweep killed with
SIGKILL and started again ends with exactly the numbers of an uninterrupted one."""

from __future__ import annotations

import os
import signal
import sqlite3
import time

import pytest
from test_lock import reach_run, stored_numbers

from suite.runner import RunSpec, run_sweep
from suite.runner.store import open_results, results_path

SPECS = [
    RunSpec("sphere-4", "cmaes", 0, 120),
    RunSpec("rosenbrock-4", "more-rls", 1, 160),
    RunSpec("sphere-4-noisy", "more-ls", 2, 150),
    RunSpec("rosenbrock-4", "more-blr-published", 0, 120),
    RunSpec("viapoint-noisy", "cmaes", 0, 48),
    RunSpec("viapoint", "more-rls", 1, 36),
]


@pytest.mark.slow
def test_local_and_ray_engines_give_bitwise_equal_results(tmp_path):
    pytest.importorskip("ray")
    local = run_sweep(SPECS, tmp_path / "local", engine="local", workers=2, progress=False)
    ray_ = run_sweep(SPECS, tmp_path / "ray", engine="ray", workers=2, progress=False)
    assert local.finished == ray_.finished == len(SPECS) and not local.failed
    a, b = stored_numbers(tmp_path / "local"), stored_numbers(tmp_path / "ray")
    assert len(a["runs"]) == len(SPECS) and len(a["iterations"]) > 50
    assert a == b  # floats compared exactly (repr), thetas as float64 bytes
    with open_results(tmp_path / "ray") as store:
        assert {r.versions["suite"] for r in store.runs()} == {__import__("suite").__version__}


KILL_CONFIG = """
seeds = "0-3"
optimizers = ["more-rls", "cmaes"]
[[sweep]]
tasks = ["rosenbrock-4"]
budget = 1200
[[sweep]]
tasks = ["sphere-4"]
budget = 400
"""


def _count(out, status) -> int:
    try:
        db = sqlite3.connect(f"file:{results_path(out)}?mode=ro", uri=True, timeout=5)
        n = db.execute("SELECT count(*) FROM runs WHERE status = ?", (status,)).fetchone()[0]
        db.close()
        return n
    except sqlite3.OperationalError:  # not created yet
        return 0


@pytest.mark.slow
def test_killed_sweep_resumes_without_loss_or_duplicates(tmp_path):
    config = tmp_path / "kill.toml"
    config.write_text(KILL_CONFIG)
    total = 2 * 2 * 4
    killed = tmp_path / "killed"
    proc = reach_run(config, killed)
    deadline = time.monotonic() + 120
    while _count(killed, "finished") < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the driver and its workers, no clean-up
    proc.wait()
    done_at_kill, running_at_kill = _count(killed, "finished"), _count(killed, "running")
    assert 3 <= done_at_kill < total, "the kill should land in the middle of the sweep"
    assert running_at_kill >= 1

    again = reach_run(config, killed)
    _, err = again.communicate(timeout=120)
    assert again.returncode == 0, err
    assert f"{done_at_kill} already finished" in err

    clean = tmp_path / "clean"
    uninterrupted = reach_run(config, clean)
    _, err = uninterrupted.communicate(timeout=120)
    assert uninterrupted.returncode == 0, err

    with open_results(killed) as store:
        rows = store.runs()
    assert len(rows) == total and all(r.status == "finished" for r in rows)
    # nothing lost, nothing duplicated, same numbers in every table
    assert stored_numbers(killed) == stored_numbers(clean)


def test_idle_local_workers_exit_by_themselves_when_the_engine_closes():
    """close() tells idle workers to stop and they exit with code 0, none killed (a worker
    that missed the word waited out the shutdown deadline and was killed: -9)."""
    from suite.runner.engines import LocalEngine, WorkerLost

    engine = LocalEngine(2)
    assert engine.call(os.getpid, timeout=120) != os.getpid()  # it ran in a worker
    processes = [w.process for w in engine._workers]
    engine.close()
    assert [p.exitcode for p in processes] == [0]
    assert engine._workers == []
    # a worker that dies in a call is named, and the engine starts a fresh one after it
    with pytest.raises(WorkerLost, match="exited with code 3"):
        engine.call(os._exit, 3, timeout=120)
    assert engine.call(int, "7", timeout=120) == 7
    engine.close()
