"""Exports: the IOHprofiler folders read back by iohinspector, the per-iteration CSV."""

from __future__ import annotations

import csv
import json
import math
from itertools import pairwise

import iohinspector
import pytest

from suite.cli import main
from suite.objectives import ladder
from suite.report.export import CSV_COLUMNS, improvements
from suite.report.leaderboard import compute_leaderboard
from suite.report.performance import art
from suite.runner import RunSpec, run_sweep
from suite.runner.store import open_results

# one seed on each of two instances: IOH's instance is the task's instance
SPECS = [RunSpec(task, opt, seed, budget, instance=seed + 1)
         for task, budget in (("sphere-3", 300), ("hole", 120))
         for opt in ("cmaes", "more-rls") for seed in (0, 1)]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    assert run_sweep(SPECS, out, workers=2, progress=False).finished == len(SPECS)
    return out


def _blocks(dat):
    """The ``(evaluations, raw_y)`` lines of each block of an IOH ``.dat`` file, in order."""
    blocks = []
    for line in dat.read_text().splitlines():
        if line == "evaluations raw_y":
            blocks.append([])
        else:
            e, y = line.split()
            blocks[-1].append((int(e), float(y)))
    return blocks


def test_ioh_export_reads_back_with_iohinspector(results, capsys):
    assert main(["export", str(results), "--format", "ioh"]) == 0
    manager = iohinspector.DataManager()
    for folder in sorted((results / "ioh").iterdir()):
        manager.add_folder(str(folder))
    overview = manager.overview
    assert overview.height == len(SPECS)
    assert set(overview["algorithm_name"]) == {"cmaes", "more-rls"}
    assert set(overview["function_name"]) == {"sphere-3", "hole"}
    data = manager.load(monotonic=True, include_meta_data=True)
    with open_results(results) as store:
        for row in store.runs():
            mine = data.filter(
                (data["algorithm_name"] == row.key.optimizer)
                & (data["function_name"] == row.key.task)
                & (data["instance"] == row.key.instance))
            # the last improvement is the run's best error, at the episode that had it
            assert mine["raw_y"].to_list()[-1] == pytest.approx(row.best_error, rel=1e-9)
            assert mine["evaluations"].to_list()[0] == 1
            assert mine["evals"].unique().to_list() == [row.summary.episodes]


def _ioh_blocks(results):
    """``{(algorithm, function, instance): block lines}`` of the written ``.dat`` files,
    read through their meta files (a block per run, in the order of ``runs``)."""
    out = {}
    for meta_path in sorted((results / "ioh").glob("*/IOHprofiler_f*.json")):
        meta = json.loads(meta_path.read_text())
        (scenario,) = meta["scenarios"]
        blocks = _blocks(meta_path.parent / scenario["path"])
        assert len(blocks) == len(scenario["runs"])
        for run, block in zip(scenario["runs"], blocks, strict=True):
            key = (meta["algorithm"]["name"], meta["function_name"], run["instance"])
            assert key not in out  # one seed per instance here: the instance names the run
            out[key] = block
    return out


def test_ioh_first_line_at_a_target_is_the_suites_first_hit(results, capsys):
    assert main(["export", str(results), "--format", "ioh"]) == 0
    blocks = _ioh_blocks(results)
    checked = hidden = 0
    with open_results(results) as store:
        rows = store.runs()
        assert len(blocks) == len(rows) == len(SPECS)
        for row in rows:
            block = blocks[(row.key.optimizer, row.key.task, row.key.instance)]
            evals, ys = [e for e, _ in block], [y for _, y in block]
            # sorted by evaluation, one line each, strictly improving, led by evaluation 1
            assert evals[0] == 1 and all(a < b for a, b in pairwise(evals))
            assert all(a > b for a, b in pairwise(ys)), block
            assert ys[-1] == row.best_error and evals[-1] <= row.summary.episodes
            bests = {r.error_episode for r in store.iterations(row.id)}
            for target in ladder(row.key.task).targets:
                hit = row.summary.hits[target]
                first = next((e for e, y in block if y <= target), None)
                assert first == hit, (row.key.label(), target, block)
                checked += 1
                hidden += hit is not None and hit not in bests
    assert checked == 2 * 2 * (len(ladder("sphere-3").targets) + len(ladder("hole").targets))
    assert hidden  # some first hits were not their iteration's best episode (stored as such)


def test_ioh_ert_is_the_suites_art_for_every_target(results, capsys):
    assert main(["export", str(results), "--format", "ioh"]) == 0
    manager = iohinspector.DataManager()
    for folder in sorted((results / "ioh").iterdir()):
        manager.add_folder(str(folder))
    data = manager.load(monotonic=True, include_meta_data=True)
    evals = dict(zip(manager.overview["data_id"], manager.overview["evals"], strict=True))
    with open_results(results) as store:
        board = compute_leaderboard(store)
        rows = store.runs()
    cells = 0
    for b in board.boards:
        targets = list(b.ladder.targets)
        for e in b.entries:
            mine = data.filter((data["algorithm_name"] == e.label)
                               & (data["function_name"] == b.task))
            # iohinspector's fixed-target alignment: each run's first evaluation at or below
            # each target (inf where none; the targets ascending, as its as-of join needs);
            # IOH's ERT counts an unsuccessful run's evals
            hits = iohinspector.align_data(mine, sorted(targets), group_cols=["data_id"],
                                           x_col="raw_y", y_col="evaluations",
                                           silence_warning=True)
            runs = [r for r in rows if r.key.task == b.task and r.key.optimizer == e.label]
            assert hits["data_id"].n_unique() == len(runs) == 2
            for k, target in enumerate(targets):
                at = hits.filter(hits["raw_y"] == target)
                assert at.height == len(runs)
                firsts = dict(zip(at["data_id"], at["evaluations"], strict=True))
                successes = sum(math.isfinite(h) for h in firsts.values())
                spent = sum(h if math.isfinite(h) else evals[d] for d, h in firsts.items())
                ert = spent / successes if successes else math.inf
                suite_art = e.art[k]
                assert suite_art == art([r.summary.hits[target] for r in runs],
                                        [r.summary.episodes for r in runs])
                assert ert == suite_art, (b.task, e.label, target)
                cells += 1
    assert cells == 2 * (len(ladder("sphere-3").targets) + len(ladder("hole").targets))


def test_improvements_lead_with_episode_one():
    from suite.runner.records import IterationRecord

    def rec(i, episodes, error, at):
        return IterationRecord(i, episodes, 0, 0, 0, error, at, error, 0, 0, 0, 0)

    steps = improvements([rec(0, 10, math.inf, 3), rec(1, 20, 0.5, 14), rec(2, 30, 0.7, 21),
                          rec(3, 40, 0.2, 31)])
    assert steps == [(1, math.inf), (14, 0.5), (31, 0.2)]
    assert improvements([rec(0, 10, 0.3, 1)]) == [(1, 0.3)]


def test_improvements_hold_the_first_hits_the_iteration_bests_hide():
    from suite.runner.records import IterationRecord

    def rec(i, episodes, error, at):
        return IterationRecord(i, episodes, 0, 0, 0, error, at, error, 0, 0, 0, 0)

    # episode 2 reached targets 10 and 1 first, but episode 4 was its iteration's best;
    # episode 12 reached 0.1 in the iteration whose best is 13
    records = [rec(0, 5, 0.5, 4), rec(1, 10, 0.7, 8), rec(2, 15, 0.05, 13)]
    hits = {10.0: 2, 1.0: 2, 0.1: 12, 0.01: None}
    assert improvements(records, hits) == [(1, math.inf), (2, 1.0), (4, 0.5), (12, 0.1),
                                           (13, 0.05)]
    # a hit at an iteration's best episode adds nothing; nor does one at episode 1 below it
    assert improvements([rec(0, 5, 3.0, 1)], {10.0: 1, 1.0: None}) == [(1, 3.0)]
    assert improvements([rec(0, 5, 0.5, 3)], {10.0: 1, 1.0: 3}) == [(1, 10.0), (3, 0.5)]
    # an error equal to a target later than its hit is no improvement
    assert improvements([rec(0, 5, 1.0, 4)], {1.0: 2}) == [(1, math.inf), (2, 1.0)]


def test_csv_export_has_one_row_per_iteration(results, tmp_path, capsys):
    out = tmp_path / "it.csv"
    assert main(["export", str(results), "--format", "csv", "--out", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    with open_results(results) as store:
        total = sum(len(store.iterations(r.id)) for r in store.runs())
    assert len(rows) == total and tuple(rows[0]) == CSV_COLUMNS


def test_export_errors_are_one_line(tmp_path, capsys):
    assert main(["export", str(tmp_path / "nowhere")]) == 2
    assert main(["export", str(tmp_path), "--format", "xml"]) == 2
    err = capsys.readouterr().err
    assert "no such results folder" in err and "invalid choice: 'xml'" in err
