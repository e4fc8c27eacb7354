"""Protocol v1 (suite/runner/protocol.py): what it freezes equals what the code does, it
keeps tuning and reporting instances apart, and `reach run v1` runs it with its manifest
naming it."""

from __future__ import annotations

import csv
import dataclasses
import io

import pytest

from more import OPTIMIZERS
from more.registry.table import UNAFFORDABLE
from suite.cli import main
from suite.objectives import ladder
from suite.runner.presets import SCALING_SIZES
from suite.runner.protocol import PROTOCOLS, TUNING_INSTANCES, V1
from suite.runner.reference import reference_roster
from suite.runner.store import open_results


def test_v1_ladders_are_the_code_s_ladders():
    # a change in suite/objectives/targets.py fails here: make protocol v2 instead
    for board in V1.boards:
        lad = ladder(board.task)
        assert (board.ladder, board.headline) == (lad.targets, lad.headline), board.task


def test_v1_reports_no_tuning_instance_and_matches_the_measured_budgets():
    for board in V1.boards:
        assert not set(board.instances) & set(TUNING_INSTANCES)
        assert len(board.instances) == (15 if board.dim in (8, 25) else 5)
    for d, (via, via_budget, hole, hole_budget) in SCALING_SIZES.items():
        if d in (25, 50, 100):
            assert (V1.board(via).budget, V1.board(hole).budget) == (via_budget, hole_budget)
            assert V1.board(via).dim == d
    assert V1.runs_per_optimizer() == 3 * 15 + 4 * 5 + 15 == 80
    assert PROTOCOLS["v1"] is V1


def test_the_reference_roster_leaves_out_only_the_skipped_cells():
    roster = reference_roster(V1)
    for board in V1.boards:
        names = {o.name for o in roster[board.task]}
        for name, (dims, _) in UNAFFORDABLE.items():
            assert (name in names) == (board.dim not in dims), (board.task, name)
    assert {o.name for o in roster["viapoint"]} >= {"cmaes", "more-rls", "bobyqa", "random"}


@pytest.mark.slow
def test_reach_run_v1_names_its_protocol_and_joins_the_reference(tmp_path, capsys,
                                                                 monkeypatch):
    out = str(tmp_path / "mine")
    argv = ["run", "v1", "--tasks", "rosenbrock-8", "--optimizers", "random", "--out", out,
            "--no-render", "--workers", "2"]
    # a named optimiser runs on a cell the reference build leaves out, with a note saying so
    random = OPTIMIZERS["random"]
    monkeypatch.setitem(OPTIMIZERS, "random", dataclasses.replace(
        random, unaffordable={8: "the test's reason"}))
    assert main(argv) == 0
    assert ("note: --optimizers random runs on rosenbrock-8 (d = 8), which the reference "
            "build leaves out: the test's reason") in capsys.readouterr().err
    monkeypatch.setitem(OPTIMIZERS, "random", random)
    with open_results(out) as store:
        manifest = store.manifest()
        assert manifest["protocol"] == "v1"
        assert manifest["config"] == "v1, optimizers random, boards rosenbrock-8"
        assert {r.key.instance for r in store.runs()} == set(range(11, 26))
    capsys.readouterr()
    assert main(["leaderboard", out, "--reference", "v1", "--format", "csv"]) == 0
    captured = capsys.readouterr()
    rows = list(csv.DictReader(io.StringIO(captured.out)))
    optimizers = {(r["optimizer"], r["source"]) for r in rows}
    assert ("random", "") in optimizers and ("cmaes", "ref v1") in optimizers
    page = tmp_path / "board"
    assert main(["leaderboard", out, "--reference", "v1", "--page", str(page)]) == 0
    assert (page / "plots" / "ecdf.png").is_file() and (page / "leaderboard.md").is_file()
    assert "cmaes [ref v1]" in (page / "index.html").read_text(encoding="utf-8")
