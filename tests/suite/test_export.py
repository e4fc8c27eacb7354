"""Exports: the IOHprofiler folders read back by iohinspector, the per-iteration CSV."""

from __future__ import annotations

import csv
import math

import iohinspector
import pytest

from suite.cli import main
from suite.report.export import CSV_COLUMNS, improvements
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
            hit = row.summary.hits[0.1 if row.key.task == "hole" else 1.0]
            if hit is not None:  # the first line at or below a target is its first hit
                first = next(e for e, y in zip(mine["evaluations"], mine["raw_y"],
                                               strict=True) if y <= (0.1 if row.key.task
                                                                     == "hole" else 1.0))
                assert first == hit


def test_improvements_lead_with_episode_one():
    from suite.runner.records import IterationRecord

    def rec(i, episodes, error, at):
        return IterationRecord(i, episodes, 0, 0, 0, error, at, error, 0, 0, 0, 0)

    steps = improvements([rec(0, 10, math.inf, 3), rec(1, 20, 0.5, 14), rec(2, 30, 0.7, 21),
                          rec(3, 40, 0.2, 31)])
    assert steps == [(1, math.inf), (14, 0.5), (31, 0.2)]
    assert improvements([rec(0, 10, 0.3, 1)]) == [(1, 0.3)]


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
