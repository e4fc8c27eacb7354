"""The SQLite results store: schema version, restart of unfinished runs, best runs."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from suite.errors import ReachError
from suite.runner.store import (
    SCHEMA_VERSION,
    IterationRecord,
    ResultsStore,
    RunKey,
    RunSummary,
    best_per_task,
    canonical_options,
    open_results,
    results_path,
)


def _record(i: int, best: float) -> IterationRecord:
    return IterationRecord(iteration=i, episodes=8 * (i + 1), best_return=best,
                           mean_return=best - 1, best_so_far=best, solved_at=None,
                           mean_norm=1.0, sigma=0.5, entropy=-1.0, wall_time=0.01 * i)


def _finish(store: ResultsStore, key: RunKey, best: float, theta: np.ndarray) -> int:
    run_id = store.start_run(key, {"suite": "test"})
    store.finish_run(run_id, RunSummary("finished", dim=len(theta), episodes=16, iterations=2,
                                        best_return=best, final_return=best - 1,
                                        best_theta=theta),
                     [_record(0, best - 0.5), _record(1, best)])
    return run_id


def test_new_file_has_schema_version_and_wal(tmp_path):
    with open_results(tmp_path / "out", create=True):
        pass
    db = sqlite3.connect(results_path(tmp_path / "out"))
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_other_schema_version_is_refused_with_one_line(tmp_path):
    path = tmp_path / "results.sqlite"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE runs (x)")
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    db.commit()
    db.close()
    for readonly in (False, True):
        with pytest.raises(ReachError, match="schema version") as err:
            ResultsStore(path, readonly=readonly)
        assert "\n" not in str(err.value) and str(path) in str(err.value)


def test_not_a_database_is_refused(tmp_path):
    path = tmp_path / "results.sqlite"
    path.write_text("this is not sqlite, but long enough to look like a header......" * 4)
    with pytest.raises(ReachError, match="not a results file"):
        ResultsStore(path)


def test_restart_deletes_partial_iterations_and_keeps_the_id(tmp_path):
    store = open_results(tmp_path, create=True)
    key = RunKey("sphere-4", "cmaes", canonical_options({}), 3, 100)
    run_id = store.start_run(key, {"suite": "test"})
    store.add_iterations(run_id, [_record(0, -2.0), _record(1, -1.0)])
    assert store.status(key) == "running" and len(store.iterations(run_id)) == 2
    again = store.start_run(key, {"suite": "test"})
    assert again == run_id and store.iterations(run_id) == []
    assert store.status(key) == "running" and store.finished_keys() == set()
    store.close()


def test_failed_transaction_leaves_nothing(tmp_path):
    store = open_results(tmp_path, create=True)
    key = RunKey("sphere-4", "cmaes", "{}", 0, 100)
    run_id = store.start_run(key, {})
    with pytest.raises(sqlite3.IntegrityError):  # duplicate iteration index rolls back all
        store.add_iterations(run_id, [_record(0, -2.0), _record(0, -1.0)])
    assert store.iterations(run_id) == []
    store.close()


def test_best_runs_roundtrip_theta_and_order(tmp_path):
    store = open_results(tmp_path, create=True)
    rng = np.random.default_rng(0)
    thetas = {}
    for seed, best in [(0, -3.0), (1, -1.0), (2, -2.0)]:
        thetas[seed] = rng.standard_normal(5)
        _finish(store, RunKey("viapoint", "cmaes", "{}", seed, 100), best, thetas[seed])
    _finish(store, RunKey("viapoint", "more-rls", canonical_options({"epsilon": 0.3}), 0, 100),
            -0.5, np.ones(5))
    unfinished = store.start_run(RunKey("viapoint", "random", "{}", 0, 100), {})
    store.add_iterations(unfinished, [_record(0, 10.0)])
    store.close()

    with open_results(tmp_path) as ro:  # read-only, as rendering opens it
        runs = ro.best_runs(task="viapoint", optimizer="cmaes")
        assert [r.seed for r in runs] == [1, 2, 0]  # best return first
        for r in runs:
            assert r.theta.dtype == np.float64
            np.testing.assert_array_equal(r.theta, thetas[r.seed])
        all_runs = ro.best_runs()
        assert {r.optimizer for r in all_runs} == {"cmaes", "more-rls"}  # unfinished left out
        rls = ro.best_runs(optimizer="more-rls")[0]
        assert rls.options == {"epsilon": 0.3} and rls.best_return == -0.5
        best = best_per_task(all_runs)
        assert best[("viapoint", "cmaes")].seed == 1


def test_missing_results_folder_is_a_clear_error(tmp_path):
    with pytest.raises(ReachError, match="no such results folder"):
        open_results(tmp_path / "nowhere")
    with pytest.raises(ReachError, match="no results file"):
        open_results(tmp_path)
