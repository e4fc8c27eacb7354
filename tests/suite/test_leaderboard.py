"""The leaderboard: aRT and its bootstrap interval by hand, ladders, groups, ranking, plots."""

from __future__ import annotations

import csv
import io
import math
import sqlite3

import matplotlib.pyplot as plt
import numpy as np
import pytest

from suite.objectives import ladder
from suite.report import plots
from suite.report.leaderboard import compute_leaderboard, rank_entries
from suite.report.performance import art, art_interval, stragglers
from suite.report.tables import format_leaderboard, leaderboard_of, write_leaderboard
from suite.runner import RunSpec, run_sweep
from suite.runner.records import RunKey, RunRow, RunSummary
from suite.runner.store import open_results, results_path


# -- aRT and its interval, derived by hand ---------------------------------------------------
def test_art_by_hand():
    # two hits (100, 300) and one run that spent 1000 without: (100 + 300 + 1000) / 2
    assert art([100, None, 300], [500, 1000, 600]) == 700.0
    assert art([None, None], [10, 20]) == math.inf
    assert art([7, 9], [100, 100]) == 8.0


def test_art_interval_of_identical_successes_is_a_point():
    assert art_interval([50, 50, 50], [80, 80, 80]) == (50.0, 50.0)
    assert art_interval([None, None], [5, 5]) == (math.inf, math.inf)


def test_art_interval_by_hand_one_success_one_failure():
    # runs: a hit at 10, a failure that spent 100. A simulated restart costs 100 K + 10 with
    # K ~ Geometric(1/2) failures; a replicate is the mean of two: (100 (K1 + K2) + 20) / 2.
    # S = K1 + K2 is negative binomial: P(S = k) = (k + 1) / 2^(k + 2). P(S = 0) = 0.25 >
    # 0.025, so the 2.5 % bound is S = 0: 10. The CDF is 0.9648 at S = 6 and 0.9805 at S = 7,
    # so the 97.5 % bound is S = 7: (700 + 20) / 2 = 360.
    lo, hi = art_interval([10, None], [10, 100], samples=20_000)
    assert (lo, hi) == (10.0, 360.0)
    assert art([10, None], [10, 100]) == 110.0  # the expectation of a simulated restart


def test_art_interval_mean_of_replicates_is_the_art():
    hits, spent = [120, None, 480, None, 200], [150, 900, 500, 700, 260]
    want = art(hits, spent)
    lo, hi = art_interval(hits, spent)
    assert lo < want < hi


def test_stragglers_by_hand():
    # median of (100, 120, 400) is 120: 400 > 360 is beyond 3x, 100 and 120 are not
    assert stragglers([100, 400, 120]) == 1
    # an unsolved run is always one; it also counts as inf in the median: (100, 300, inf) -> 300
    assert stragglers([100, None, 300]) == 1
    assert stragglers([100, 200, 301]) == 0  # median 200, 301 < 600
    assert stragglers([None, None, 5]) == 2  # median inf: only the unsolved count
    assert stragglers([]) == 0
    assert stragglers([10, 31, 10], factor=3.0) == 1


# -- ranking ----------------------------------------------------------------------------------
def _entry_runs(task, optimizer, hits_per_run, spent, budget=1000):
    lad = ladder(task)
    rows = []
    for seed, (hits, e) in enumerate(zip(hits_per_run, spent, strict=True)):
        summary = RunSummary("finished", dim=2, episodes=e, iterations=1, best_return=-1.0,
                             final_return=-1.0, best_error=1.0,
                             hits=dict(zip(lad.targets, hits, strict=True)))
        rows.append(RunRow(seed, RunKey(task, optimizer, "{}", "{}", seed, budget), "finished",
                           {}, 0.0, summary))
    return rows


def test_ties_at_the_headline_are_broken_at_the_hardest_target_anyone_reached():
    from suite.report.leaderboard import aggregate

    lad = ladder("viapoint")  # 30 cm, 10 cm, 3 cm, 1 cm (headline), 3 mm, 1 mm
    n = len(lad.targets)
    # nobody reaches 1 cm; A reaches 3 cm late, B reaches 3 cm early but 30 cm late
    a = _entry_runs("viapoint", "A", [[10, 20, 900] + [None] * (n - 3)], [1000])
    b = _entry_runs("viapoint", "B", [[500, 600, 700] + [None] * (n - 3)], [1000])
    c = _entry_runs("viapoint", "C", [[1] + [None] * (n - 1)], [1000])
    entries = [aggregate(name, {}, rows, lad) for name, rows in (("A", a), ("B", b), ("C", c))]
    ranked = rank_entries(entries, lad)
    assert [e.optimizer for e in ranked] == ["B", "A", "C"]
    assert [e.rank for e in ranked] == [1, 2, 3]


# -- a real sweep -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("board")
    specs = [RunSpec(task, opt, seed, budget, options)
             for task, budget in (("sphere-2", 500), ("sphere-2", 250), ("rosenbrock-3", 300))
             for opt, options in (("cmaes", {}), ("random", {}), ("more-rls", {}),
                                  ("cmaes", {"samples": 12}))
             for seed in range(3)]
    report = run_sweep(specs, out, workers=2, progress=False)
    assert report.finished == len(specs)
    with open_results(out) as store:
        write_leaderboard(store, out)
        plots.write_plots(store, out / "plots")
    return out


def by_hand(out) -> dict:
    """aRT per (task, budget, optimizer, options, target) from the stored hit rows."""
    db = sqlite3.connect(results_path(out))
    runs = db.execute("SELECT id, task, budget, optimizer, options, episodes FROM runs "
                      "WHERE status='finished'").fetchall()
    spent: dict = {}
    succ: dict = {}
    for run_id, task, budget, opt, options, episodes in runs:
        for target, hit in db.execute("SELECT target, episodes FROM target_hits WHERE "
                                      "run_id=?", (run_id,)):
            k = (task, budget, opt, options, target)
            spent[k] = spent.get(k, 0) + (hit if hit is not None else episodes)
            succ[k] = succ.get(k, 0) + (hit is not None)
    db.close()
    return {k: spent[k] / succ[k] if succ[k] else math.inf for k in spent}


def test_leaderboard_equals_a_recomputation_by_hand_and_groups_by_budget(results):
    expected = by_hand(results)
    with open_results(results) as store:
        board = compute_leaderboard(store)
    # sphere-2 at two budgets: two boards, never mixed
    assert [(b.task, b.budget) for b in board.boards] == [
        ("rosenbrock-3", 300), ("sphere-2", 250), ("sphere-2", 500)]
    seen = 0
    for b in board.boards:
        for e in b.entries:
            options = '{"samples":12}' if e.options else "{}"
            for k, t in enumerate(b.ladder.targets):
                assert e.art[k] == pytest.approx(
                    expected[(b.task, b.budget, e.optimizer, options, t)], rel=1e-12)
                seen += 1
            assert e.runs == 3
        assert [e.rank for e in b.entries] == list(range(1, len(b.entries) + 1))
        heads = [e.art[b.ladder.headline_index] for e in b.entries]
        assert heads == sorted(heads)
    assert seen == len(expected)
    # the ladder separates optimisers: random reaches easy targets, not the headline
    sphere = board.boards[2]
    rnd = next(e for e in sphere.entries if e.optimizer == "random")
    assert rnd.hits[0] == 3 and rnd.hits[sphere.ladder.headline_index] == 0


def test_printed_csv_and_markdown_carry_the_same_numbers(results):
    expected = by_hand(results)
    rows = list(csv.DictReader(io.StringIO(leaderboard_of(results, "csv"))))
    assert len(rows) == len(expected)
    for row in rows:
        options = row["options"].replace(" ", "")
        want = expected[(row["task"], int(row["budget"]), row["optimizer"], options,
                         float(row["target"]))]
        assert float(row["aRT"]) == pytest.approx(want, rel=1e-12)
        assert (row["aRT_ci_low"] != "") == (row["headline"] == "1")
    md = (results / "leaderboard.md").read_text()
    with open_results(results) as store:
        assert md == format_leaderboard(compute_leaderboard(store), "md")
    assert "## sphere-2 (budget 250 episodes; instances 1 x seeds 0-2)" in md
    assert "**1e-08**" in md
    assert "configuration: unnamed (36 runs)" in md and "mujoco" in md


def test_plots_have_log_axes_and_the_ecdf_counts_run_target_pairs(results):
    names = sorted(p.name for p in (results / "plots").glob("*.png"))
    assert names == ["ecdf.png", "rosenbrock-3.png", "sphere-2_budget250.png",
                     "sphere-2_budget500.png"]
    with open_results(results) as store:
        boards = plots._boards(store)
        key = ("sphere-2", "{}", 500)
        fig = plots.learning_curve(store, key, boards[key])
        ax = fig.axes[0]
        assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
        ys = np.concatenate([line.get_ydata() for line in ax.get_lines()[:-1]])
        assert np.all(ys > 0)  # errors f - f*, not returns
        plt.close(fig)
        fig = plots.ecdf_figure(boards)
        assert len([a for a in fig.axes if a.get_visible()]) == len(boards) + 1  # + pooled
        assert all(a.get_xscale() == "log" for a in fig.axes if a.get_visible())
        plt.close(fig)
    # fraction of (run, target) pairs: 2 runs x 2 targets, hits at 5, 50 and one never
    xs = np.array([1, 5, 49, 50, 10**6])
    assert list(plots.runtime_fractions([[5, 50], [5, None]], xs)) == [0, 0.5, 0.5, 0.75, 0.75]


def test_a_sweep_with_another_configuration_is_refused(results, tmp_path):
    from suite.errors import ReachError

    with pytest.raises(ReachError, match="budget 100, the folder's runs of it have 250, 500"):
        run_sweep([RunSpec("sphere-2", "cmaes", 9, 100)], results, workers=1, progress=False)
    # the same sweep again resumes: everything is finished, nothing runs
    specs = [RunSpec("sphere-2", "cmaes", 0, 100)]
    run_sweep(specs, tmp_path, workers=1, progress=False)
    again = run_sweep(specs, tmp_path, workers=1, progress=False)
    assert again.skipped == 1 and again.finished == 0


def test_scaling_figure_reads_the_boards_of_a_family_across_dimensions(tmp_path):
    specs = [RunSpec(task, "cmaes", seed, 1500) for task in ("sphere-2", "sphere-4")
             for seed in (0, 1)]
    run_sweep(specs, tmp_path, workers=2, progress=False)
    assert [plots.family_of(t) for t in ("viapoint-20x5", "hole", "rosenbrock-15-noisy",
                                         "sphere-4")] == ["viapoint", "hole",
                                                          "rosenbrock-noisy", "sphere"]
    with open_results(tmp_path) as store:
        points = plots.scaling_points(store)
        board = compute_leaderboard(store)
        paths = plots.write_plots(store, tmp_path / "plots")
    (cmaes,) = points["sphere"].values()
    arts = {b.task: b.entries[0].art[b.ladder.headline_index] for b in board.boards}
    assert sorted((d, a) for d, a, *_ in cmaes) == [(2, arts["sphere-2"]), (4, arts["sphere-4"])]
    assert tmp_path / "plots" / "scaling.png" in paths
    assert plt.imread(tmp_path / "plots" / "scaling.png").shape[1] > 500
    assert not list((tmp_path / "plots").glob(".*partial*"))  # written whole, then renamed
