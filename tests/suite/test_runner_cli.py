"""``reach run`` / ``reach leaderboard``: exit codes and one-line errors."""

from __future__ import annotations

import sqlite3
import subprocess
import sys

import pytest

from suite.cli import main
from suite.runner.schema import SCHEMA_VERSION


def one_line_error(capsys, argv: list[str]) -> str:
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    return err


@pytest.mark.parametrize("argv, expected", [
    (["run", "--tasks", "viapont", "--budget", "100"],
     ["unknown objective 'viapont'", "'viapoint'"]),
    (["run", "--tasks", "sphere-4", "--optimizers", "cmaez", "--budget", "100"],
     ["unknown optimiser 'cmaez'", "'cmaes'"]),
    (["run", "quik"], ["unknown preset or protocol 'quik'", "'quick'"]),
    (["run", "--tasks", "sphere-4", "--optimizers", "cmaes", "--budget", "3"],
     ["budget: 3 episodes is smaller than one iteration of cmaes on sphere-4"]),
    (["run", "--tasks", "sphere-4", "--budget", "lots"],
     ["--budget", "positive integer", "'lots'"]),
    (["run", "--tasks", "sphere-4", "--budget", "100", "--seeds", "3-1"], ["--seeds"]),
    (["run", "--tasks", "sphere-4", "--budget", "100", "--engine", "spark"], ["--engine"]),
    (["leaderboard", "/nonexistent/folder"], ["no such results folder"]),
])
def test_user_errors_are_one_line_and_exit_2(capsys, tmp_path, argv, expected):
    err = one_line_error(capsys, [*argv, *(["--out", str(tmp_path / "o")] if argv[0] == "run"
                                           else [])])
    for text in expected:
        assert text in err


def test_config_with_wrong_key_or_type(capsys, tmp_path):
    bad_key = tmp_path / "key.toml"
    bad_key.write_text("tasks = ['sphere-4']\nbudget = 100\nseed = 3\n")
    err = one_line_error(capsys, ["run", "--config", str(bad_key), "--out", str(tmp_path / "o")])
    assert str(bad_key) in err and "'seed'" in err and "did you mean 'seeds'" in err
    bad_type = tmp_path / "type.toml"
    bad_type.write_text("[[sweep]]\ntasks = ['sphere-4']\nbudget = 12.5\n")
    err = one_line_error(capsys, ["run", "--config", str(bad_type), "--out", str(tmp_path / "o")])
    assert str(bad_type) in err and "'sweep[0].budget'" in err and "positive integer" in err
    assert "12.5" in err


def test_output_folder_that_cannot_be_written(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("a file, not a folder")
    err = one_line_error(capsys, ["run", "--tasks", "sphere-4", "--budget", "100", "--no-render",
                                  "--out", str(blocker / "sub")])
    assert "--out" in err and "cannot write" in err
    assert not list(tmp_path.glob("**/results.sqlite"))


def test_results_file_of_another_schema_version(capsys, tmp_path):
    out = tmp_path / "old"
    out.mkdir()
    db = sqlite3.connect(out / "results.sqlite")
    db.execute("CREATE TABLE runs (id INTEGER)")
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 41}")
    db.commit()
    db.close()
    for argv in (["run", "--tasks", "sphere-4", "--optimizers", "cmaes", "--budget", "40",
                  "--no-render", "--out", str(out)], ["leaderboard", str(out)]):
        err = one_line_error(capsys, argv)
        assert f"schema version {SCHEMA_VERSION + 41}" in err and "results.sqlite" in err


@pytest.mark.slow
def test_run_then_leaderboard_in_every_format(tmp_path):
    out = tmp_path / "ok"
    cmd = [sys.executable, "-m", "suite.cli"]
    run = subprocess.run([*cmd, "run", "--tasks", "sphere-2", "--optimizers", "cmaes", "random",
                          "--seeds", "0,1", "--instances", "1", "--budget", "60", "--workers", "1",
                          "--no-render",
                          "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "[4/4]" in run.stderr  # plain progress lines: stderr is not a terminal
    assert (out / "leaderboard.md").is_file()
    assert (out / "plots" / "sphere-2.png").stat().st_size > 0
    assert (out / "plots" / "ecdf.png").stat().st_size > 0
    for fmt, marker in (("md", "## sphere-2"), ("html", "<table"),
                        ("csv", "task,objective_options,budget,rank")):
        res = subprocess.run([*cmd, "leaderboard", str(out), "--format", fmt],
                             capture_output=True, text=True, timeout=60)
        assert res.returncode == 0 and marker in res.stdout
    md = subprocess.run([*cmd, "leaderboard", str(out)], capture_output=True, text=True)
    assert md.stdout == (out / "leaderboard.md").read_text()
