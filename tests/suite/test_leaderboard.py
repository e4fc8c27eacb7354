"""The leaderboard, recomputed by hand from the stored iteration rows."""

from __future__ import annotations

import csv
import io
import json
import math
import sqlite3
import statistics

import pytest

from suite.report.leaderboard import compute_leaderboard, format_leaderboard, leaderboard_of
from suite.runner import RunSpec, run_sweep
from suite.runner.store import open_results, results_path


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("board")
    specs = [RunSpec(task, opt, seed, budget, options)
             for task, budget in (("sphere-2", 500), ("sphere-3", 300))
             for opt, options in (("cmaes", {}), ("random", {}), ("more-rls", {}),
                                  ("cmaes", {"population_size": 12}))
             for seed in range(4)]
    report = run_sweep(specs, out, workers=2, progress=False, plots=True)
    assert report.finished == len(specs)
    return out


def by_hand(out) -> dict:
    """Leaderboard numbers from the iteration rows, with plain Python."""
    db = sqlite3.connect(results_path(out))
    runs = db.execute("SELECT id, task, optimizer, options FROM runs WHERE status='finished'")
    groups: dict = {}
    for run_id, task, opt, options in runs.fetchall():
        rows = db.execute("SELECT episodes, best_return, mean_return, solved_at FROM iterations "
                          "WHERE run_id=? ORDER BY iteration", (run_id,)).fetchall()
        solved = next((r[3] for r in rows if r[3] is not None), None)
        groups.setdefault((task, opt, options), []).append({
            "spent": rows[-1][0], "solved": solved, "final": rows[-1][2],
            "best": max(r[1] for r in rows)})
    db.close()
    out_ = {}
    for (task, opt, options), runs in groups.items():
        hits = [r["solved"] for r in runs if r["solved"] is not None]
        spent = sum(r["solved"] if r["solved"] is not None else r["spent"] for r in runs)

        def q(values):
            q1, _, q3 = statistics.quantiles(values, n=4, method="inclusive")
            return statistics.median(values), q1, q3

        out_[(task, opt, options)] = {
            "runs": len(runs), "successes": len(hits), "success_rate": len(hits) / len(runs),
            "median_episodes": statistics.median(hits) if hits else None,
            "art": spent / len(hits) if hits else math.inf,
            "final": q([r["final"] for r in runs]), "best": q([r["best"] for r in runs]),
        }
    return out_


def test_leaderboard_equals_a_recomputation_by_hand(results):
    expected = by_hand(results)
    assert any(v["successes"] for v in expected.values()), "the sweep should reach some targets"
    assert any(v["art"] == math.inf for v in expected.values())
    with open_results(results) as store:
        board = compute_leaderboard(store)
    seen = 0
    for task, entries in board.tasks.items():
        for e in entries:
            want = expected[(task, e.optimizer, json.dumps(e.options, sort_keys=True,
                                                           separators=(",", ":")))]
            assert (e.runs, e.successes) == (want["runs"], want["successes"])
            assert e.success_rate == want["success_rate"]
            assert e.median_episodes == want["median_episodes"]
            assert e.art == pytest.approx(want["art"], rel=1e-12)
            assert e.final_return == pytest.approx(want["final"], rel=1e-12)
            assert e.best_return == pytest.approx(want["best"], rel=1e-12)
            seen += 1
        # ranked by aRT, then success rate, then median best return
        keys = [(e.art, -e.success_rate, -e.best_return[0]) for e in entries]
        assert keys == sorted(keys) and [e.rank for e in entries] == list(range(1, len(keys) + 1))
    assert seen == len(expected)


def test_printed_csv_and_markdown_carry_the_same_numbers(results):
    expected = by_hand(results)
    rows = list(csv.DictReader(io.StringIO(leaderboard_of(results, "csv"))))
    assert len(rows) == len(expected)
    for row in rows:
        want = expected[(row["task"], row["optimizer"],
                         json.dumps(json.loads(row["options"]), separators=(",", ":")))]
        assert int(row["successes"]) == want["successes"]
        assert float(row["aRT"]) == pytest.approx(want["art"], rel=1e-12)
        assert float(row["best_return_median"]) == pytest.approx(want["best"][0], rel=1e-12)
    md = (results / "leaderboard.md").read_text()
    with open_results(results) as store:
        assert md == format_leaderboard(compute_leaderboard(store), "md")
    for task in ("sphere-2", "sphere-3"):
        assert f"## {task}" in md
        assert (results / "plots" / f"{task}.png").stat().st_size > 0
