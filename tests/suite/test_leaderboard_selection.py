"""Boards of what you ran (``--tasks``) and tests against a baseline you name (``--versus``,
Holm-corrected): issue 39."""

from __future__ import annotations

import pytest

from suite.cli import main
from suite.report.leaderboard import compute_leaderboard
from suite.report.significance import holm, rank_sum_p
from suite.runner import RunSpec, run_sweep
from suite.runner.store import open_results


def test_holm_by_hand():
    # sorted 0.01, 0.03, 0.04 with m = 3: 3 x 0.01, max(0.03, 2 x 0.03), max(0.06, 1 x 0.04)
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5, 0.9]) == [1.0, 1.0]
    assert holm([]) == []


@pytest.fixture(scope="module")
def two_boards(tmp_path_factory):
    out = tmp_path_factory.mktemp("two") / "out"
    specs = [RunSpec(t, o, s, 300) for t in ("sphere-2", "rosenbrock-3")
             for o in ("cmaes", "random", "bobyqa") for s in range(3)]
    run_sweep(specs, out, workers=1, progress=False)
    return out


def test_tasks_keeps_the_boards_shown_and_corrects_over_them(two_boards):
    with open_results(two_boards) as store:
        both = compute_leaderboard(store)
        one = compute_leaderboard(store, tasks=["sphere-2"])
    assert [b.task for b in one.boards] == ["sphere-2"]
    assert len(both.boards) == 2
    # Bonferroni over one board instead of two: p halves (below the cap of 1)
    a, b = both.boards[1].entries[:2], one.boards[0].entries[:2]
    assert both.boards[1].task == "sphere-2"
    raw = rank_sum_p(a[0].outcomes, a[1].outcomes)
    assert b[0].p_next == pytest.approx(min(1.0, raw))
    assert a[0].p_next == pytest.approx(min(1.0, 2 * raw))


def test_versus_gives_every_row_its_holm_corrected_p(two_boards):
    with open_results(two_boards) as store:
        board = compute_leaderboard(store, versus="cmaes")
    pairs = [(b, e) for b in board.boards for e in b.entries if e.optimizer != "cmaes"]
    raw = [rank_sum_p(e.outcomes, next(x for x in b.entries if x.optimizer == "cmaes").outcomes)
           for b, e in pairs]
    assert [e.p_versus for _, e in pairs] == pytest.approx(holm(raw))
    assert all(e.p_versus is None for b in board.boards for e in b.entries
               if e.optimizer == "cmaes")


def test_the_cli_prints_the_column_and_refuses_unknown_names(two_boards, capsys):
    assert main(["leaderboard", str(two_boards), "--tasks", "sphere-2", "--versus",
                 "cmaes"]) == 0
    out = capsys.readouterr().out
    assert "vs cmaes (p, Holm)" in out and "baseline" in out and "rosenbrock-3" not in out
    assert main(["leaderboard", str(two_boards), "--versus", "cmaez"]) == 2
    err = capsys.readouterr().err
    assert "--versus" in err and "did you mean 'cmaes'" in err
    assert main(["leaderboard", str(two_boards), "--tasks", "hole"]) == 2
    assert "--tasks" in capsys.readouterr().err


def test_version_names_the_version():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "suite.cli", "--version"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.startswith("reach 0."), done
