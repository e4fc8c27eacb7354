"""Faults and bad input, second pass (issue 23): real processes, real SQLite, real MuJoCo.

Each test here failed before its fix: a plug-in that crashes in ``ask()`` killed the driver
(the budget check ran it there), a Ray address held by another kind of server kept a
sweep waiting, empty flags meant "the default", a zero-byte results file was taken for a
new one, readers could not open a results file in a folder they cannot write, a closed
pipe was an error, the gym step env played on after its episode ended, and truthy
strings, negative seeds and warnings came through unchecked or uncounted.
"""

from __future__ import annotations

import os
import socket
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import suite
import suite.cli
from suite.errors import ReachError
from suite.runner import RunSpec, check_runs, run_sweep
from suite.runner.engines import check_address
from suite.runner.presets import preset
from suite.runner.store import ResultsStore, open_results, results_path

REPO = Path(__file__).resolve().parents[2]

PLUGIN = textwrap.dedent("""
    import ctypes, os, time, warnings
    import numpy as np

    class Opt:
        def __init__(self, dim, how):
            self.dim, self.how = dim, how
            self.mean, self.cov = np.zeros(dim), np.eye(dim)
        def ask(self):
            if self.how == "segv":
                ctypes.string_at(0)
            if self.how == "exit":
                os._exit(7)
            if self.how == "hang":
                time.sleep(3600)
            if self.how == "oom":
                raise MemoryError
            if self.how == "slow":
                time.sleep(2)
            if self.how == "warn":
                for _ in range(1000):
                    warnings.warn("overflow in the plug-in's model", RuntimeWarning)
            return np.zeros((4, self.dim))
        def tell(self, X, returns):
            pass
        def stop(self):
            return None

    def segv(dim, mean, sigma, seed): return Opt(dim, "segv")
    def exit7(dim, mean, sigma, seed): return Opt(dim, "exit")
    def hang(dim, mean, sigma, seed): return Opt(dim, "hang")
    def warn(dim, mean, sigma, seed): return Opt(dim, "warn")
    def slow(dim, mean, sigma, seed): return Opt(dim, "slow")
    def oom(dim, mean, sigma, seed): return Opt(dim, "oom")
""")


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """``plug23:segv`` and friends, importable here and in spawned workers."""
    (tmp_path / "plug23.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def reach(*args: str, path: Path | None = None, timeout: float = 180,
          **kwargs) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(REPO)] + ([str(path)] if path else []))}
    return subprocess.run([sys.executable, "-m", "suite.cli", *args], capture_output=True,
                          text=True, timeout=timeout, env=env, **kwargs)


def error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip() and "GLFW" not in line]


# -- nothing of an optimiser runs in the driver ------------------------------------------
@pytest.mark.parametrize("factory, death", [
    ("segv", "killed by SIGSEGV"),
    pytest.param("exit7", "exited with code 7", marks=pytest.mark.slow),
])
def test_a_plugin_that_kills_its_process_in_ask_is_one_line_and_exit_2(plugin, factory, death):
    done = reach("run", "--tasks", "sphere-2", "--optimizers", f"plug23:{factory}", "--budget",
                 "50", "--no-render", "--out", str(plugin / "out"), path=plugin)
    err = error_lines(done.stderr)
    assert done.returncode == 2, done.stderr  # was -11 / 7: the driver itself died
    assert len(err) == 1 and err[0].startswith(
        f"reach: error: --optimizers: optimiser 'plug23:{factory}' on sphere-2: "), err
    assert death in err[0] and "no run was started" in err[0]
    assert not results_path(plugin / "out").exists()  # refused before the store was made


def test_the_budget_check_has_a_deadline_and_kills_its_worker(plugin):
    before = _children(os.getpid())
    t0 = time.monotonic()
    with pytest.raises(ReachError, match=r"'plug23:hang'.* no answer within 3 s; its worker "
                                         "was killed"):
        check_runs([RunSpec("sphere-2", "plug23:hang", 0, 50)], probe_timeout=3)
    assert time.monotonic() - t0 < 60
    deadline = time.monotonic() + 10
    while _children(os.getpid()) - before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _children(os.getpid()) - before  # the hung worker is gone


def _children(pid: int) -> set[int]:
    out = set()
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z" and not _is_tracker(name):
                out.add(int(name))
    return out


def _is_tracker(pid: str) -> bool:
    """multiprocessing's resource tracker: one per driver, for its lifetime (not a worker)."""
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return b"resource_tracker" in f.read()
    except OSError:
        return False


def test_the_budget_check_runs_in_a_worker_not_the_driver(plugin, monkeypatch):
    """A factory that records its process id: the check must not build it here."""
    (plugin / "whereami.py").write_text(textwrap.dedent("""
        import os
        import numpy as np
        class Opt:
            def __init__(self, dim):
                self.dim, self.mean, self.cov = dim, np.zeros(dim), np.eye(dim)
                with open(os.environ["WHEREAMI"], "a") as f:
                    f.write(f"{os.getpid()}\\n")
            def ask(self): return np.zeros((4, self.dim))
            def tell(self, X, r): pass
            def stop(self): return None
        def make(dim, mean, sigma, seed): return Opt(dim)
    """))
    log = plugin / "pids"
    monkeypatch.setenv("WHEREAMI", str(log))
    check_runs([RunSpec("sphere-2", "whereami:make", 0, 50)])
    pids = {int(p) for p in log.read_text().split()}
    assert pids and os.getpid() not in pids


def test_an_optimiser_out_of_memory_in_the_budget_check_is_named(plugin):
    with pytest.raises(ReachError, match=r"^optimiser 'plug23:oom' on sphere-2: MemoryError \(out "
                                         r"of memory\), while it was built and asked"):
        check_runs([RunSpec("sphere-2", "plug23:oom", 0, 50)])


@pytest.mark.slow
def test_cmaes_on_sphere_10000_under_a_4gb_limit_is_one_line(tmp_path):
    import resource

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (4 * 2**30, 4 * 2**30))

    done = reach("run", "--tasks", "sphere-10000", "--optimizers", "cmaes", "--budget", "100000",
                 "--seeds", "0", "--no-render", "--out", str(tmp_path / "o"), timeout=600,
                 preexec_fn=limit)
    err = error_lines(done.stderr)
    assert done.returncode == 2 and len(err) == 1, done.stderr  # was a MemoryError traceback
    assert "optimiser 'cmaes' on sphere-10000: MemoryError (out of memory)" in err[0]


def test_spec_seed_and_budget_are_checked_by_check_runs():
    with pytest.raises(ReachError, match=r"^seed: expected an integer in 0\.\.4294967295"):
        check_runs([RunSpec("sphere-2", "cmaes", -1, 50)])
    with pytest.raises(ReachError, match=r"^budget of run sphere-2/cmaes/seed 0: expected a "
                                         "positive integer"):
        check_runs([RunSpec("sphere-2", "cmaes", 0, 0)])


# -- warnings go to a log, counted --------------------------------------------------------
@pytest.mark.parametrize("mode", ["log", pytest.param("show", marks=pytest.mark.slow)])
def test_warnings_of_a_run_are_counted_into_the_folder_log(plugin, mode):
    out = plugin / f"out-{mode}"
    done = reach("run", "--tasks", "sphere-2", "--optimizers", "plug23:warn", "--budget", "8",
                 "--seeds", "0", "--instances", "1", "--no-render", "--out", str(out),
                 "--warnings", mode, path=plugin)
    assert done.returncode == 0, done.stderr
    log = out / "warnings.log"
    text = log.read_text()
    # one iteration (its zeros are sphere's optimum: the final target), 1000 warnings
    assert "sphere-2/i1/plug23:warn/seed 0: 1000 warnings, 1 distinct" in text
    assert "[1000x]" in text and "RuntimeWarning: overflow in the plug-in's model" in text
    runs = [line for line in done.stderr.splitlines() if "plug23:warn" in line
            and "episodes" in line]
    assert len(runs) == 1 and f"1000 warnings in {log}" in runs[0]
    shown = [line for line in done.stderr.splitlines() if "[1000x]" in line]
    assert len(shown) == (1 if mode == "show" else 0), done.stderr


def test_a_run_without_news_is_named_while_the_sweep_waits(plugin, monkeypatch):
    import io

    import suite.runner.sweep as sweep

    monkeypatch.setattr(sweep, "STALL_SECONDS", 0.5)
    stream = io.StringIO()
    report = run_sweep([RunSpec("rosenbrock-2", "plug23:slow", 0, 8)], plugin / "o", workers=1,
                       progress=stream)
    assert report.finished == 1
    assert "rosenbrock-2/i1/plug23:slow/seed 0: no iteration ended in the last 0.5 s (0 stored); " \
        "still waiting for it" in stream.getvalue()


# -- Ray addresses: every wait has a deadline ---------------------------------------------
class _Server:
    """A loopback TCP server: ``http`` answers as an HTTP/1 server, ``silent`` never does."""

    def __init__(self, mode: str) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.port = self.sock.getsockname()[1]
        self.held: list[socket.socket] = []
        self.mode = mode
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            if self.mode == "http":
                conn.recv(4096)
                conn.sendall(b"HTTP/1.0 400 Bad request\r\n\r\n")
                conn.close()
            else:
                self.held.append(conn)

    def close(self) -> None:
        self.sock.close()
        for conn in self.held:
            conn.close()


@pytest.mark.parametrize("mode, reason", [("http", "answered 'HTTP/1.0 400 Bad request', not "
                                                   "HTTP/2"),
                                          ("silent", "accepted the connection but sent nothing")])
def test_an_address_that_is_not_a_ray_cluster_is_refused_within_the_deadline(mode, reason):
    server = _Server(mode)
    try:
        t0 = time.monotonic()
        with pytest.raises(ReachError, match=f"no Ray cluster answers at 127.0.0.1:{server.port}"
                                             f" \\(it {reason}"):
            check_address(f"127.0.0.1:{server.port}", timeout=2)
        assert time.monotonic() - t0 < 10
    finally:
        server.close()


@pytest.mark.slow
def test_a_ray_gcs_on_loopback_passes_the_address_check():
    ray = pytest.importorskip("ray")
    if ray.is_initialized():
        pytest.skip("Ray is already initialised in this process")
    ray.init(num_cpus=1, include_dashboard=False)
    try:
        port = ray.get_runtime_context().gcs_address.rpartition(":")[2]
        # the GCS listens on every interface of this machine: reach it on loopback
        check_address(f"127.0.0.1:{port}", timeout=10)  # gRPC: answers the HTTP/2 preface
    finally:
        ray.shutdown()


@pytest.mark.slow
def test_reach_run_with_an_http_server_as_ray_address_exits_2_quickly(tmp_path):
    pytest.importorskip("ray")
    server = _Server("http")
    try:
        t0 = time.monotonic()
        done = reach("run", "--tasks", "sphere-2", "--optimizers", "cmaes", "--budget", "50",
                     "--engine", "ray", "--address", f"127.0.0.1:{server.port}", "--no-render",
                     "--out", str(tmp_path / "o"), timeout=120)
        assert time.monotonic() - t0 < 100  # was: still waiting in ray.init after 100 s
    finally:
        server.close()
    err = error_lines(done.stderr)
    assert done.returncode == 2 and len(err) == 1, done.stderr
    assert "not HTTP/2 (gRPC)" in err[0]


# -- the CLI ------------------------------------------------------------------------------
@pytest.mark.parametrize("argv, message", [
    (["run", "--out", ""], "--out: expected a folder, got an empty string"),
    (["run", "--config", ""], "--config: expected a TOML file, got an empty string"),
    (["run", "--engine", "ray", "--address", ""], "--address: expected HOST:PORT"),
    (["run", "--tasks", "sphere-2", "--optimizers", "", "--budget", "5"],
     "--optimizers: expected names, got ''"),
    (["run", "viapoint"], "to run the task 'viapoint', give --tasks viapoint"),
    (["run", "sphere-3"], "give --tasks sphere-3"),
    (["export", "nowhere", "--out", ""], "--out: expected a path, got an empty string"),
    (["leaderboard", ""], "out_dir: expected a results folder, got ''"),
])
def test_empty_flags_and_a_task_as_preset_are_one_line(argv, message, capsys, tmp_path,
                                                       monkeypatch):
    monkeypatch.chdir(tmp_path)  # an accepted "" would write here
    assert suite.cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "results").exists() and not list(tmp_path.iterdir())


def test_preset_hint_only_for_objective_names():
    with pytest.raises(ReachError, match="give --tasks hole"):
        preset("hole")
    with pytest.raises(ReachError) as info:
        preset("quik")
    assert "--tasks" not in str(info.value) and "did you mean 'quick'" in str(info.value)


def test_a_closed_stdout_is_quiet_with_exit_141():
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first write: EPIPE, every time
    try:
        done = subprocess.run([sys.executable, "-m", "suite.cli", "tasks", "--all"],
                              stdout=write, stderr=subprocess.PIPE, text=True, timeout=60,
                              env={**os.environ, "PYTHONPATH": str(REPO)})
    finally:
        os.close(write)
    assert done.returncode == 141, done.stderr  # was 2 with "[Errno 32] Broken pipe"
    assert not error_lines(done.stderr), done.stderr


def test_a_sweep_goes_on_when_its_progress_stream_closes(tmp_path):
    read, write = os.pipe()
    os.close(read)
    stream = os.fdopen(write, "w")
    try:
        report = run_sweep([RunSpec("sphere-2", "cmaes", s, 40) for s in range(2)],
                           tmp_path / "o", workers=1, progress=stream)
    finally:
        try:
            stream.close()
        except OSError:
            pass
    assert report.finished == 2
    with open_results(tmp_path / "o") as store:
        assert len(store.runs(status="finished")) == 2


def test_config_errors_name_the_file_and_the_key(tmp_path, capsys):
    config = tmp_path / "eps.toml"
    config.write_text('budget = 50\ntasks = ["sphere-2"]\noptimizers = ["cmaes", '
                      '{ name = "more-rls", options = { epsilon = nan } }]\n')
    assert suite.cli.main(["run", "--config", str(config), "--no-render", "--out",
                           str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"reach: error: {config}: key 'optimizers[1]': epsilon: expected a positive "
                   "finite number, got nan"]
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'description = "caf\xe9"\nbudget = 50\ntasks = ["sphere-2"]\n')
    assert suite.cli.main(["run", "--config", str(latin), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"reach: error: {latin}: not UTF-8 text (byte 0xe9 on line 1); TOML files "
                   "are UTF-8"]


# -- the results store --------------------------------------------------------------------
def test_a_zero_byte_results_file_is_refused_by_the_writer_too(tmp_path, capsys):
    out = tmp_path / "zero"
    out.mkdir()
    results_path(out).write_bytes(b"")
    assert suite.cli.main(["run", "--tasks", "sphere-2", "--optimizers", "cmaes", "--budget",
                           "50", "--no-render", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{results_path(out)}: an empty file (0 bytes)" in err[0], err
    assert results_path(out).stat().st_size == 0  # left as it was
    with pytest.raises(ReachError, match="an empty file"):
        open_results(out, create=True)


def test_a_new_results_file_appears_complete(tmp_path):
    with open_results(tmp_path / "new", create=True) as store:
        assert store.manifest() == {}
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == ["results.sqlite"]
    db = sqlite3.connect(results_path(tmp_path / "new"))
    assert db.execute("PRAGMA user_version").fetchone()[0] > 0
    db.close()


def _finished_folder(path: Path) -> Path:
    run_sweep([RunSpec("sphere-2", "cmaes", 0, 40)], path, workers=1, progress=False)
    return path


def _unwritable(folder: Path, argv: list[str], how: str) -> list[str]:
    """``argv`` as a reader who cannot write ``folder``: on a read-only bind mount (a private
    mount namespace), or without write permission (root without CAP_DAC_OVERRIDE)."""
    if how == "mount":
        if os.getuid() != 0 or subprocess.run(["unshare", "-m", "true"],
                                               capture_output=True).returncode != 0:
            pytest.skip("needs root and mount namespaces for a private read-only mount")
        return ["unshare", "-m", "sh", "-c", 'd=$1; shift; mount --bind "$d" "$d" && '
                'mount -o remount,ro,bind "$d" && exec "$@"', "sh", str(folder), *argv]
    for p in [folder, *folder.iterdir()]:
        os.chmod(p, 0o555 if p.is_dir() else 0o444)
    if os.getuid() != 0:
        return argv
    return ["setpriv", "--bounding-set", "-dac_override,-dac_read_search,-fowner", *argv]


@pytest.mark.slow
@pytest.mark.parametrize("how", ["mount", "permission"])
def test_readers_open_a_results_file_they_cannot_write(tmp_path, how):
    folder = _finished_folder(tmp_path / "ro")
    assert not list(folder.glob("results.sqlite-*"))  # the writer left no -wal, no -shm
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    code = ("from suite.runner.store import open_results\n"
            f"print(len(open_results({str(folder)!r}).runs(status='finished')))")
    try:
        done = subprocess.run(_unwritable(folder, [sys.executable, "-c", code], how),
                              capture_output=True, text=True, timeout=120, env=env)
        # was: "unable to open database file" / "attempt to write a readonly database"
        assert done.returncode == 0, done.stderr
        assert done.stdout.strip() == "1"
        board = subprocess.run(_unwritable(folder, [sys.executable, "-m", "suite.cli",
                                                    "leaderboard", str(folder)], how),
                               capture_output=True, text=True, timeout=120, env=env)
        assert board.returncode == 0, board.stderr
        assert "sphere-2" in board.stdout and "cmaes" in board.stdout
        assert sorted(p.name for p in folder.iterdir()) == [".lock", "results.sqlite"]
    finally:
        for p in [folder, *folder.iterdir()]:
            os.chmod(p, 0o755)


@pytest.mark.slow
def test_a_write_ahead_log_in_a_folder_they_cannot_write_is_named(tmp_path):
    folder = _finished_folder(tmp_path / "wal")
    (folder / "results.sqlite-wal").write_bytes(b"\0" * 64)  # as a sweep killed mid-write
    code = ("import sys\nfrom suite.runner.store import open_results\n"
            f"try:\n    open_results({str(folder)!r})\nexcept ValueError as e:\n"
            "    print(e)\n    sys.exit(2)\n")
    try:
        done = subprocess.run(_unwritable(folder, [sys.executable, "-c", code], "permission"),
                              capture_output=True, text=True, timeout=120,
                              env={**os.environ, "PYTHONPATH": str(REPO)})
    finally:
        for p in [folder, *folder.iterdir()]:
            os.chmod(p, 0o755)
    assert done.returncode == 2, done.stderr
    assert "a write-ahead log (results.sqlite-wal) is beside it" in done.stdout


def test_run_sweep_and_open_results_refuse_an_empty_folder_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ReachError, match="out_dir: expected a folder, got ''"):
        run_sweep([RunSpec("sphere-2", "cmaes", 0, 40)], "")
    with pytest.raises(ReachError, match="out_dir: expected a results folder, got ''"):
        open_results("", create=True)
    assert not list(tmp_path.iterdir())


def test_a_folder_name_with_uri_characters_is_read(tmp_path):
    folder = _finished_folder(tmp_path / "odd?name#1")
    with ResultsStore(results_path(folder), readonly=True) as store:
        assert len(store.runs()) == 1


# -- objectives ---------------------------------------------------------------------------
@pytest.mark.parametrize("value", ["no", "false", "", 1, 0, None])
def test_learn_goal_must_be_a_bool(value):
    with pytest.raises(ReachError, match="^learn_goal: expected True or False, got"):
        suite.objective("viapoint", learn_goal=value, nthread=1)


def test_learn_goal_bools_still_work():
    assert suite.objective("viapoint", learn_goal=np.bool_(True), nthread=1).dim == 30
    assert suite.objective("viapoint", learn_goal=False, nthread=1).dim == 25


@pytest.mark.parametrize("name", ["viapoint", "viapoint-noisy", "sphere-3", "sphere-3-noisy"])
@pytest.mark.parametrize("seed", [-1, "a", 1.5, True, 2**40])
def test_objective_seeds_are_checked_by_name(name, seed):
    with pytest.raises(ReachError, match=r"^seed: expected an integer in \[0, 4294967295\] or "
                                         "None, got"):
        suite.objective(name, seed=seed)


def test_nthread_is_checked_not_truncated():
    for bad in (2.5, True, 0, "x"):
        with pytest.raises(ReachError, match=r"^nthread: expected an integer in \[1, 4096\]"):
            suite.objective("viapoint", nthread=bad)


# -- the gymnasium envs -------------------------------------------------------------------
gym = pytest.importorskip("gymnasium")


def _step_env():
    import suite.envs  # noqa: F401 - registers the ids

    return gym.make("reach/ViaPoint-v0")


def test_step_env_refuses_a_step_after_truncation_until_reset():
    from suite.envs.step import EpisodeEnded

    env = _step_env()
    env.reset(seed=0)
    for n in range(1, 201):
        _, _, terminated, truncated, _ = env.step(np.zeros(5))
        assert not terminated and truncated == (n == 200)
    with pytest.raises(EpisodeEnded, match=r"^step: the episode ended \(truncated after step "
                                           r"200\); call reset\(\)"):
        env.step(np.zeros(5))  # was: reward 0, the start observation, truncated=True
    assert isinstance(EpisodeEnded("x"), ValueError | gym.error.ResetNeeded)
    env.reset(seed=0)
    _, _, terminated, truncated, _ = env.step(np.zeros(5))
    assert not terminated and not truncated
    env.close()


def test_step_env_refuses_a_step_after_a_collision():
    from suite.envs.step import EpisodeEnded

    env = _step_env()
    env.reset(seed=0)
    for _ in range(200):
        _, _, terminated, truncated, _ = env.step(np.array([0.0, 3.0, 3.0, 3.0, 3.0]))
        if terminated or truncated:
            break
    assert terminated
    with pytest.raises(EpisodeEnded, match="terminated at step .*: a collision"):
        env.step(np.zeros(5))
    env.close()


@pytest.mark.parametrize("action, message", [
    (np.zeros(5) + 1j, "complex numbers"),
    (np.full(5, np.nan), "finite values"),
    (np.zeros(4), r"expected shape \(5,\)"),
])
def test_step_env_checks_its_action(action, message):
    env = _step_env()
    env.reset(seed=0)
    with pytest.raises(ReachError, match=f"^action: .*{message}"):
        env.step(action)
    env.close()


def test_gym_envs_check_their_seed():
    import suite.envs  # noqa: F401

    for env_id in ("reach/ViaPoint-v0", "reach/ViaPoint-DMP-v0"):
        env = gym.make(env_id)
        with pytest.raises(ReachError, match="^seed: expected an integer"):
            env.reset(seed=-1)
        env.close()
