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
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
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
    """``reach ARGS`` in a subprocess. One that has not ended after ``timeout`` seconds
    fails the test with the Python stacks of every process of it (SIGABRT with
    ``PYTHONFAULTHANDLER``): a hang says where it was."""
    env = {**os.environ, "PYTHONFAULTHANDLER": "1", "PYTHONPATH": os.pathsep.join(
        [str(REPO)] + ([str(path)] if path else []))}
    proc = subprocess.Popen([sys.executable, "-m", "suite.cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, **kwargs)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        for pid in [*_descendants(proc.pid), proc.pid]:
            try:
                os.kill(pid, signal.SIGABRT)
            except OSError:
                pass
        try:
            out, err = proc.communicate(timeout=30)
        finally:
            proc.kill()
        pytest.fail(f"reach {' '.join(args)} did not end within {timeout:g} s; its "
                    f"stderr and stacks:\n{err[-20000:]}")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _descendants(pid: int) -> list[int]:
    """The processes under ``pid`` (from /proc), children after their parents."""
    parents: dict[int, list[int]] = {}
    for name in os.listdir("/proc"):
        try:
            with open(f"/proc/{name}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        parents.setdefault(ppid, []).append(int(name))
    found, todo = [], [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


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
    for label, (status, error) in sorted(runs.items(), key=lambda kv: "cmaes" not in kv[0]):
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


# -- every registered optimiser runs with its defaults on every objective of the suite ---
def _objective_dims() -> list[int]:
    """The dimensions of the suite's objectives: every task size (``links x basis`` DMP
    weights, one goal offset more per joint with ``learn_goal``) and the test functions at
    d = 2, 7, 8, 15 (a d that 5 does not divide, a prime)."""
    from suite.tasks import TASKS

    tasks = {s.links * s.basis for s in TASKS.values()}
    tasks |= {s.links * (s.basis + 1) for s in TASKS.values()}
    return sorted(tasks | {2, 7, 8, 15})


def test_objective_dims_are_those_the_objectives_report():
    import suite

    assert suite.objective("viapoint").dim == 25
    assert suite.objective("hole-10x5", learn_goal=True).dim == 60
    assert {2, 7, 8, 15, 25, 30, 50, 200, 220} <= set(_objective_dims())


@pytest.mark.parametrize("name", sorted(__import__("more").OPTIMIZERS))
def test_every_optimizer_runs_with_its_defaults_on_every_objective_dim(name):
    """Before issue 30 more-ls-block, -ls-auto, -rls-block and -rls-auto refused d = 7, 8
    (their block of 5). The task sizes above 30 (50 ... 220) are all multiples of 5, as 25
    is, so their defaults follow the same rule (asserted); a full quadratic there takes
    seconds per tell, so they are not run here."""
    import numpy as np

    from more import make_optimizer
    from more.registry import is_available

    if not is_available(name):
        pytest.skip(f"{name}: optional dependency missing")
    assert all(d % 5 == 0 for d in _objective_dims() if d > 30)
    dims = [d for d in _objective_dims() if d <= 30]
    assert dims == [2, 7, 8, 15, 25, 30]
    for d in dims:
        opt = make_optimizer(name, dim=d, seed=0, budget=10_000)
        try:
            X = opt.ask()
            assert X.shape[1] == d and np.all(np.isfinite(X)), (name, d)
            opt.tell(X, -np.sum((X - 1.0) ** 2, axis=1))
            assert opt.ask().shape[1] == d
        finally:
            if hasattr(opt, "close"):
                opt.close()


def test_the_default_block_is_5_wherever_5_divides_d_and_a_divisor_elsewhere():
    from more.maps.block import default_block

    assert [default_block(d) for d in (1, 2, 3, 4, 6, 7, 8, 9, 12, 14)] == \
        [1, 2, 3, 4, 3, 1, 4, 3, 4, 2]  # the largest divisor of d not above 5
    assert all(default_block(d) == 5 for d in range(5, 500, 5))


@pytest.mark.parametrize("name", ["more-ls-block", "more-ls-auto",
                                  "more-rls-auto"])
def test_the_default_block_gives_the_numbers_of_block_size_5_at_d_25(name):
    """Bit for bit: the boards of d = 25 (and every d that 5 divides) keep their numbers."""
    import numpy as np

    from more import make_optimizer

    def trajectory(**options):
        opt = make_optimizer(name, dim=25, seed=3, **options)
        out = []
        for _ in range(3):
            X = opt.ask()
            out.append(X)
            opt.tell(X, -np.sum((X - 0.5) ** 2, axis=1))
        return np.concatenate(out)

    assert np.array_equal(trajectory(), trajectory(block_size=5))


# -- killed renders leave no partial file for good ---------------------------------------
def test_a_render_removes_the_partial_files_of_killed_renders_only(tmp_path):
    from renders.output import STALE_SECONDS, prepare_out_dir, writing

    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead = int(gone.stdout)  # a pid that has exited (reused only after a full wrap-around)
    with writing(tmp_path / "viapoint_cmaes.mp4") as mine:  # the name a render makes
        mine.write_bytes(b"video")
    (tmp_path / "viapoint_cmaes.mp4").unlink()
    stale = tmp_path / f".viapoint_cmaes.{dead}-0123abcd.partial.mp4"
    fresh = tmp_path / f".viapoint_more-rls.{dead}-4567abcd.partial.mp4"  # just written
    alive = tmp_path / f".hole_cmaes.{os.getppid()}-89abcdef.partial.png"  # writer running
    legacy = tmp_path / ".hole_bobyqa.0123abcd.partial.mp4"  # before issue 30: no pid
    other = tmp_path / ".notes.partial.txt"  # not a render's temporary name
    for path in (stale, fresh, alive, legacy, other):
        path.write_bytes(b"x")
    old = time.time() - max(STALE_SECONDS, 3600) - 10
    for path in (stale, alive, legacy, other):
        os.utime(path, (old, old))
    assert mine.name.startswith(f".viapoint_cmaes.{os.getpid()}-")  # the pid is in the name
    prepare_out_dir(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        p.name for p in (fresh, alive, other))


# -- a refused sweep leaves nothing behind; messages name the flag at fault --------------
def _main(capsys, *args: str) -> tuple[int, list[str]]:
    import suite.cli

    code = suite.cli.main(list(args))
    return code, error_lines(capsys.readouterr().err)


@pytest.mark.parametrize("args, flag", [
    (["--tasks", "viapont", "--optimizers", "cmaes"], "--tasks"),
    (["--tasks", "viapont"], "--tasks"),  # the preset's optimisers: was 'optimizers[0]'
    (["--tasks", "viapoint-7x5"], "--tasks"),
    (["--tasks", "viapoint-20x11", "--optimizers", "cmaes"], "--tasks"),
    (["--tasks", "hole-0x5"], "--tasks"),
    (["--tasks", "sphere-2", "--optimizers", "cmaez"], "--optimizers"),
])
def test_a_refused_sweep_leaves_no_folder_and_names_its_flag(tmp_path, capsys, args, flag):
    out = tmp_path / "typo" / "inner"
    code, err = _main(capsys, "run", *args, "--budget", "50", "--no-render", "--out", str(out))
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"reach: error: {flag}: unknown "), err
    assert not (tmp_path / "typo").exists()  # no folder, no parents, no .lock


def test_a_task_unknown_in_a_config_file_names_the_file_and_key(tmp_path, capsys):
    config = tmp_path / "typo.toml"
    config.write_text('budget = 50\n[[sweep]]\ntasks = ["viapont"]\n')
    code, err = _main(capsys, "run", "--config", str(config), "--no-render", "--out",
                      str(tmp_path / "out"))
    assert code == 2 and len(err) == 1
    assert err[0].startswith(f"reach: error: {config}: key 'sweep[0].tasks': unknown "), err
    assert not (tmp_path / "out").exists()


def test_a_refused_zero_byte_results_folder_gains_no_lock(tmp_path, capsys):
    (tmp_path / "zero").mkdir()
    (tmp_path / "zero" / "results.sqlite").write_bytes(b"")
    code, err = _main(capsys, "run", "--tasks", "sphere-2", "--budget", "50", "--no-render",
                      "--out", str(tmp_path / "zero"))
    assert code == 2 and "results.sqlite" in err[0]
    assert sorted(p.name for p in (tmp_path / "zero").iterdir()) == ["results.sqlite"]


@pytest.fixture(scope="module")
def two_instances(tmp_path_factory):
    """A finished custom sweep: sphere-2 and rosenbrock-3, cmaes, instances 1-2."""
    import suite.cli

    out = tmp_path_factory.mktemp("two") / "out"
    assert suite.cli.main(["run", "--tasks", "sphere-2", "rosenbrock-3", "--optimizers",
                           "cmaes", "--seeds", "0", "--instances", "1-2", "--budget", "60",
                           "--workers", "1", "--no-render", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("fmt", ["md", "csv"])
def test_leaderboard_of_an_instance_the_folder_lacks_names_those_it_holds(two_instances,
                                                                          capsys, fmt):
    code, err = _main(capsys, "leaderboard", str(two_instances), "--instance", "99",
                      "--format", fmt)
    assert code == 2 and len(err) == 1, err
    assert err[0] == (f"reach: error: --instance 99: {two_instances} has no runs of instance "
                      "99 (it holds instances 1-2)")
    code, _ = _main(capsys, "leaderboard", str(two_instances), "--instance", "2")
    assert code == 0


def test_the_board_of_an_overridden_sweep_says_what_ran(two_instances):
    heading = (two_instances / "leaderboard.md").read_text().split("\n")
    line = next(x for x in heading if "configuration:" in x)
    assert ("tasks sphere-2, rosenbrock-3; optimisers cmaes; seeds 0; instances 1-2; budget "
            "60 episodes") in line, line
    assert "MORE variants" not in line  # the quick preset's description


@pytest.mark.parametrize("fmt, name", [("csv", "it.csv"), ("ioh", "ioh")])
def test_export_under_a_file_names_out_not_its_temporary_file(two_instances, tmp_path,
                                                              capsys, fmt, name):
    (tmp_path / "file").write_text("x")
    target = tmp_path / "file" / "sub" / name
    code, err = _main(capsys, "export", str(two_instances), "--format", fmt, "--out",
                      str(target))
    assert code == 2 and len(err) == 1, err
    assert err[0] == (f"reach: error: --out {target}: {tmp_path / 'file'} is a file, not a "
                      "folder")


def test_one_seed_range_for_the_api_and_the_cli():
    import more
    import suite
    from suite.errors import MAX_SEED, ReachError
    from suite.runner.config import parse_seeds

    with pytest.raises(ReachError, match=r"^seed: expected an integer in \[0, 4294967295\]"):
        suite.load("viapoint", seed=-1)  # was numpy's message, naming no argument
    for bad in (-1, 2**32, 2**40):
        with pytest.raises(ValueError, match=r"^seed: expected None or an integer in "
                                             r"\[0, 4294967295\]"):
            more.make_optimizer("cmaes", dim=2, seed=bad)
        with pytest.raises(ReachError, match="seeds"):
            parse_seeds(str(bad), "--seeds")
    assert MAX_SEED == 2**32 - 1 == more._validate.MAX_SEED
    assert parse_seeds(str(MAX_SEED), "--seeds") == [MAX_SEED]
    more.make_optimizer("cmaes", dim=2, seed=MAX_SEED).ask()
    suite.objective("sphere-2-noisy", seed=MAX_SEED)


def test_the_ray_address_check_quotes_a_short_first_line_of_another_server(tmp_path):
    import socket
    import threading

    from suite.errors import ReachError
    from suite.runner.engines import check_address

    page = b"<!DOCTYPE html>\n<html><head>\n<title>" + b"x" * 300 + b"</title></head>\n"
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)

    def answer():
        conn, _ = server.accept()
        conn.recv(100)
        conn.sendall(page)
        conn.close()

    threading.Thread(target=answer, daemon=True).start()
    with pytest.raises(ReachError) as refused:
        check_address(f"127.0.0.1:{server.getsockname()[1]}", timeout=10)
    server.close()
    text = str(refused.value)
    assert "it answered '<!DOCTYPE html>', not HTTP/2 (gRPC)" in text, text
    assert "\\n" not in text and "<html>" not in text


GRPC_LOOKALIKE = textwrap.dedent("""
    import socket, sys, threading, time
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held = []

    def serve():  # answers the HTTP/2 preface with an empty SETTINGS frame, then nothing
        while True:
            conn, _ = server.accept()
            try:
                conn.recv(4096)
                conn.sendall(bytes([0, 0, 0, 4, 0, 0, 0, 0, 0]))
            except OSError:
                pass
            held.append(conn)

    threading.Thread(target=serve, daemon=True).start()
    from suite.errors import ReachError
    from suite.runner.engines import RayEngine
    try:
        RayEngine(1, f"127.0.0.1:{server.getsockname()[1]}", init_timeout=5)
    except ReachError as exc:
        print(exc, flush=True)
""")


@pytest.mark.slow
def test_ray_init_has_a_deadline_once_the_address_passed_the_handshake():
    """A server that speaks gRPC's handshake but is no Ray cluster kept ``ray.init``
    waiting (minutes; token authentication off, as clusters before Ray 2.5x ran)."""
    pytest.importorskip("ray")
    done = subprocess.run([sys.executable, "-c", GRPC_LOOKALIKE], capture_output=True,
                          text=True, timeout=300, cwd=REPO,
                          env={**os.environ, "RAY_AUTH_MODE": "disabled"})
    assert done.returncode == 0, done.stderr
    assert "the server there answers gRPC but Ray did not connect within 5 s (ray.init)" \
        in done.stdout, (done.stdout, done.stderr[-2000:])
