"""Feed ``reach``, the library API and the gymnasium envs bad inputs and faults; print each outcome.

Usage: ``python scripts/try_bad_inputs.py [--write-doc docs/bad-inputs.md] [WORKDIR]`` from
the repository root (the packages are imported from the working directory); ``--write-doc``
also writes the markdown page of the outcomes (``docs/bad-inputs.md`` is made so). Three
kinds of case:

* ``cli``: ``python -m suite.cli ARGS`` in a subprocess (some through a shell pipe, as a
  reader of a folder on a read-only mount, or under a memory limit);
* ``api``: a snippet of library code (``suite.objective``, ``make_optimizer``, the runner,
  the store) in a subprocess; a ``ValueError`` it raises becomes one line and exit 2;
* ``gym``: the same for the gymnasium environments of :mod:`suite.envs` (gymnasium's own
  ``gymnasium.error.Error`` counts as a refusal too).

Each case has the exit code it should give (2: refused, 0: accepted) and, for refusals, a
word the one-line message must contain (the argument it names). Outcomes, in order:

``hang``      still running at the case's deadline (killed);
``crash``     killed by a signal or an exit code other than 0, 1, 2, 130, 143 (141, as
              a command ended by SIGPIPE, where a closed pipe is the case);
``traceback`` a Python traceback on stderr or stdout;
``silent``    exit 0 where a refusal was due (silently wrong), or a wrong answer;
``unclear``   refused, but not in one line, with another exit code, or without the word;
``ok``        as it should be.

Prints a markdown table and the counts per outcome; exit code 1 when any case is not ok.
"""

from __future__ import annotations

import os
import resource
import shlex
import socket
import sqlite3
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

REACH = [sys.executable, "-m", "suite.cli"]


def make_fixtures(work: Path) -> dict[str, Path]:
    """Files the cases need: configs, a foreign database, a damaged one, a read-only dir."""
    f = {}
    configs = {
        "unknown_key": 'budgte = 5\ntasks = ["sphere-2"]\n',
        "budget_str": 'budget = "many"\ntasks = ["sphere-2"]\n',
        "budget_neg": 'budget = -3\ntasks = ["sphere-2"]\n',
        "budget_huge": 'budget = 100000000000\ntasks = ["sphere-2"]\n',
        "seeds_float": 'seeds = 1.5\nbudget = 50\ntasks = ["sphere-2"]\n',
        "seeds_huge": 'seeds = "0-9999999999"\nbudget = 50\ntasks = ["sphere-2"]\n',
        "tasks_int": 'budget = 50\ntasks = [1, 2]\n',
        "tasks_empty": 'budget = 50\ntasks = []\n',
        "no_tasks": 'budget = 50\n',
        "bad_toml": 'tasks = [\n',
        "opt_unknown": 'budget = 50\ntasks = ["sphere-2"]\noptimizers = ["cmaez"]\n',
        "opt_table_key": ('budget = 50\ntasks = ["sphere-2"]\n'
                          'optimizers = [{name = "cmaes", opts = {}}]\n'),
        "opt_sigma": ('budget = 50\ntasks = ["sphere-2"]\n'
                      'optimizers = [{name = "cmaes", options = {sigma = 2.0}}]\n'),
        "opt_seed": ('budget = 50\ntasks = ["sphere-2"]\n'
                     'optimizers = [{name = "more-rls", options = {seed = 3}}]\n'),
        "opt_normalize_int": ('budget = 50\ntasks = ["sphere-2"]\n'
                              'optimizers = [{name = "more-rls", options = {normalize = 3}}]\n'),
        "opt_unknown_option": ('budget = 50\ntasks = ["sphere-2"]\n'
                               'optimizers = [{name = "more-rls", options = {epsilom = 0.3}}]\n'),
        "opt_neg_epsilon": ('budget = 50\ntasks = ["sphere-2"]\n'
                            'optimizers = [{name = "more-rls", options = {epsilon = -1.0}}]\n'),
        "objective_bad": 'budget = 50\ntasks = ["viapoint"]\nobjective = { learn_goal = 1 }\n',
        "objective_key": 'budget = 50\ntasks = ["viapoint"]\nobjective = { lern_goal = true }\n',
        "objective_testfn": ('budget = 50\ntasks = ["sphere-2"]\n'
                             'objective = { learn_goal = true }\n'),
        "budget_small": 'budget = 3\ntasks = ["sphere-4"]\noptimizers = ["cmaes"]\n',
        "task_unknown": 'budget = 50\ntasks = ["viapont"]\n',
        "testfn_dim0": 'budget = 50\ntasks = ["sphere-0"]\n',
        "testfn_huge": 'budget = 50\ntasks = ["sphere-100000000"]\n',
    }
    for name, text in configs.items():
        path = work / f"{name}.toml"
        path.write_text(text)
        f[name] = path
    foreign = work / "foreign"
    foreign.mkdir()
    db = sqlite3.connect(foreign / "results.sqlite")
    db.execute("CREATE TABLE runs (id INTEGER PRIMARY KEY, task TEXT)")
    db.execute("PRAGMA user_version = 2")
    db.commit()
    db.close()
    f["foreign"] = foreign
    damaged = work / "damaged"
    damaged.mkdir()
    (damaged / "results.sqlite").write_bytes(b"SQLite format 3\x00" + b"\xff" * 4000)
    f["damaged"] = damaged
    notdb = work / "notdb"
    notdb.mkdir()
    (notdb / "results.sqlite").write_text("hello")
    f["notdb"] = notdb
    f["file"] = work / "a_file"
    f["file"].write_text("x")
    theta = work / "theta_bad.npy"
    import numpy as np

    np.save(theta, np.zeros(7))
    f["theta7"] = theta
    nan = work / "theta_nan.npy"
    np.save(nan, np.full(25, np.nan))
    f["theta_nan"] = nan
    (work / "theta_text.npy").write_text("not numpy")
    f["theta_text"] = work / "theta_text.npy"
    np.save(work / "theta_complex.npy", np.full(25, 0.1 + 0.5j))
    f["theta_complex"] = work / "theta_complex.npy"
    np.save(work / "theta_zero.npy", np.zeros(25))
    f["theta_zero"] = work / "theta_zero.npy"
    # issue 23: config values that only the optimiser refuses, a config that is not UTF-8
    for name, text in {
        "opt_nan_epsilon": ('budget = 50\ntasks = ["sphere-2"]\n'
                            'optimizers = ["cmaes", {name = "more-rls", options = '
                            '{epsilon = nan}}]\n'),
        "objective_str": 'budget = 50\ntasks = ["viapoint"]\nobjective = { learn_goal = "no" }\n',
    }.items():
        (work / f"{name}.toml").write_text(text)
        f[name] = work / f"{name}.toml"
    (work / "latin1.toml").write_bytes(b'description = "caf\xe9 \xff"\nbudget = 50\n'
                                       b'tasks = ["sphere-2"]\n')
    f["latin1"] = work / "latin1.toml"
    for name in ("zero", "zero_read", "zero30"):  # the writer, the readers, issue 30
        zero = work / name
        zero.mkdir()
        (zero / "results.sqlite").write_bytes(b"")
        f[name] = zero
    # plug-ins that crash, exit, hang or fail in ask() or at import
    (work / "badplug.py").write_text(textwrap.dedent("""
        import ctypes, os, time
        import numpy as np

        class _Opt:
            def __init__(self, dim, mean, sigma, seed, how):
                self.dim, self.how = dim, how
                self.mean, self.cov = np.zeros(dim), np.eye(dim)
            def ask(self):
                if self.how == "segv":
                    ctypes.string_at(0)
                if self.how == "exit":
                    os._exit(7)
                if self.how == "hang":
                    time.sleep(3600)
                if self.how == "raise":
                    raise RuntimeError("plug-in broke in ask")
                return np.zeros((4, self.dim))
            def tell(self, X, r):
                pass
            def stop(self):
                return None

        def segv(dim, mean, sigma, seed): return _Opt(dim, mean, sigma, seed, "segv")
        def exit7(dim, mean, sigma, seed): return _Opt(dim, mean, sigma, seed, "exit")
        def hang(dim, mean, sigma, seed): return _Opt(dim, mean, sigma, seed, "hang")
        def broken(dim, mean, sigma, seed): return _Opt(dim, mean, sigma, seed, "raise")
    """))
    (work / "crash4.py").write_text(textwrap.dedent("""
        import ctypes, os
        import numpy as np

        class _Opt:  # dies on the 4th ask() of a run (the budget check asks once)
            def __init__(self, dim, how):
                self.dim, self.how, self.asks = dim, how, 0
                self.mean, self.cov = np.zeros(dim), np.eye(dim)
            def ask(self):
                self.asks += 1
                if self.asks == 4:
                    if self.how == "segv":
                        ctypes.string_at(0)
                    os._exit(7)
                return np.full((4, self.dim), 3.0)
            def tell(self, X, r):
                pass
            def stop(self):
                return None

        def exit4(dim, mean, sigma, seed): return _Opt(dim, "exit")
        def segv4(dim, mean, sigma, seed): return _Opt(dim, "segv")
    """))
    (work / "segvimport.py").write_text(
        "import ctypes\nctypes.string_at(0)\n"
        "def make(dim, mean, sigma, seed):\n    raise AssertionError\n")
    return f


def cases(f: dict[str, Path], work: Path) -> list[tuple[str, list[str], int]]:
    out = str(work / "out")
    run = ["run", "--out", out, "--no-render"]
    c: list[tuple[str, list[str], int]] = [
        ("no command (prints the help)", [], -2),
        ("unknown command", ["rn"], 2),
        ("tasks --bogus", ["tasks", "--bogus"], 2),
        ("run: unknown preset", ["run", "quik", "--out", out], 2),
        ("run: preset and config", ["run", "quick", "--config", str(f["no_tasks"])], 2),
        ("run: missing config", ["run", "--config", str(work / "nope.toml")], 2),
        ("run: config is a folder", ["run", "--config", str(work)], 2),
    ]
    c += [(f"run: config {name}", [*run, "--config", str(f[name])], 2)
          for name in ("unknown_key", "budget_str", "budget_neg", "budget_huge", "seeds_float",
                       "seeds_huge", "tasks_int", "tasks_empty", "no_tasks", "bad_toml",
                       "opt_unknown", "opt_table_key", "opt_sigma", "opt_seed",
                       "opt_normalize_int", "opt_unknown_option", "opt_neg_epsilon",
                       "objective_bad", "objective_key", "objective_testfn", "budget_small",
                       "task_unknown", "testfn_dim0", "testfn_huge")]
    c += [
        ("run: --tasks unknown", [*run, "--tasks", "viapont", "--budget", "50"], 2),
        ("run: --tasks empty string", [*run, "--tasks", "", "--budget", "50"], 2),
        ("run: --optimizers unknown", [*run, "--tasks", "sphere-2", "--optimizers", "cmaez",
                                       "--budget", "50"], 2),
        ("run: plug-in module missing", [*run, "--tasks", "sphere-2", "--optimizers",
                                         "nomodule:factory", "--budget", "50"], 2),
        ("run: plug-in attr missing", [*run, "--tasks", "sphere-2", "--optimizers",
                                       "math:nothing", "--budget", "50"], 2),
        ("run: plug-in not an optimiser", [*run, "--tasks", "sphere-2", "--optimizers",
                                           "math:sqrt", "--budget", "50"], 2),
        ("run: --budget 0", [*run, "--tasks", "sphere-2", "--budget", "0"], 2),
        ("run: --budget -5", [*run, "--tasks", "sphere-2", "--budget", "-5"], 2),
        ("run: --budget 1.5", [*run, "--tasks", "sphere-2", "--budget", "1.5"], 2),
        ("run: --budget 1e99", [*run, "--tasks", "sphere-2", "--budget", "1e99"], 2),
        ("run: --budget huge int", [*run, "--tasks", "sphere-2", "--budget", "9" * 30], 2),
        ("run: --seeds backwards", [*run, "--tasks", "sphere-2", "--seeds", "5-1",
                                    "--budget", "50"], 2),
        ("run: --seeds negative", [*run, "--tasks", "sphere-2", "--seeds", "-1",
                                   "--budget", "50"], 2),
        ("run: --seeds letters", [*run, "--tasks", "sphere-2", "--seeds", "a-b",
                                  "--budget", "50"], 2),
        ("run: --seeds huge range", [*run, "--tasks", "sphere-2", "--seeds", "0-99999999999",
                                     "--budget", "50"], 2),
        ("run: --seeds 2**40", [*run, "--tasks", "sphere-2", "--seeds", str(2**40),
                                "--budget", "50"], 2),
        ("run: --workers 0", [*run, "--tasks", "sphere-2", "--workers", "0", "--budget", "50"],
         2),
        ("run: --workers -3", [*run, "--tasks", "sphere-2", "--workers", "-3", "--budget",
                               "50"], 2),
        ("run: --workers x", [*run, "--tasks", "sphere-2", "--workers", "x", "--budget", "50"],
         2),
        ("run: --engine spark", [*run, "--tasks", "sphere-2", "--engine", "spark"], 2),
        ("run: --address without ray", [*run, "--tasks", "sphere-2", "--address", "h:1",
                                        "--budget", "50"], 2),
        ("run: --address malformed", [*run, "--tasks", "sphere-2", "--engine", "ray",
                                      "--address", "nohost", "--budget", "50"], 2),
        ("run: --address nothing listens", [*run, "--tasks", "sphere-2", "--engine", "ray",
                                            "--address", "127.0.0.1:1", "--budget", "50"], 2),
        ("run: --out is a file", ["run", "--tasks", "sphere-2", "--budget", "50", "--out",
                                  str(f["file"]), "--no-render"], 2),
        ("run: --out under a file", ["run", "--tasks", "sphere-2", "--budget", "50", "--out",
                                     str(f["file"] / "sub"), "--no-render"], 2),
        ("run: --out /proc", ["run", "--tasks", "sphere-2", "--budget", "50", "--out",
                              "/proc/reach", "--no-render"], 2),
        ("run: foreign schema", ["run", "--tasks", "sphere-2", "--budget", "50", "--out",
                                 str(f["foreign"]), "--no-render"], 2),
        ("run: damaged results file", ["run", "--tasks", "sphere-2", "--budget", "50", "--out",
                                       str(f["damaged"]), "--no-render"], 2),
        ("run: not a database", ["run", "--tasks", "sphere-2", "--budget", "50", "--out",
                                 str(f["notdb"]), "--no-render"], 2),
        ("run: --videos some", [*run, "--tasks", "sphere-2", "--videos", "some"], 2),
        ("leaderboard: missing folder", ["leaderboard", str(work / "nowhere")], 2),
        ("leaderboard: folder without results", ["leaderboard", str(work)], 2),
        ("leaderboard: foreign schema", ["leaderboard", str(f["foreign"])], 2),
        ("leaderboard: damaged", ["leaderboard", str(f["damaged"])], 2),
        ("leaderboard: not a database", ["leaderboard", str(f["notdb"])], 2),
        ("leaderboard: --format xml", ["leaderboard", str(work), "--format", "xml"], 2),
        ("leaderboard: no DIR", ["leaderboard"], 2),
        ("export: missing folder", ["export", str(work / "nowhere")], 2),
        ("export: --format hdf5", ["export", str(work), "--format", "hdf5"], 2),
        ("export: damaged", ["export", str(f["damaged"])], 2),
        ("render: nothing given", ["render"], 2),
        ("render: DIR and --theta", ["render", str(work), "--theta", str(f["theta7"])], 2),
        ("render: --theta without --task", ["render", "--theta", str(f["theta7"])], 2),
        ("render: --theta wrong length", ["render", "--task", "viapoint", "--theta",
                                          str(f["theta7"]), "--out", out], 2),
        ("render: --theta NaN", ["render", "--task", "viapoint", "--theta",
                                 str(f["theta_nan"]), "--out", out], 2),
        ("render: --theta not numpy", ["render", "--task", "viapoint", "--theta",
                                       str(f["theta_text"]), "--out", out], 2),
        ("render: --theta missing file", ["render", "--task", "viapoint", "--theta",
                                          str(work / "none.npy")], 2),
        ("render: unknown task", ["render", "--task", "viapont", "--theta",
                                  str(f["theta7"])], 2),
        ("render: --overlay-size 0x0", ["render", "--task", "viapoint", "--theta",
                                        str(f["theta7"]), "--overlay-size", "0x0"], 2),
        ("render: --video-size abc", ["render", "--task", "viapoint", "--theta",
                                      str(f["theta7"]), "--video-size", "abc"], 2),
        ("render: missing results folder", ["render", str(work / "nowhere")], 2),
        ("bench: unknown kind", ["bench", "speed"], 2),
        ("bench throughput --batch 0", ["bench", "throughput", "--batch", "0"], 2),
        ("bench throughput --batch -1", ["bench", "throughput", "--batch", "-1"], 2),
        ("bench throughput --repeats 0", ["bench", "throughput", "--repeats", "0"], 2),
        ("bench throughput --task nope", ["bench", "throughput", "--task", "nope"], 2),
        ("bench optimizers --budget -100", ["bench", "optimizers", "--budget", "-100"], 2),
        ("bench optimizers --seeds 0", ["bench", "optimizers", "--seeds", "0"], 2),
        ("bench optimizers --dims 1", ["bench", "optimizers", "--dims", "1"], 2),
        ("bench optimizers --dims x", ["bench", "optimizers", "--dims", "x"], 2),
        ("bench optimizers --optimizers cmaez", ["bench", "optimizers", "--optimizers",
                                                 "cmaez"], 2),
        ("bench optimizers --workers 0", ["bench", "optimizers", "--workers", "0"], 2),
        ("bench optimizers --time-iterations 1", ["bench", "optimizers", "--time-iterations",
                                                  "1"], 2),
        ("bench scaling --dims 0", ["bench", "scaling", "--dims", "0"], 2),
        ("bench rendering --frames 0", ["bench", "rendering", "--frames", "0"], 2),
        ("bench rendering --size 99999x99999", ["bench", "rendering", "--size",
                                                "99999x99999"], 2),
        ("tasks --all (valid)", ["tasks", "--all"], 0),
    ]
    return c



@dataclass
class Case:
    """One input: what to run, the exit code it should give and the word its message needs."""

    label: str
    kind: str  # cli, api, gym
    argv: list[str] = field(default_factory=list)  # cli: reach's arguments
    code: str = ""  # api/gym: Python code
    want: int = 2
    expect: str | None = None  # a word the first line of stderr must contain
    shell: str | None = None  # cli through a shell pipeline (REACH is prefixed)
    readonly: str | None = None  # "mount" / "permission": {RO} is a copy of a results
    # folder that the case cannot write (a read-only bind mount, or chmod 555 and root
    # without CAP_DAC_OVERRIDE)
    memory: int | None = None  # RLIMIT_AS in bytes
    timeout: float = 300.0
    check: str | None = None  # api: a line stdout must contain when want == 0
    absent: str | None = None  # a path that must not exist afterwards (a refused sweep's)
    full: str | None = None  # a folder to copy into {FULL}/r of a full 4 MB tmpfs at {FULL}


def result_folder(work: Path) -> Path:
    """A small finished sweep (sphere-2, cmaes, 50 episodes) for the read commands."""
    good = work / "good"
    if not (good / "results.sqlite").is_file():
        subprocess.run([*REACH, "run", "--tasks", "sphere-2", "--optimizers", "cmaes",
                        "--seeds", "0", "--budget", "50", "--no-render", "--out", str(good)],
                       capture_output=True, text=True, timeout=300, check=True)
    return good


class Listener:
    """A loopback TCP server for the Ray address cases: ``http`` (HTTP/1 answers) or ``silent``."""

    def __init__(self, mode: str) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = self.sock.getsockname()[1]
        self.mode = mode
        self._held: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            if self.mode == "http":
                try:
                    conn.settimeout(2)
                    conn.recv(4096)
                    conn.sendall(b"HTTP/1.0 400 Bad request\r\nContent-Length: 0\r\n\r\n")
                except OSError:
                    pass
                conn.close()
            else:
                self._held.append(conn)  # accepted, never answered


def issue23_cases(f: dict[str, Path], work: Path, http: Listener, silent: Listener) -> list[Case]:
    """Issue 23 and what was found beside it: CLI, library API, gymnasium envs."""
    out = "{OUT}"  # a fresh folder per case (outcome()): no case resumes another's sweep
    run = ["run", "--out", out, "--no-render"]
    sphere = [*run, "--tasks", "sphere-2", "--budget", "50"]
    good = str(result_folder(work))
    c = [
        Case("run: a task given as PRESET", "cli", ["run", "viapoint", "--out", out],
             expect="--tasks viapoint"),
        Case("run: a test function given as PRESET", "cli", ["run", "sphere-3", "--out", out],
             expect="--tasks sphere-3"),
        Case("run: --out empty", "cli", ["run", "--tasks", "sphere-2", "--budget", "50",
                                         "--no-render", "--out", ""], expect="--out"),
        Case("run: --config empty", "cli", [*run, "--config", ""], expect="--config"),
        Case("run: --optimizers empty", "cli", [*sphere, "--optimizers", ""],
             expect="--optimizers"),
        Case("run: --address empty with ray", "cli", [*sphere, "--engine", "ray", "--address", ""],
             expect="--address"),
        Case("run: config epsilon = nan names file and key", "cli",
             [*run, "--config", str(f["opt_nan_epsilon"])], expect="optimizers[1]"),
        Case("run: config epsilon = -1 names the file", "cli",
             [*run, "--config", str(f["opt_neg_epsilon"])], expect="opt_neg_epsilon.toml"),
        Case("run: config learn_goal = 'no'", "cli", [*run, "--config", str(f["objective_str"])],
             expect="learn_goal"),
        Case("run: config not UTF-8", "cli", [*run, "--config", str(f["latin1"])],
             expect="UTF-8"),
        Case("run: zero-byte results.sqlite", "cli",
             ["run", "--tasks", "sphere-2", "--budget", "50", "--no-render",
              "--out", str(f["zero"])], expect="results.sqlite"),
        Case("leaderboard: zero-byte results.sqlite", "cli", ["leaderboard", str(f["zero_read"])],
             expect="results.sqlite"),
        Case("run: plug-in segfaults in ask()", "cli", [*sphere, "--optimizers", "badplug:segv"],
             expect="badplug:segv"),
        Case("run: plug-in calls os._exit(7) in ask()", "cli",
             [*sphere, "--optimizers", "badplug:exit7"], expect="badplug:exit7"),
        Case("run: plug-in raises in ask()", "cli", [*sphere, "--optimizers", "badplug:broken"],
             expect="plug-in broke in ask"),
        Case("run: plug-in segfaults at import", "cli",
             [*sphere, "--optimizers", "segvimport:make"], expect="segvimport:make"),
        Case("run: sphere-10000 cmaes under a 4 GB memory limit", "cli",
             [*run, "--tasks", "sphere-10000", "--optimizers", "cmaes", "--budget", "100000"],
             expect="memory", memory=4 * 2**30, timeout=600),
        Case("run: --address an HTTP server (loopback)", "cli",
             [*sphere, "--engine", "ray", "--address", f"127.0.0.1:{http.port}"],
             expect="Ray", timeout=120),
        Case("run: --address a server that never answers (loopback)", "cli",
             [*sphere, "--engine", "ray", "--address", f"127.0.0.1:{silent.port}"],
             expect="Ray", timeout=120),
        Case("run: --warnings loud", "cli", [*sphere, "--warnings", "loud"], expect="--warnings"),
        Case("tasks --all | true (closed pipe)", "cli", shell="tasks --all | true",
             want=141),
        Case("leaderboard DIR | true (closed pipe)", "cli",
             shell=f"leaderboard {shlex.quote(good)} | true", want=141),
        Case("leaderboard: folder on a read-only mount", "cli", ["leaderboard", "{RO}"],
             want=0, readonly="mount"),
        Case("leaderboard: folder without write permission", "cli", ["leaderboard", "{RO}"],
             want=0, readonly="permission"),
        Case("export: folder without write permission, --out elsewhere", "cli",
             ["export", "{RO}", "--format", "csv", "--out", str(work / "pub" / "it.csv")],
             want=0, readonly="permission"),
        Case("export: --out empty", "cli", ["export", good, "--out", ""], expect="--out"),
        Case("render: --theta complex", "cli",
             ["render", "--task", "viapoint", "--theta", str(f["theta_complex"]), "--out",
              str(work / "r"), "--no-video"], expect="complex"),
        Case("render: --theta --seed -1", "cli",
             ["render", "--task", "viapoint-noisy", "--theta", str(f["theta_zero"]), "--seed",
              "-1", "--out", str(work / "r"), "--no-video"], expect="--seed"),
        Case("render: DIR --seed -1", "cli", ["render", good, "--seed", "-1"], expect="--seed"),
    ]
    api = [
        ("suite.objective learn_goal='no'",
         "suite.objective('viapoint', learn_goal='no')", "learn_goal"),
        ("suite.objective learn_goal='false'",
         "suite.objective('viapoint', learn_goal='false')", "learn_goal"),
        ("suite.objective learn_goal=1", "suite.objective('viapoint', learn_goal=1)",
         "learn_goal"),
        ("suite.objective seed=-1", "suite.objective('viapoint', seed=-1)", "seed"),
        ("suite.objective seed='a'", "suite.objective('viapoint-noisy', seed='a')", "seed"),
        ("suite.objective seed=1.5", "suite.objective('sphere-3-noisy', seed=1.5)", "seed"),
        ("suite.objective sphere seed=-1", "suite.objective('sphere-3', seed=-1)", "seed"),
        ("suite.objective nthread=2.5", "suite.objective('viapoint', nthread=2.5)", "nthread"),
        ("suite.objective nthread=True", "suite.objective('viapoint', nthread=True)",
         "nthread"),
        ("suite.objective name=5", "suite.objective(5)", "objective"),
        ("suite.load seed=-1", "suite.load('viapoint', seed=-1)", "seed"),
        ("make_optimizer seed=-1", "more.make_optimizer('cmaes', dim=2, seed=-1)", "seed"),
        ("make_optimizer seed='a'", "more.make_optimizer('more-rls', dim=2, seed='a')", "seed"),
        ("make_optimizer sigma='1'", "more.make_optimizer('cmaes', dim=2, sigma='1')", "sigma"),
        *[(f"{name}: tell() before ask()",
           f"o = more.make_optimizer({name!r}, dim=3, seed=0)\n"
           "o.tell(np.zeros((6, 3)), np.zeros(6))", "ask")
          for name in ("more-rls", "more-ls", "more-blr-published", "more-kf",
                       "random", "cmaes", "ngopt")],
        ("bobyqa: interpreter exit after make_optimizer",
         "o = more.make_optimizer('bobyqa', dim=5, seed=0)\nprint('made')", None),
        ("bobyqa: exit after ask() and close()",
         "o = more.make_optimizer('bobyqa', dim=5, seed=0)\no.ask()\no.close()\nprint('made')",
         None),
        ("iterate budget=0", "iterate(more.make_optimizer('cmaes', dim=2, seed=0), "
         "suite.objective('sphere-2'), budget=0)", "budget"),
        ("RunSpec seed=-1 through check_runs", "check_runs([RunSpec('sphere-2', 'cmaes', -1, 50)])",
         "seed"),
        ("RunSpec budget=0 through check_runs", "check_runs([RunSpec('sphere-2', 'cmaes', 0, 0)])",
         "budget"),
        ("check_runs: plug-in hangs in ask(), deadline 5 s",
         "check_runs([RunSpec('sphere-2', 'badplug:hang', 0, 50)], probe_timeout=5)", "5 s"),
        ("check_runs: plug-in segfaults in ask()",
         "check_runs([RunSpec('sphere-2', 'badplug:segv', 0, 50)])", "badplug:segv"),
        ("run_sweep out_dir=''", "run_sweep([RunSpec('sphere-2', 'cmaes', 0, 50)], '')",
         "out_dir"),
        ("open_results('')", "open_results('')", "out_dir"),
        ("open_results: zero-byte file, create=True",
         f"open_results({str(f['zero'])!r}, create=True)", "results.sqlite"),
        ("ResultsStore readonly on a folder without write permission",
         "s = open_results('{RO}')\nprint(len(s.runs()))", None),
    ]
    for label, code, expect in api:
        case = Case(label, "api", code=code, expect=expect, want=2 if expect else 0)
        if "without write permission" in label:
            case.readonly = "permission"
        c.append(case)
    step = "import gymnasium as gym, suite.envs\nenv = gym.make('reach/ViaPoint-v0')\n"
    dmpenv = "import gymnasium as gym, suite.envs\nenv = gym.make('reach/ViaPoint-DMP-v0')\n"
    gym = [
        ("step env: step after the 200-step truncation",
         step + "env.reset(seed=0)\nfor _ in range(200):\n"
         "    o, r, term, trunc, _ = env.step(env.action_space.sample() * 0)\n"
         "assert trunc\nenv.step(np.zeros(5))", "reset"),
        ("step env: step after a collision (terminated)",
         step + "env.reset(seed=0)\nfor _ in range(200):\n"
         "    o, r, term, trunc, _ = env.step(np.array([0, 3.0, 3.0, 3.0, 3.0]))\n"
         "    if term or trunc: break\nassert term, 'no collision'\nenv.step(np.zeros(5))",
         "reset"),
        ("step env: complex action", step + "env.reset(seed=0)\nenv.step(np.zeros(5) + 1j)",
         "action"),
        ("step env: NaN action", step + "env.reset(seed=0)\nenv.step(np.full(5, np.nan))",
         "action"),
        ("step env: action of 4 numbers", step + "env.reset(seed=0)\nenv.step(np.zeros(4))",
         "action"),
        ("step env: step before reset", step + "env.step(np.zeros(5))", "reset"),
        ("step env: reset(seed=-1)", step + "env.reset(seed=-1)", "seed"),
        ("step env: unknown task", "import suite.envs.step as s\ns.ReachingEnv('nope')", "task"),
        ("DMP env: complex action", dmpenv + "env.reset(seed=0)\nenv.step(np.zeros(25) + 1j)",
         "action"),
        ("DMP env: NaN action", dmpenv + "env.reset(seed=0)\nenv.step(np.full(25, np.nan))",
         "action"),
        ("DMP env: reset(seed=-1)", dmpenv + "env.reset(seed=-1)", "seed"),
        ("DMP env: learn_goal='no'",
         "import gymnasium as gym, suite.envs\n"
         "gym.make('reach/ViaPoint-DMP-v0', learn_goal='no')", "learn_goal"),
        ("step env: valid episode (control)", step + "env.reset(seed=0)\nn = 0\n"
         "while True:\n    o, r, term, trunc, _ = env.step(np.zeros(5)); n += 1\n"
         "    if term or trunc: break\nprint('steps', n)", None),
    ]
    for label, code, expect in gym:
        c.append(Case(label, "gym", code=code, expect=expect, want=2 if expect else 0,
                      check="steps 200" if "control" in label else None))
    return c


SNIPPET = """\
import sys, warnings
import numpy as np
import more, suite
from suite.runner import check_runs, iterate, run_sweep, RunSpec
from suite.runner.store import open_results
refusals = (ValueError,)
try:
    import gymnasium
    refusals = (ValueError, gymnasium.error.Error)
except ImportError:
    pass
try:
{body}
except refusals as exc:
    print(f"error: {{type(exc).__name__}}: {{exc}}", file=sys.stderr)
    sys.exit(2)
"""


def issue30_cases(f: dict[str, Path], work: Path) -> list[Case]:
    """Issue 30: worker deaths beside healthy runs, refused sweeps that left folders, and
    messages that named the wrong thing."""
    good = str(result_folder(work))
    five = work / "five"
    if not (five / "results.sqlite").is_file():
        subprocess.run([*REACH, "run", "--tasks", "sphere-2", "--optimizers", "cmaes",
                        "--seeds", "0", "--instances", "1-5", "--budget", "50", "--no-render",
                        "--out", str(five)], capture_output=True, text=True, timeout=300,
                       check=True)
    nofolder = "{OUT}/typo/inner"
    c = [Case(f"run: --tasks {t}{' --optimizers cmaes' * with_opt} names --tasks", "cli",
              ["run", "--tasks", t, *(["--optimizers", "cmaes"] * with_opt), "--budget",
               "50", "--no-render", "--out", nofolder], expect="--tasks:", absent="{OUT}")
         for t in ("viapont", "viapoint-7x5", "viapoint-20x11", "hole-0x5")
         for with_opt in (True, False)]
    c += [
        Case("run: --optimizers unknown leaves no --out folder", "cli",
             ["run", "--tasks", "sphere-2", "--optimizers", "cmaez", "--budget", "50",
              "--no-render", "--out", nofolder], expect="--optimizers:", absent="{OUT}"),
        Case("run: zero-byte results.sqlite gains no .lock", "cli",
             ["run", "--tasks", "sphere-2", "--budget", "50", "--no-render", "--out",
              str(f["zero30"])], expect="results.sqlite", absent=str(f["zero30"] / ".lock")),
        Case("leaderboard: --instance 99 of instances 1-5", "cli",
             ["leaderboard", str(five), "--instance", "99"], expect="instances 1-5"),
        Case("leaderboard: --instance 99 --format csv", "cli",
             ["leaderboard", str(five), "--instance", "99", "--format", "csv"],
             expect="--instance 99"),
        Case("export csv: --out under a file", "cli",
             ["export", good, "--format", "csv", "--out", str(f["file"] / "sub" / "it.csv")],
             expect="--out WORK/a_file/sub/it.csv: WORK/a_file is a file, not a folder"),
        Case("export ioh: --out under a file", "cli",
             ["export", good, "--out", str(f["file"] / "sub" / "ioh")],
             expect="is a file, not a folder"),
        Case("run: a worker dies (os._exit, SIGSEGV) beside cmaes runs, --workers 2", "api",
             code=textwrap.dedent("""\
                 import sqlite3, sys
                 report = run_sweep([RunSpec(t, o, 0, 400) for t in ("viapoint", "sphere-2")
                                     for o in ("cmaes", "crash4:exit4", "crash4:segv4")],
                                    "{OUT}", workers=2, progress=False)
                 db = sqlite3.connect("{OUT}/results.sqlite")
                 rows = db.execute("SELECT optimizer, status, error FROM runs").fetchall()
                 assert sorted(s for o, s, e in rows if o == "cmaes") == ["finished"] * 2, rows
                 assert all(s == "failed" and ("code 7" in e or "SIGSEGV" in e)
                            for o, s, e in rows if o != "cmaes"), rows
                 print("innocent runs finished")"""), want=0, check="innocent runs finished",
             timeout=600),
    ]
    api = [
        ("suite.load seed=2**40", "suite.load('viapoint', seed=2**40)", "seed"),
        ("make_optimizer seed=2**40 (the CLI's range)",
         "more.make_optimizer('cmaes', dim=2, seed=2**40)", "seed"),
        *[(f"{name} at dim={d} with its defaults (was: block_size refused)",
           f"o = more.make_optimizer({name!r}, dim={d}, seed=0)\nX = o.ask()\n"
           "o.tell(X, -np.sum(X**2, axis=1))\nprint('ran')", None)
          for name in ("more-ls-block", "more-ls-auto", "more-rls-auto")
          for d in (7, 8)],
    ]
    for label, code, expect in api:
        c.append(Case(label, "api", code=code, expect=expect, want=2 if expect else 0,
                      check=None if expect else "ran"))
    return c


FAULTS38 = """
import os, struct
import numpy as np
import suite.runner.engines.local as local

class _Opt:  # cut: dies after the length of a 1 MB record; flood: 20 MB at its end
    def __init__(self, dim, how):
        self.dim, self.how, self.asks = dim, how, 0
        self.mean, self.cov = np.zeros(dim), np.eye(dim)
    def ask(self):
        self.asks += 1
        if self.how == "cut" and self.asks == 4 and local._SINK is not None:
            os.write(local._SINK._connection.fileno(), struct.pack("!q", 1 << 20) + b"x" * 9)
            os._exit(7)
        return np.full((4, self.dim), 3.0)
    def tell(self, X, r):
        if self.how == "flood" and self.asks == 5 and local._SINK is not None:
            for _ in range(20000):
                local._SINK.put((-1, [b"x" * 1000]))
    def stop(self):
        return "done" if self.asks >= 5 else None

def cut(dim, mean, sigma, seed): return _Opt(dim, "cut")
def flood(dim, mean, sigma, seed): return _Opt(dim, "flood")
"""

# the damage done to a copy of the v1 archive at {OUT} before it is read
DAMAGE = {
    "a truncated board": "b = d / 'viapoint.jsonl.gz'; b.write_bytes(b.read_bytes()[:-100])",
    "a manifest that is a JSON list": "(d / 'manifest.json').write_text('[1]')",
    "a 0-byte board": "(d / 'hole.jsonl.gz').write_bytes(b'')",
    "a copied board file": "shutil.copy(d / 'hole.jsonl.gz', d / 'hole (copy).jsonl.gz')",
    "no manifest": "(d / 'manifest.json').unlink()",
    **{f"a row with {what} (digest updated)": f"edit(lambda r: r.update({{{change}}}))"
       for what, change in (("seed 'many'", "'seed': 'many'"),
                            ("an unknown task", "'task': 'viapoint-7'"),
                            ("another budget", "'budget': 7"),
                            ("an unregistered optimiser", "'optimizer': 'mine'"),
                            ("episodes 1.5", "'episodes': 1.5"))},
    "a duplicated row (digest updated)": "edit(None)",
}
DAMAGE_HEAD = """\
import gzip, json, shutil
from pathlib import Path
from suite.runner.reference import ArchiveStore, reference_dir
from suite.runner.reference.codec import digest
d = Path("{OUT}")
shutil.copytree(reference_dir("v1"), d, ignore=shutil.ignore_patterns(".lock"))
def edit(change):
    b = d / "viapoint.jsonl.gz"
    lines = gzip.decompress(b.read_bytes()).decode().splitlines()
    if change is None:
        lines.append(lines[3])
    else:
        row = json.loads(lines[3]); change(row); lines[3] = json.dumps(row)
    data = gzip.compress(("\\n".join(lines) + "\\n").encode(), mtime=0)
    b.write_bytes(data)
    m = json.loads((d / "manifest.json").read_text())
    m["sha256"]["viapoint"], m["rows"]["viapoint"] = digest(data), len(lines)
    (d / "manifest.json").write_text(json.dumps(m))
"""


def v1_folder(work: Path) -> Path:
    """A folder of one v1 run (random on rosenbrock-8, instance 11, 20 episodes)."""
    mine = work / "v1mine"
    if not (mine / "results.sqlite").is_file():
        subprocess.run([sys.executable, "-c", textwrap.dedent(f"""
            from suite.runner import RunSpec, run_sweep
            from suite.runner.manifest import Manifest
            from suite.runner.plan import SweepPlan
            spec = [RunSpec("rosenbrock-8", "random", 0, 20, instance=11)]
            run_sweep(SweepPlan(spec, Manifest.of("v1", "", spec, protocol="v1")),
                      {str(mine)!r}, workers=1, progress=False)""")],
            check=True, capture_output=True, timeout=300)
    return mine


def issue38_cases(f: dict[str, Path], work: Path) -> list[Case]:
    """Issue 38: sweeps that hung, damaged archives read silently or with a traceback, I/O
    errors that did not name their path, unclear lines."""
    (work / "faults38.py").write_text(FAULTS38)
    good, mine = str(result_folder(work)), str(v1_folder(work))
    sweep = ("report = run_sweep([RunSpec('sphere-2', o, 0, 400) for o in ({opts})], '{{OUT}}', "
             "workers=2, progress=False)\nprint('ended', report.finished, len(report.failed))")
    c = [
        Case("run: a worker killed between a record's length and its body, --workers 2",
             "api", code=sweep.format(opts="'cmaes', 'faults38:cut'"), want=0,
             check="ended 1 1", timeout=120),
        Case("run: 20 MB of records queued after the driver's last read, --workers 2", "api",
             code=sweep.format(opts="'faults38:flood', 'random'"), want=0, check="ended 2 0",
             timeout=120),
        *[Case(f"archive: {what}", "api", code=DAMAGE_HEAD + damage +
               "\nArchiveStore(d)", expect="jsonl.gz" if "manifest" not in what else
               "manifest.json") for what, damage in DAMAGE.items()],
        Case("leaderboard --reference v1 --instance 99", "cli",
             ["leaderboard", mine, "--reference", "v1", "--instance", "99"],
             expect="--instance 99"),
        Case("leaderboard --reference v1 --page FILE (a regular file)", "cli",
             ["leaderboard", mine, "--reference", "v1", "--page", str(f["file"])],
             expect="is a file, not a folder"),
        Case("leaderboard --reference v1 --page on a full disk", "cli",
             ["leaderboard", mine, "--reference", "v1", "--page", "{FULL}/page"],
             expect="--page", full=good),
        Case("render DIR on a full disk", "cli", ["render", "{FULL}/r", "--no-video"],
             expect="no space left", full=good),
        Case("export --out FILE/x.csv", "cli",
             ["export", good, "--format", "csv", "--out", str(f["file"] / "x.csv")],
             expect="a_file is a file, not a folder"),
        Case("archive: a second writer while the first holds the lock", "api", code=(
            "from suite.runner.lock import FolderLock\n"
            "from suite.runner.reference import build_archive\n"
            "with FolderLock('{OUT}', doing='archive build'):\n"
            f"    build_archive({mine!r}, '{{OUT}}', 'v1')"), expect="another archive build"),
        Case("archive on a full disk", "cli", ["archive", mine, "--out", "{FULL}/a"],
             expect="--out", full=good),
        Case("run: a new sweep on a full disk (leaves no folder)", "cli",
             ["run", "--tasks", "sphere-2", "--optimizers", "random", "--seeds", "0",
              "--budget", "50", "--no-render", "--out", "{FULL}/new"],
             expect="no space left", full=good),
        Case("run v1 --tasks ''", "cli", ["run", "v1", "--tasks", "", "--out", "{OUT}"],
             expect="--tasks: expected board names", absent="{OUT}"),
        Case("run v2 (names the protocols too)", "cli", ["run", "v2", "--out", "{OUT}"],
             expect="v1", absent="{OUT}"),
        Case("run V1 (did you mean)", "cli", ["run", "V1", "--out", "{OUT}"],
             expect="did you mean 'v1'", absent="{OUT}"),
        Case("run --engine ray --address auto without a cluster (no Ray warning)", "cli",
             ["run", "--tasks", "sphere-2", "--optimizers", "random", "--seeds", "0",
              "--budget", "50", "--no-render", "--engine", "ray", "--address", "auto",
              "--out", "{OUT}"], expect="address auto", absent="{OUT}", timeout=120),
    ]
    return c


def issue39_cases(f: dict[str, Path], work: Path) -> list[Case]:
    """Issue 39: contributed archives, several --reference, reach docs, the coco export."""
    mine = str(v1_folder(work))
    empty = work / "empty39"
    empty.mkdir(exist_ok=True)
    return [
        Case("archive --contributed 'ref x' (a name that reads as the repository's)", "cli",
             ["archive", mine, "--out", "{OUT}", "--contributed", "ref x"],
             expect="--contributed: expected a name", absent="{OUT}"),
        Case("archive --contributed NAME --out suite/reference/v9 (the repository's folder)",
             "cli", ["archive", mine, "--out", "suite/reference/v9", "--contributed", "alice"],
             expect="not contributed ones", absent="suite/reference/v9"),
        Case("leaderboard --reference NOWHERE", "cli",
             ["leaderboard", mine, "--reference", str(work / "nowhere39")],
             expect="neither a protocol"),
        Case("leaderboard --reference FILE (a regular file)", "cli",
             ["leaderboard", mine, "--reference", str(f["file"])],
             expect="neither a protocol"),
        Case("leaderboard --reference EMPTY_FOLDER", "cli",
             ["leaderboard", mine, "--reference", str(empty)],
             expect="no reference archive here"),
        Case("leaderboard --reference v1 --reference v1", "cli",
             ["leaderboard", mine, "--reference", "v1", "--reference", "v1"],
             expect="two archives mark their rows"),
        Case("docs protocl (did you mean)", "cli", ["docs", "protocl"],
             expect="did you mean 'protocol'"),
        Case("export --format coco --out FILE/x", "cli",
             ["export", mine, "--format", "coco", "--out", str(f["file"] / "x")],
             expect="is a file, not a folder"),
    ]


def _preexec(case: Case):
    def setup() -> None:
        if case.memory is not None:
            resource.setrlimit(resource.RLIMIT_AS, (case.memory, case.memory))
    return setup


def outcome(case: Case, work: Path, env: dict[str, str]) -> tuple[str, int | None, str]:
    """(outcome, exit code, first line of stderr) of one case."""
    if case.kind == "cli" and case.shell:
        argv = ["bash", "-c", f"{shlex.join(REACH)} {case.shell}; exit ${{PIPESTATUS[0]}}"]
    elif case.kind == "cli":
        argv = [*REACH, *case.argv]
    else:
        argv = [sys.executable, "-c",
                SNIPPET.format(body=textwrap.indent(case.code, "    "))]
    fresh = work / f"out-{len(list(work.glob('out-*')))}"
    argv = [a.replace("{OUT}", str(fresh)) for a in argv]
    absent = None if case.absent is None else Path(case.absent.replace("{OUT}", str(fresh)))
    if case.readonly is not None:
        ro = work / f"ro-{len(list(work.glob('ro-*')))}"  # a fresh copy: no -shm left there
        ro.mkdir()
        (ro / "results.sqlite").write_bytes((result_folder(work) / "results.sqlite").read_bytes())
        argv = [a.replace("{RO}", str(ro)) for a in argv]
        (work / "pub").mkdir(exist_ok=True)
        if case.readonly == "mount":
            argv = ["unshare", "-m", "sh", "-c", 'd=$1; shift; mount --bind "$d" "$d" && '
                    'mount -o remount,ro,bind "$d" && exec "$@"', "sh", str(ro), *argv]
        else:
            os.chmod(ro / "results.sqlite", 0o444)
            os.chmod(ro, 0o555)
            if os.getuid() == 0:  # root may write anywhere: drop that privilege
                argv = ["setpriv", "--bounding-set", "-dac_override,-dac_read_search,-fowner",
                        *argv]
    if case.full is not None:
        full = work / f"full-{len(list(work.glob('full-*')))}"
        full.mkdir()
        argv = [a.replace("{FULL}", str(full)) for a in argv]
        argv = ["unshare", "-m", "sh", "-c", 'd=$1; src=$2; shift 2; mount -t tmpfs -o '
                'size=4m tmpfs "$d" && cp -r "$src" "$d/r" && rm -f "$d"/r/renders/*.png && '
                '{ head -c 8M /dev/zero > "$d/fill" 2>/dev/null; true; } && exec "$@"', "sh",
                str(full), case.full, *argv]
    try:
        res = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=case.timeout,
                             cwd=None, preexec_fn=_preexec(case),
                             start_new_session=True)
    except subprocess.TimeoutExpired:
        return "hang", None, f"(still running after {case.timeout:g} s)"
    err = [line for line in res.stderr.splitlines()
           if line.strip() and "GLFWError" not in line and "warnings.warn(message, GLFWError)"
           not in line]
    first = err[0][:160] if err else ""
    code = res.returncode
    if code < 0 or code not in (0, 1, 2, 130, 143, case.want):
        return "crash", code, first or f"(exit {code}, no message)"
    if "Traceback" in res.stderr + res.stdout:
        return "traceback", code, first
    want = abs(case.want)
    if code == 0 and want != 0:
        return "silent", code, first or "(accepted)"
    if want == 0 and case.check is not None and case.check not in res.stdout:
        return "silent", code, f"(stdout lacks {case.check!r})"
    if code != want:
        return "unclear", code, first
    if want == 2 and case.want != -2:
        line = err[0].replace(str(work), "WORK") if err else ""
        if len(err) != 1 or (case.expect is not None and case.expect not in line):
            return "unclear", code, first
    if want == 141 and err:  # a closed pipe (128 + SIGPIPE) must be quiet
        return "unclear", code, first
    if absent is not None and absent.exists():
        return "silent", code, f"(left {absent.name}) {first}"
    return "ok", code, first


DOC_HEAD = """\
# Bad inputs and faults: their outcomes

*Generated by `scripts/try_bad_inputs.py --write-doc docs/bad-inputs.md` (do not edit by
hand; rerun it).* The script feeds the suite bad inputs and faults, as a new user or an
adversarial tester would, and classifies each outcome. Three kinds of entry point:

- `cli`: `python -m suite.cli ARGS` in a subprocess (some through a shell pipe whose
  reader is gone, under a 4 GB memory limit, or reading a results folder it cannot write:
  a read-only bind mount, or mode 555 with root's `CAP_DAC_OVERRIDE` dropped);
- `api`: a snippet of library code in a subprocess (`suite.objective`, `suite.load`,
  `make_optimizer`, `iterate`, `check_runs`, `run_sweep`, `open_results`); a `ValueError`
  is one line, exit 2;
- `gym`: the same for the gymnasium environments of `suite.envs`.

Each case has the exit code it should give (2: refused, 0: accepted) and, for refusals, a
word its one-line message must contain (the argument it names); some also a path that
must not exist afterwards (a refused sweep leaves no folder). Outcomes: `hang` (still
running at its deadline, killed), `crash` (a signal, or an exit code other than 0, 1, 2,
130, 143), `traceback`, `silent` (exit 0 where a refusal was due, a wrong answer, or a
path left behind), `unclear` (refused, but not in one line, with another exit code, or
without the word), `ok`. Cases 1-98 are issue 11's, 99-173 issue 23's, 174-195 issue 30's,
196 on issue 38's (sweeps that hung, damaged archives, full disks: a 4 MB tmpfs in a mount
namespace of its own, as root).
CI runs the script (`.ci/run`): a case that is not `ok` fails the build.

"""


def main(argv: list[str]) -> int:
    argv = list(argv)
    if any(a in ("-h", "--help") for a in argv[1:]):
        print(__doc__.split("\n\n")[1])
        return 0
    doc = None
    if "--write-doc" in argv:  # --write-doc PATH: also write the markdown page there
        i = argv.index("--write-doc")
        if i + 1 >= len(argv):
            print("try_bad_inputs.py: --write-doc: expected a path", file=sys.stderr)
            return 2
        doc = Path(argv[i + 1])
        del argv[i:i + 2]
    work = Path(argv[1]) if len(argv) > 1 else Path(tempfile.mkdtemp(prefix="reach-bad-"))
    work.mkdir(parents=True, exist_ok=True)
    fixtures = make_fixtures(work)
    repo = str(Path.cwd())
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
           "PYTHONPATH": os.pathsep.join([repo, str(work)])}
    # substrings of labels, separated by '|', to rerun a few cases (numbers stay the same)
    only = [w for w in os.environ.get("REACH_BAD_ONLY", "").split("|") if w]
    http, silent = Listener("http"), Listener("silent")
    all_cases = [Case(label, "cli", args, want=want) for label, args, want in cases(fixtures, work)]
    all_cases += issue23_cases(fixtures, work, http, silent)
    all_cases += issue30_cases(fixtures, work)
    all_cases += issue38_cases(fixtures, work)
    all_cases += issue39_cases(fixtures, work)
    rows, counts = [], Counter()
    for i, case in enumerate(all_cases, start=1):
        if only and not any(w in case.label for w in only):
            continue
        t0 = time.monotonic()
        verdict, code, first = outcome(case, work, env)
        counts[verdict] += 1
        first = first.replace(str(work), "WORK").replace("|", "\\|")
        label = case.label.replace("|", "\\|")
        rows.append(f"| {i} | {case.kind} | {label} | {'' if code is None else code} | "
                    f"{verdict} | {first} |")
        print(f"{i} {verdict} {time.monotonic() - t0:.1f}s {case.label}", file=sys.stderr)
    order = ("ok", "traceback", "crash", "hang", "silent", "unclear")
    total = f"{len(rows)} cases: " + ", ".join(f"{counts[k]} {k}" for k in order)
    table = ["| # | kind | input | exit | outcome | stderr (first line) |",
             "|---:|---|---|---:|---|---|", *rows]
    print("\n".join(table))
    print(f"\n{total}")
    if doc is not None:
        text = DOC_HEAD + f"## Counts\n\n{total}.\n\n## Cases\n\n" + "\n".join(table) + "\n"
        tmp = doc.with_name(f".{doc.name}.tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(doc)
    return 0 if counts["ok"] == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
