"""The SQLite results store: schema (version and tables), restarts, hits, manifest, errors."""

from __future__ import annotations

import math
import sqlite3

import numpy as np
import pytest

from suite.errors import ReachError
from suite.runner import records, store
from suite.runner.records import (
    IterationRecord,
    RunKey,
    RunSummary,
    best_per_task,
    canonical_options,
)
from suite.runner.store import (
    EXPECTED_COLUMNS,
    SCHEMA_VERSION,
    ResultsStore,
    open_results,
    results_path,
)


def _key(task="sphere-4", optimizer="cmaes", seed=0, budget=100, options=None,
         objective=None) -> RunKey:
    return RunKey(task, optimizer, canonical_options(options), canonical_options(objective),
                  seed, budget)


def _record(i: int, best: float, error: float = math.inf) -> IterationRecord:
    return IterationRecord(iteration=i, episodes=8 * (i + 1), best_return=best,
                           mean_return=best - 1, best_so_far=best, error=error,
                           error_episode=8 * i + 1, error_so_far=error, mean_norm=1.0,
                           sigma=0.5, entropy=-1.0, wall_time=0.01 * i)


def _finish(store: ResultsStore, key: RunKey, best: float, theta: np.ndarray,
            hits: dict | None = None) -> int:
    run_id = store.start_run(key, {"suite": "test"})
    store.finish_run(run_id, RunSummary("finished", dim=len(theta), episodes=16, iterations=2,
                                        best_return=best, final_return=best - 1,
                                        best_error=0.5, best_theta=theta, hits=hits or {}),
                     [_record(0, best - 0.5), _record(1, best, 0.5)])
    return run_id


def test_new_file_has_schema_version_wal_and_the_tables_of_the_records(tmp_path):
    with open_results(tmp_path / "out", create=True):
        pass
    db = sqlite3.connect(results_path(tmp_path / "out"))
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    for table, columns in EXPECTED_COLUMNS.items():
        assert tuple(r[1] for r in db.execute(f"PRAGMA table_info({table})")) == columns
    # the iteration table's columns are the record's fields, in order
    assert EXPECTED_COLUMNS["iterations"][1:] == tuple(IterationRecord.__dataclass_fields__)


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


def test_a_foreign_schema_with_the_right_version_is_refused(tmp_path):
    path = tmp_path / "results.sqlite"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE runs (id INTEGER PRIMARY KEY, task TEXT)")
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
    db.commit()
    db.close()
    with pytest.raises(ReachError, match="table 'runs' differs from this schema") as err:
        ResultsStore(path)
    assert "missing columns optimizer" in str(err.value) and "\n" not in str(err.value)


def test_a_missing_table_is_refused(tmp_path):
    with open_results(tmp_path, create=True):
        pass
    db = sqlite3.connect(results_path(tmp_path))
    db.execute("DROP TABLE target_hits")
    db.commit()
    db.close()
    with pytest.raises(ReachError, match="no table 'target_hits'"):
        open_results(tmp_path)


def test_not_a_database_is_refused(tmp_path):
    path = tmp_path / "results.sqlite"
    path.write_text("this is not sqlite, but long enough to look like a header......" * 4)
    with pytest.raises(ReachError, match="not a readable results file"):
        ResultsStore(path)


def test_a_corrupted_file_is_one_line_naming_it(tmp_path):
    store = open_results(tmp_path, create=True)
    for seed in range(40):
        _finish(store, _key(seed=seed), -1.0, np.arange(200.0))
    store.close()
    path = results_path(tmp_path)
    data = bytearray(path.read_bytes())
    page = 4096
    for offset in range(2 * page, len(data), page):  # wreck every page after the schema's
        data[offset:offset + 64] = b"\xff" * 64
    path.write_bytes(bytes(data))
    with pytest.raises(ReachError) as err:
        with open_results(tmp_path) as ro:
            ro.runs()
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_restart_deletes_partial_iterations_and_keeps_the_id(tmp_path):
    store = open_results(tmp_path, create=True)
    key = _key(seed=3)
    run_id = store.start_run(key, {"suite": "test"})
    store.add_iterations(run_id, [_record(0, -2.0), _record(1, -1.0)])
    assert store.status(key) == "running" and len(store.iterations(run_id)) == 2
    again = store.start_run(key, {"suite": "test"})
    assert again == run_id and store.iterations(run_id) == []
    assert store.status(key) == "running" and store.finished_keys() == set()
    store.close()


def test_failed_transaction_leaves_nothing_and_is_one_line(tmp_path):
    store = open_results(tmp_path, create=True)
    run_id = store.start_run(_key(), {})
    with pytest.raises(ReachError, match="results file error"):  # duplicate index: rollback
        store.add_iterations(run_id, [_record(0, -2.0), _record(0, -1.0)])
    assert store.iterations(run_id) == []
    store.close()


def test_records_hits_and_thetas_roundtrip(tmp_path):
    store = open_results(tmp_path, create=True)
    rng = np.random.default_rng(0)
    thetas = {}
    for seed, best in [(0, -3.0), (1, -1.0), (2, -2.0)]:
        thetas[seed] = rng.standard_normal(5)
        _finish(store, _key("viapoint", seed=seed), best, thetas[seed],
                hits={0.1: 40 + seed, 0.01: None})
    _finish(store, _key("viapoint", "more-rls", options={"epsilon": 0.3},
                        objective={"learn_goal": True}), -0.5, np.ones(5))
    unfinished = store.start_run(_key("viapoint", "random"), {})
    store.add_iterations(unfinished, [_record(0, 10.0)])
    store.close()

    with open_results(tmp_path) as ro:  # read-only, as rendering opens it
        rows = ro.runs(task="viapoint", optimizer="cmaes")
        assert [r.key.seed for r in rows] == [0, 1, 2]
        for r in rows:
            assert r.summary.best_theta.dtype == np.float64
            np.testing.assert_array_equal(r.summary.best_theta, thetas[r.key.seed])
            assert r.summary.hits == {0.1: 40 + r.key.seed, 0.01: None}
            assert r.spent_until(0.1) == 40 + r.key.seed and r.spent_until(0.01) == 16
            assert [i.error for i in ro.iterations(r.id)] == [math.inf, 0.5]
        rls = ro.runs(optimizer="more-rls")[0]
        assert rls.key.options_dict == {"epsilon": 0.3}
        assert rls.key.objective_options_dict == {"learn_goal": True}
        best = best_per_task(ro.runs())
        assert set(best) == {("viapoint", "cmaes"), ("viapoint", "more-rls")}  # unfinished out
        assert best[("viapoint", "cmaes")].key.seed == 1


def test_manifest_roundtrip(tmp_path):
    with open_results(tmp_path, create=True) as store:
        assert store.manifest() == {}
        store.write_manifest({"config": "quick", "runs": [{"seed": 1}]})
    with open_results(tmp_path) as ro:
        assert ro.manifest() == {"config": "quick", "runs": [{"seed": 1}]}


def test_missing_results_folder_is_a_clear_error(tmp_path):
    with pytest.raises(ReachError, match="no such results folder"):
        open_results(tmp_path / "nowhere")
    with pytest.raises(ReachError, match="no results file"):
        open_results(tmp_path)


def test_store_exports_no_record_class():
    """The records live in suite.runner.records; the store names only what it defines."""
    assert not set(store.__all__) & set(records.__all__)
    assert all(getattr(store, name).__module__ == store.__name__ for name in store.__all__
               if callable(getattr(store, name)))
