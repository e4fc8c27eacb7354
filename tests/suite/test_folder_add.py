"""Adding runs to a results folder: new optimisers or instances join it, its rows stay bit
for bit, an incompatible sweep is refused in one line naming the first difference, and
the manifest keeps the history of the sweeps (suite/runner/manifest.py)."""

from __future__ import annotations

import dataclasses
import sqlite3

import pytest

from suite.cli import main
from suite.errors import ReachError
from suite.report.leaderboard import compute_leaderboard
from suite.runner import RunSpec, run_sweep
from suite.runner.manifest import Manifest, first_difference, instance_fingerprints
from suite.runner.plan import SweepPlan
from suite.runner.store import open_results, results_path


def _rows(folder) -> dict[str, list[tuple]]:
    """Every row of the three result tables, as SQLite holds them."""
    with sqlite3.connect(results_path(folder)) as db:
        return {t: db.execute(f"SELECT * FROM {t} ORDER BY 1, 2").fetchall()
                for t in ("runs", "iterations", "target_hits")}


def _specs(optimizer: str, instances=(1, 2), budget: int = 300) -> list[RunSpec]:
    return [RunSpec("sphere-2", optimizer, 0, budget, instance=k) for k in instances]


def test_adding_an_optimizer_keeps_the_rows_and_ranks_both(tmp_path):
    a = _specs("cmaes")
    run_sweep(SweepPlan(a, Manifest.of("first", "", a, command="reach run A")),
              tmp_path, workers=1, progress=False)
    before = _rows(tmp_path)
    b = _specs("random") + _specs("random", instances=(3,))  # a new optimiser, one more instance
    report = run_sweep(SweepPlan(b, Manifest.of("second", "", b, command="reach run B")),
                       tmp_path, workers=1, progress=False)
    assert report.finished == 3 and report.skipped == 0
    after = _rows(tmp_path)
    for table, rows in before.items():  # A's rows, bit for bit (REAL columns compare exactly)
        assert [r for r in after[table] if r in rows] == rows
        assert len(after[table]) > len(rows)
    with open_results(tmp_path) as store:
        board = compute_leaderboard(store)
        manifest = store.manifest()
    assert [e.optimizer for e in board.boards[0].entries] == ["cmaes", "random"]
    assert [e.runs for e in board.boards[0].entries] == [2, 3]
    assert [s["command"] for s in manifest["sweeps"]] == ["reach run A", "reach run B"]
    assert manifest["config"] == "first" and len(manifest["runs"]) == 5
    assert sorted(manifest["instances"]) == ["sphere-2/1", "sphere-2/2", "sphere-2/3"]
    # the same sweep again: nothing runs, and the history does not grow
    again = run_sweep(SweepPlan(b, Manifest.of("second", "", b, command="reach run B")),
                      tmp_path, workers=1, progress=False)
    assert again.skipped == 3 and again.finished == 0
    with open_results(tmp_path) as store:
        assert len(store.manifest()["sweeps"]) == 2


def test_an_incompatible_add_is_refused_in_one_line(tmp_path, capsys):
    out = str(tmp_path / "r")
    base = ["run", "--tasks", "sphere-2", "--optimizers", "cmaes", "--budget", "200", "--out",
            out, "--no-render", "--workers", "1"]
    assert main(base) == 0
    capsys.readouterr()
    before = _rows(out)
    for argv, expected in [
        (["--budget", "300"], "task 'sphere-2': budget 300, the folder's runs of it have 200"),
        (["--tasks", "sphere-3"], "task 'sphere-3': the folder has no runs of it (its tasks: "
                                  "sphere-2)"),
    ]:
        code = main(base + argv)
        err = capsys.readouterr().err.strip()
        assert code == 2 and len(err.splitlines()) == 1, err
        assert err.startswith(f"reach: error: {out}: cannot add this sweep to the folder: "
                              f"{expected}"), err
    assert _rows(out) == before


def test_first_difference_names_versions_protocol_ladders_and_instances():
    specs = _specs("cmaes")
    new = dataclasses.replace(Manifest.of("x", "", specs), instances=instance_fingerprints(specs))
    stored = new.as_dict()
    assert first_difference(stored, new) is None
    assert "numpy 0.1 -> " in first_difference(
        {**stored, "versions": {**stored["versions"], "numpy": "0.1"}}, new)
    assert first_difference({**stored, "protocol": "v1"}, new) == (
        "it holds runs of protocol 'v1', this sweep is of no protocol")
    assert "target ladder" in first_difference(
        {**stored, "ladders": {"sphere-2": [1.0, 1e-8]}}, new)
    changed = {**stored, "instances": {**stored["instances"], "sphere-2/2": "0" * 16}}
    assert first_difference(changed, new).startswith(
        "task 'sphere-2' instance 2: defined otherwise than when the folder's runs were made")
    assert first_difference({**stored, "runs": [{**stored["runs"][0],
                                                  "objective_options": '{"start":"rest"}'}]},
                            new).startswith("task 'sphere-2': objective options {}")


def test_an_instance_fingerprint_is_its_definition():
    from suite.runner.manifest import instance_fingerprint

    assert instance_fingerprint("viapoint", 3) == instance_fingerprint("viapoint", 3)
    assert len({instance_fingerprint("viapoint", k) for k in (1, 2, 3)}) == 3
    assert instance_fingerprint("sphere-2", 2) != instance_fingerprint("sphere-3", 2)
    with pytest.raises(ReachError):
        instance_fingerprint("viapont", 1)
