"""Feed ``reach`` bad inputs, as a new user or a tester would, and print each outcome.

Usage: ``python scripts/try_bad_inputs.py [WORKDIR]``. Every case runs ``reach`` in a
subprocess; the table shows its exit code, whether a traceback appeared and the first
line of stderr. A case passes when the exit code is 2 (or 0 where noted), stderr has no
traceback and the error is one line (the help of a bare ``reach`` excepted). Exit code 1
when any case fails.
"""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import tempfile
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


def main(argv: list[str]) -> int:
    work = Path(argv[1]) if len(argv) > 1 else Path(tempfile.mkdtemp(prefix="reach-bad-"))
    work.mkdir(parents=True, exist_ok=True)
    fixtures = make_fixtures(work)
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    failures = 0
    rows = []
    for i, (label, args, want) in enumerate(cases(fixtures, work), start=1):
        res = subprocess.run([*REACH, *args], capture_output=True, text=True, env=env,
                             timeout=300)
        err = [line for line in res.stderr.splitlines() if line.strip()]
        traceback = "Traceback" in res.stderr + res.stdout
        one_line = want in (0, -2) or len(err) == 1
        want = abs(want)
        ok = res.returncode == want and not traceback and one_line
        failures += not ok
        first = err[0][:150] if err else ""
        rows.append(f"| {i} | {label} | {res.returncode} | {'ok' if ok else 'FAIL'} | {first} |")
    print("| # | input | exit | verdict | stderr (first line) |")
    print("|---:|---|---:|---|---|")
    print("\n".join(rows))
    print(f"\n{len(rows)} cases, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
