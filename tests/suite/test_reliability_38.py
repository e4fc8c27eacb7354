"""Sweeps that end (issue 38): the record stream never blocks the driver.

Both faults here hung ``reach run`` before each worker had a pipe of its own
(:mod:`suite.runner.engines.local`): a worker killed after the length of a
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


# -- the roster build, as docs/protocol.md writes it -------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("tasks", [[], ["--tasks", "rosenbrock-8"]])
def test_the_reference_roster_build_starts_and_stores_runs(tmp_path, tasks):
    """``reach run v1 --out DIR`` (no --optimizers): a TypeError before issue 38. The build
    takes days; it is stopped (SIGTERM twice: the first waits for the run in flight) once
    its first run has started, and says so in one line."""
    import os
    import signal
    import sys
    import time

    from test_reliability_30 import REPO

    out = tmp_path / "roster"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen([sys.executable, "-m", "suite.cli", "run", "v1", *tasks,
                             "--workers", "1", "--no-render", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / "results.sqlite").is_file() and _statuses(out):
                break
            time.sleep(1)
        assert proc.poll() is None, proc.communicate()[1]
        proc.send_signal(signal.SIGTERM)
        time.sleep(2)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err
    assert "Traceback" not in err and "interrupted (SIGTERM)" in err, err


def test_a_sigterm_after_the_interrupted_sweep_has_nothing_left_to_stop():
    """interrupt_on_sigterm: a SIGTERM in the block raises SweepInterrupted; with
    then_ignore (the reach process) a second SIGTERM after a block so interrupted is
    ignored, so the process prints its line and exits 143 instead of being killed by the
    default action on its way out; without it, or after a block not interrupted, the
    previous handler is back (an in-process caller keeps its signals)."""
    import os
    import signal

    from suite.runner.engines import SweepInterrupted, interrupt_on_sigterm

    original = signal.getsignal(signal.SIGTERM)
    try:
        for then_ignore in (False, True):
            with interrupt_on_sigterm(then_ignore=then_ignore):
                pass
            assert signal.getsignal(signal.SIGTERM) is original
        with pytest.raises(SweepInterrupted) as caught, interrupt_on_sigterm():
            os.kill(os.getpid(), signal.SIGTERM)
        assert caught.value.signum == signal.SIGTERM
        assert signal.getsignal(signal.SIGTERM) is original
        with pytest.raises(SweepInterrupted), interrupt_on_sigterm(then_ignore=True):
            os.kill(os.getpid(), signal.SIGTERM)
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
        os.kill(os.getpid(), signal.SIGTERM)  # ignored: this test process lives on
    finally:
        signal.signal(signal.SIGTERM, original)


# -- I/O errors name their path and argument ---------------------------------------------
def test_io_errors_name_the_argument_and_the_cause(tmp_path):
    import errno

    from suite.files import io_error

    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    full = OSError(errno.ENOSPC, "No space left on device")
    assert str(io_error("--out", tmp_path / "r", full)) == (
        f"--out {tmp_path / 'r'}: no space left on the device of {tmp_path / 'r'}")
    exists = OSError(errno.EEXIST, "File exists")
    assert str(io_error("--page", a_file, exists)) == (
        f"--page {a_file}: {a_file} is a file, not a folder")
    under = OSError(errno.ENOTDIR, "Not a directory")
    assert str(io_error("--out", a_file / "x.csv", under)) == (
        f"--out {a_file / 'x.csv'}: {a_file} is a file, not a folder")


def test_page_on_a_file_is_one_line_naming_page(tmp_path, capsys):
    from test_archive_damage import _tiny_v1_folder

    from suite.cli import main

    folder, page = tmp_path / "mine", tmp_path / "page"
    _tiny_v1_folder(folder)
    page.write_text("not a folder")
    assert main(["leaderboard", str(folder), "--reference", "v1", "--page", str(page)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"reach: error: --page {page}: {page} is a file, not a folder", err
    assert main(["leaderboard", str(folder), "--reference", "v1", "--instance", "99"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "--instance 99" in err[-1] and "instances 11-25" in err[-1], err


# -- the v1 sweep of the issue, with a plug-in that dies on its fourth ask() -------------
@pytest.mark.slow
def test_the_v1_sweep_with_a_dying_plugin_ends_and_the_others_equal_an_undisturbed_one(
        tmp_path):
    from test_reliability_30 import CRASHER, _numbers_of

    (tmp_path / "crash30.py").write_text(CRASHER)
    sweep = ["run", "v1", "--tasks", "rosenbrock-8", "--optimizers", "random",
             "crash30:exit4", "--workers", "2", "--no-render"]
    try:
        # 45 s each on 2 cores: a hang fails here, with stacks, before pytest's 600 s
        done = reach(*sweep, "--out", str(tmp_path / "disturbed"), path=tmp_path,
                     timeout=270)
        clean = reach(*sweep[:5], "random", *sweep[7:], "--out", str(tmp_path / "clean"),
                      path=tmp_path, timeout=270)
    except subprocess.TimeoutExpired:
        pytest.fail("the v1 sweep with a dying plug-in did not end")
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert clean.returncode == 0, clean.stderr
    statuses = _statuses_all(tmp_path / "disturbed")
    assert {s for o, s in statuses if o == "crash30:exit4"} == {"failed"}
    assert {s for o, s in statuses if o == "random"} == {"finished"}
    assert _numbers_of(tmp_path / "disturbed", "random") == _numbers_of(tmp_path / "clean",
                                                                        "random")


def _statuses_all(out) -> list[tuple[str, str]]:
    db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True)
    try:
        return list(db.execute("SELECT optimizer, status FROM runs"))
    finally:
        db.close()
