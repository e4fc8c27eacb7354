"""One output folder, one writer (issue 11): the folder lock and two concurrent sweeps."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import time

import pytest

from suite.errors import ReachError
from suite.runner.lock import LOCK_NAME, FolderLock
from suite.runner.schema import KEY_FIELDS
from suite.runner.store import results_path

# random search spends its whole budget (it never reaches 1e-8), so the first sweep is
# still running when the second one starts: about 10 s a run here
CONFIG = """
seeds = "0-1"
optimizers = ["random", "cmaes"]
[[sweep]]
tasks = ["rosenbrock-4"]
budget = 400000
[[sweep]]
tasks = ["sphere-4"]
budget = 400
"""

_NOT_NUMBERS = ("id", "started", "ended", "versions", "wall_time", "cpu_optimizer")


def stored_numbers(out_dir) -> dict[str, list]:
    """Every table of a results file, rows keyed by run key, without ids, times, versions."""
    db = sqlite3.connect(f"file:{results_path(out_dir)}?mode=ro", uri=True)
    try:
        keys = {row[0]: row[1:] for row in
                db.execute(f"SELECT id, {', '.join(KEY_FIELDS)} FROM runs")}
        tables = [r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")]
        out = {}
        for table in tables:
            cursor = db.execute(f"SELECT * FROM {table}")
            names = [d[0] for d in cursor.description]
            keep = [i for i, n in enumerate(names)
                    if n not in _NOT_NUMBERS and not n.startswith("time") and n != "run_id"]
            run = names.index("id") if table == "runs" else (
                names.index("run_id") if "run_id" in names else None)
            rows = []
            for row in cursor:
                key = keys.get(row[run]) if run is not None else ()
                if table == "manifest" and row[0] in ("command", "created", "machine", "sweeps"):
                    continue
                rows.append((repr(key), *(repr(row[i]) for i in keep)))
            out[table] = sorted(rows)
        return out
    finally:
        db.close()


def reach_run(config, out, *extra) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "suite.cli", "run", "--config", str(config), "--out", str(out),
         "--workers", "2", "--no-render", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )


def test_second_lock_is_refused_with_the_holders_pid_and_freed_on_release(tmp_path):
    first = FolderLock(tmp_path / "out").acquire()
    assert (tmp_path / "out" / LOCK_NAME).read_text().strip() == str(os.getpid())
    with pytest.raises(ReachError, match=rf"another sweep \(pid {os.getpid()}\)"):
        FolderLock(tmp_path / "out").acquire()
    first.release()
    with FolderLock(tmp_path / "out") as again:
        assert again.held


def test_lock_of_a_killed_process_is_free(tmp_path):
    code = ("import sys, time; from suite.runner.lock import lock_folder; "
            f"lock_folder({str(tmp_path)!r}); print('locked', flush=True); time.sleep(60)")
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(ReachError, match=f"pid {holder.pid}"):
            FolderLock(tmp_path).acquire()
    finally:
        holder.kill()
        holder.wait()
    FolderLock(tmp_path).acquire().release()  # the kernel freed it: no stale lock


def test_unwritable_folder_is_one_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ReachError, match="cannot create the lock file"):
        FolderLock(blocker / "sub").acquire()


def _wait_for_running(out, proc, timeout=60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"the first sweep ended early: {proc.communicate()[1]}")
        try:
            db = sqlite3.connect(f"file:{results_path(out)}?mode=ro", uri=True, timeout=5)
            n = db.execute("SELECT count(*) FROM runs").fetchone()[0]
            db.close()
            if n:
                return
        except sqlite3.OperationalError:
            pass
        time.sleep(0.05)
    raise AssertionError("the first sweep never started a run")


@pytest.mark.slow
def test_two_concurrent_sweeps_into_one_folder(tmp_path):
    config = tmp_path / "sweep.toml"
    config.write_text(CONFIG)
    shared = tmp_path / "shared"
    first = reach_run(config, shared)
    _wait_for_running(shared, first)
    second = reach_run(config, shared)
    _, err2 = second.communicate(timeout=120)
    _, err1 = first.communicate(timeout=180)
    assert second.returncode == 2, err2
    lines = [line for line in err2.splitlines() if line.strip()]
    assert len(lines) == 1 and f"another sweep (pid {first.pid})" in lines[0], err2
    assert "Traceback" not in err2
    assert first.returncode == 0, err1

    clean = tmp_path / "clean"
    alone = reach_run(config, clean)
    _, err = alone.communicate(timeout=180)
    assert alone.returncode == 0, err
    assert stored_numbers(shared) == stored_numbers(clean)
    assert len(stored_numbers(clean)["runs"]) == 8
