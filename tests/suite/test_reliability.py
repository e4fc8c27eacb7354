"""Faults and bad input (issue 11): no crash, no traceback, no orphan, no lost run.

Real processes throughout: the objective's empty batch in a subprocess, ``reach run``
killed (driver alone) or terminated, workers capped, benchmark arguments bounded, and a
Ray address where nothing listens.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest
from test_lock import CONFIG, reach_run, stored_numbers

import suite.cli
from suite.errors import ReachError
from suite.runner import engines


def _python(code: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=timeout)


def test_empty_batch_is_refused_in_a_subprocess_that_survives():
    code = (
        "import numpy as np, suite\n"
        "obj = suite.objective('viapoint', nthread=1)\n"
        "try:\n    obj(np.zeros((0, 25)))\nexcept ValueError as e:\n    print('refused:', e)\n"
        "print('alive', obj(np.zeros((1, 25)))[0])\n"
    )
    done = _python(code)
    assert done.returncode == 0, done.stderr
    assert "refused: thetas: expected shape (N, 25) with N >= 1, got an empty" in done.stdout
    assert "alive -669999.99" in done.stdout


@pytest.mark.parametrize(
    "value, message",
    [
        (np.zeros((2, 25), complex), "complex numbers"),
        (np.zeros((2, 25), bool), "booleans"),
        (np.zeros((2, 25), object), "Python objects"),
        ([["1"] * 25], "strings"),
        ([[0.0] * 25, [0.0] * 24], "rows of different lengths"),
        (np.zeros((0, 25)), "empty"),
        ([[10**400] * 25], "Python objects"),
    ],
)
def test_objective_input_check(value, message):
    obj = suite.objective("sphere-25")
    with pytest.raises(ReachError, match=message):
        obj(value)


def _descendants(pid: int) -> set[int]:
    """All processes whose parent chain reaches ``pid`` (from /proc)."""
    parents: dict[int, int] = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat") as f:
                    parents[int(name)] = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in parents.items() if pp == p]
        out.update(kids)
        todo.extend(kids)
    return out


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as f:
                if f.read().rsplit(")", 1)[1].split()[0] != "Z":
                    alive.add(pid)
        except OSError:
            pass
    return alive


def _wait_for_workers(proc, count: int, timeout: float = 60) -> set[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = _descendants(proc.pid)
        if len(kids) >= count:
            return kids
        assert proc.poll() is None, proc.communicate()[1]
        time.sleep(0.05)
    raise AssertionError("the sweep never started its workers")


def _wait_for_runs(proc, out, timeout: float = 120) -> None:
    """Until the sweep has runs in flight: past its budget check (which has a worker too)."""
    deadline = time.monotonic() + timeout
    path = out / "results.sqlite"
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()[1]
        if path.is_file():
            db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
            try:
                if db.execute("SELECT count(*) FROM runs").fetchone()[0]:
                    return
            except sqlite3.Error:
                pass
            finally:
                db.close()
        time.sleep(0.05)
    raise AssertionError("the sweep never started a run")


@pytest.mark.slow
def test_sigkill_of_the_driver_alone_leaves_no_process_and_resumes(tmp_path):
    config = tmp_path / "sweep.toml"
    config.write_text(CONFIG)
    out = tmp_path / "killed"
    proc = reach_run(config, out)
    _wait_for_runs(proc, out)
    kids = _wait_for_workers(proc, 3)  # two workers and the resource tracker
    time.sleep(1.0)  # let runs get going
    kids |= _descendants(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)  # the driver only, not its process group
    proc.wait()
    deadline = time.monotonic() + 10
    while _alive(kids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(kids), f"left behind: {_alive(kids)}"

    again = reach_run(config, out)
    _, err = again.communicate(timeout=180)
    assert again.returncode == 0, err
    clean = tmp_path / "clean"
    alone = reach_run(config, clean)
    _, err = alone.communicate(timeout=180)
    assert alone.returncode == 0, err
    assert stored_numbers(out) == stored_numbers(clean)


def _stored(out, query: str) -> int:
    db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True)
    try:
        return int(db.execute(query).fetchone()[0])
    except sqlite3.Error:
        return 0
    finally:
        db.close()


def _wait_for_iterations(proc, out, timeout: float = 600) -> None:
    """Until the sweep has stored an iteration (runs under way), however loaded the machine."""
    _wait_for_runs(proc, out, timeout)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()[1]
        if _stored(out, "SELECT count(*) FROM iterations"):
            return
        time.sleep(0.05)
    raise AssertionError("the sweep never stored an iteration")


@pytest.mark.slow
def test_sigterm_is_one_line_exit_143_and_keeps_finished_runs(tmp_path):
    """The signal is sent once runs are under way (an iteration stored: a condition, not a
    sleep that a loaded machine outruns), and the runs it keeps are counted in the file."""
    config = tmp_path / "sweep.toml"
    # runs of a few seconds each, so that the signal comes while the sweep is running even
    # on an idle machine (CONFIG's runs take a fraction of a second there)
    config.write_text('seeds = "0-5"\noptimizers = ["cmaes"]\n'
                      '[[sweep]]\ntasks = ["viapoint"]\nbudget = 2500\n')
    out = tmp_path / "terminated"
    proc = reach_run(config, out)
    _wait_for_iterations(proc, out)
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 143, err
    assert "Traceback" not in err
    assert "reach: interrupted (SIGTERM)" in err.splitlines()[-1]
    finished = _stored(out, "SELECT count(*) FROM runs WHERE status = 'finished'")
    assert 1 <= finished < 6  # the runs in flight at SIGTERM were kept; the rest not run
    again = reach_run(config, out)
    _, err2 = again.communicate(timeout=900)
    assert again.returncode == 0, err2
    assert int(re.search(r"runs: (\d+) already finished", err2).group(1)) == finished


def test_sigterm_while_the_outputs_are_written_is_one_line_exit_143(tmp_path, monkeypatch,
                                                                    capsys):
    """After the sweep, while leaderboard and plots are written, SIGTERM is still one line
    (a real signal, sent to this process from inside the output step)."""
    import suite.cli.run as run_command

    def signalled(out):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler interrupts this

    monkeypatch.setattr(run_command, "write_outputs", signalled)
    code = suite.cli.main(["run", "--tasks", "sphere-2", "--optimizers", "cmaes", "--seeds",
                           "0", "--instances", "1", "--budget", "60", "--workers", "1",
                           "--no-render", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 143 and "Traceback" not in err
    assert "reach: interrupted (SIGTERM)" in err.strip().splitlines()[-1]
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL  # the handler was put back


def test_workers_are_capped_by_cpus_and_memory(capsys):
    assert engines.cap_workers(None) <= engines.usable_cpus()
    assert engines.cap_workers(1) == 1
    capped = engines.cap_workers(1000)
    assert 1 <= capped <= engines.usable_cpus()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"workers 1000 capped to {capped}" in err[0]


def test_reach_run_with_1000_workers_warns_and_runs(tmp_path, capsys):
    code = suite.cli.main(["run", "--tasks", "sphere-2", "--optimizers", "cmaes", "--seeds", "0",
                           "--budget", "60", "--workers", "1000", "--no-render",
                           "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "workers 1000 capped to" in err and "Traceback" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["bench", "throughput", "--batch", "0"],
        ["bench", "throughput", "--batch", "-3"],
        ["bench", "throughput", "--batch", "99999999999"],
        ["bench", "throughput", "--repeats", "0"],
        ["bench", "throughput", "--threads", "0"],
        ["bench", "throughput", "--dm-episodes", "-1"],
        ["bench", "throughput", "--batch", "1.5"],
        ["bench", "rendering", "--frames", "0"],
        ["bench", "rendering", "--size", "0x480"],
        ["bench", "rendering", "--size", "99999x99999"],
        ["bench", "rendering", "--repeats", "-2"],
        ["bench", "rendering", "--size", "big"],
    ],
)
def test_bench_arguments_out_of_bounds_are_one_line_and_exit_2(argv, capsys):
    assert suite.cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("reach: error:"), err


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # closed again when the socket is


def test_ray_address_where_nothing_listens_fails_fast(tmp_path, capsys):
    pytest.importorskip("ray")
    port = _closed_port()
    code = suite.cli.main(["run", "--tasks", "sphere-2", "--optimizers", "cmaes", "--seeds", "0",
                           "--budget", "60", "--engine", "ray", "--address",
                           f"127.0.0.1:{port}", "--no-render", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and f"no Ray cluster answers at 127.0.0.1:{port}" in err[0]


def test_ray_address_check_is_bounded_by_its_timeout():
    # 192.0.2.0/24 is TEST-NET-1 (RFC 5737): never routed, connections hang until timed out
    with pytest.raises(ReachError, match="no Ray cluster answers"):
        engines.check_address("ray://192.0.2.1:10001", timeout=0.5)
    for bad in ("nohost", "host:notaport", "ray://:0", "h:70000"):
        with pytest.raises(ReachError, match="address"):
            engines.check_address(bad, timeout=0.5)
