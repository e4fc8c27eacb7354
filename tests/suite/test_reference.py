"""The reference archive (suite/runner/reference/): cells of the committed v1 archive rerun
bit for bit on the machine that built it, a board merged from an archive equals the board
of the same runs in one folder, the archive's bytes repeat, refusals are one line."""

from __future__ import annotations

import dataclasses
import gzip
import json
import math
import shutil

import pytest

from more import OPTIMIZERS
from suite.cli import main
from suite.errors import ReachError
from suite.report.leaderboard import compute_leaderboard
from suite.report.tables import manifest_lines
from suite.runner import RunSpec, run_sweep
from suite.runner import reference as archive
from suite.runner.manifest import Manifest, machine, versions
from suite.runner.plan import SweepPlan
from suite.runner.protocol import PROTOCOLS, V1, Protocol, ProtocolBoard
from suite.runner.reference import (
    ArchiveStore,
    build,
    build_archive,
    differences,
    open_reference,
    reference_dir,
    reference_mark,
)
from suite.runner.store import open_results

# cheap cells of the committed archive (rosenbrock-8: microseconds per evaluation; a hole run
# of CMA-ES stops at 1 mm after about 2,000 episodes)
RERUN_CELLS = [("hole", 11, "cmaes"), ("rosenbrock-8", 11, "cmaes"), ("rosenbrock-8", 11, "bobyqa"),
               ("rosenbrock-8", 12, "more-ls-block"), ("rosenbrock-8", 11, "random")]
DETERMINISTIC = ("dim", "episodes", "iterations", "best_return", "final_return", "best_error",
                 "solved_at", "stop_reason", "hits")


@pytest.fixture(scope="module")
def v1_archive() -> ArchiveStore:
    return ArchiveStore(reference_dir("v1"))


def test_reference_cells_rerun_bit_for_bit(v1_archive, tmp_path):
    """Reruns the cells of RERUN_CELLS (one sweep) where the BLAS (libraries and kernels)
    and the versions of the libraries that decide the numbers are the archive's; skips, naming the
    differences, elsewhere (a fresh install may take newer releases). The CPU's name is
    not asked: the kernels follow its instruction set, which decides the rounding (the
    archive was built on an Intel Xeon; its cells repeat on an AMD EPYC with AVX-512, as
    the SkylakeX pins of tests/more/test_pinned_iterations.py do)."""
    here = {"versions": versions(), "machine": machine()}
    differ = [line for line in differences(here, v1_archive.manifest())
              if not line.startswith("The CPU ")]
    if differ:
        pytest.skip("; ".join(differ))
    stored = {}
    for task, instance, optimizer in RERUN_CELLS:
        [stored[(task, instance, optimizer)]] = v1_archive.runs(task=task, optimizer=optimizer,
                                                                instance=instance)
    specs = [RunSpec(t, o, V1.seeds[0], V1.board(t).budget, instance=k)
             for t, k, o in RERUN_CELLS]
    run_sweep(specs, tmp_path, workers=1, progress=False)
    with open_results(tmp_path) as store:
        reruns = {(r.key.task, r.key.instance, r.key.optimizer): r for r in store.runs()}
    for cell, old in stored.items():
        assert reruns[cell].key == old.key
        for field in DETERMINISTIC:  # wall and CPU times aside, every number of the summary
            assert getattr(reruns[cell].summary, field) == getattr(old.summary, field), (
                cell, field)


def test_the_committed_archive_covers_its_protocol_and_lists_what_is_missing(v1_archive):
    info = v1_archive.manifest()
    assert info["protocol"] == V1.as_dict()
    for task, n in info["rows"].items():
        assert len(v1_archive.runs(task=task)) == n
    for row in v1_archive.runs():
        board = V1.board(row.key.task)
        assert row.finished and row.key.budget == board.budget
        assert row.key.instance in board.instances and row.key.seed in V1.seeds
    have = {(r.key.task, r.key.optimizer) for r in v1_archive.runs()}
    for cell in info["missing"]:
        assert cell["runs"] < cell["expected"] and cell["reason"]
        assert (cell["runs"] > 0) == ((cell["task"], cell["optimizer"]) in have)


TINY = Protocol("t1", "a test protocol", (ProtocolBoard("sphere-2", 300, (11, 12), (), 1e-8),
                                          ProtocolBoard("rosenbrock-3", 300, (11,), (), 1e-8)))


def _protocol_sweep(optimizers: list[str], out) -> None:
    from suite.runner.config import OptimizerChoice

    specs = TINY.config([OptimizerChoice(o) for o in optimizers]).runs()
    run_sweep(SweepPlan(specs, Manifest.of("t1", "", specs, protocol="t1")),
              out, workers=1, progress=False)


def _comparable(board, mark: str) -> list:
    """The boards' entries with their source and the measured times left out."""
    out = []
    for b in board.boards:
        entries = [dataclasses.replace(e, source="", cpu_per_episode=0.0,
                                       seconds_to_headline=0.0) for e in b.entries]
        out.append((b.task, b.budget, b.instances, b.seeds, entries))
    pooled = [(e.rank, e.label.removesuffix(mark), e.score, e.boards_solved,
               dict(e.ratios)) for e in board.pooled]
    return [out, pooled]


def test_a_board_merged_from_the_archive_equals_the_board_of_one_folder(tmp_path, monkeypatch):
    monkeypatch.setitem(PROTOCOLS, "t1", TINY)
    reference, user, one = tmp_path / "ref", tmp_path / "user", tmp_path / "one"
    _protocol_sweep(["cmaes", "random"], reference)
    report = build_archive(reference, tmp_path / "archive", "t1", command="test")
    assert (report.added, report.rows) == (6, {"sphere-2": 4, "rosenbrock-3": 2})
    shutil.copytree(reference, one)
    _protocol_sweep(["more-ls-block"], user)
    _protocol_sweep(["more-ls-block"], one)  # the same runs added to the reference's folder
    mark = reference_mark("t1")
    merged, warnings = open_reference(user, [tmp_path / "archive"])
    with merged, open_results(one) as store:
        assert warnings == []  # one machine, one set of versions
        board = compute_leaderboard(merged)
        assert _comparable(board, mark) == _comparable(compute_leaderboard(store), mark)
        labels = [e.label for e in board.boards[0].entries]
        assert sorted(labels) == ["cmaes [ref t1]", "more-ls-block", "random [ref t1]"]
        assert "reference: rows marked [ref t1] are 6 runs" in "\n".join(
            manifest_lines(board.manifest))
        # the archive's rows carry the reference folder's measured times
        ref_rows = {r.key.optimizer: r for r in merged.runs(task="rosenbrock-3") if r.source}
        assert {r.source for r in ref_rows.values()} == {"ref t1"}  # a field, not the name
        with open_results(reference) as ref_store:
            for r in ref_store.runs(task="rosenbrock-3"):
                assert ref_rows[r.key.optimizer].summary.time_total == r.summary.time_total
    # archiving the folder again adds nothing and writes the same bytes
    files = sorted((tmp_path / "archive").glob("*.jsonl.gz"))
    before = [f.read_bytes() for f in files]
    again = build_archive(reference, tmp_path / "archive", "t1")
    assert (again.added, again.kept) == (0, 6)
    assert [f.read_bytes() for f in files] == before
    assert gzip.decompress(before[0]).count(b"\n") == 2  # rosenbrock-3: 2 runs, one line each
    assert all(math.isfinite(r.summary.time_total) for r in ArchiveStore(tmp_path /
                                                                         "archive").runs())



def test_an_optimiser_that_leaves_the_registry_leaves_the_archive(tmp_path, monkeypatch):
    monkeypatch.setitem(PROTOCOLS, "t1", TINY)
    _protocol_sweep(["cmaes", "random"], tmp_path / "ref")
    build_archive(tmp_path / "ref", tmp_path / "archive", "t1")
    # a variant removed from the roster (a filtered copy: the registry's order stays as it is)
    fewer = {k: v for k, v in OPTIMIZERS.items() if k != "random"}
    monkeypatch.setattr(archive.build, "OPTIMIZERS", fewer)
    monkeypatch.setattr(archive.roster, "OPTIMIZERS", fewer)
    report = build_archive(tmp_path / "ref", tmp_path / "archive", "t1")
    assert (report.added, report.kept, report.dropped) == (0, 3, 3)
    assert report.rows == {"sphere-2": 2, "rosenbrock-3": 1}
    assert {r.key.optimizer for r in ArchiveStore(tmp_path / "archive").runs()} == {"cmaes"}
    assert not any(c["optimizer"] == "random" for c in report.missing)


def test_replace_swaps_an_optimisers_rows_for_the_folders(tmp_path, monkeypatch):
    """After a default changes: the named optimiser's rows all come from the new folder,
    the cells it lacks become missing, every other row stays."""
    monkeypatch.setitem(PROTOCOLS, "t1", TINY)
    _protocol_sweep(["cmaes", "random"], tmp_path / "ref")
    build_archive(tmp_path / "ref", tmp_path / "archive", "t1")
    _protocol_sweep(["random"], tmp_path / "new")
    with open_results(tmp_path / "new") as store:  # the new rows carry the new folder's times
        new_times = {r.key: r.summary.time_total for r in store.runs()}
    with open_results(tmp_path / "ref") as store:
        ref_times = {r.key: r.summary.time_total for r in store.runs()}
    report = build_archive(tmp_path / "new", tmp_path / "archive", "t1", replace=["random"])
    assert (report.added, report.kept, report.replaced) == (3, 0, 3)
    rows = {r.key: r.summary.time_total for r in ArchiveStore(tmp_path / "archive").runs()}
    assert {k: t for k, t in rows.items() if k.optimizer == "random"} == new_times
    assert {k: t for k, t in rows.items() if k.optimizer == "cmaes"} == {
        k: t for k, t in ref_times.items() if k.optimizer == "cmaes"}
    # a folder without cmaes replacing it: its cells become missing, "not built yet"
    report = build_archive(tmp_path / "new", tmp_path / "archive", "t1", replace=["cmaes"])
    assert (report.added, report.kept, report.replaced) == (0, 3, 3)
    assert report.rows == {"sphere-2": 2, "rosenbrock-3": 1}
    assert {(c["task"], c["reason"]) for c in report.missing if c["optimizer"] == "cmaes"} == {
        ("sphere-2", "not built yet"), ("rosenbrock-3", "not built yet")}
    with pytest.raises(ReachError, match=r"unknown optimiser in --replace 'cmaess'; did you m"):
        build_archive(tmp_path / "new", tmp_path / "archive", "t1", replace=["cmaess"])


def test_a_build_records_the_commit_it_started_from(tmp_path, monkeypatch):
    """The repository's archive lives in the checkout, so its own board files make the tree
    dirty once written: the build's commit is read before (every entry said -dirty)."""
    monkeypatch.setitem(PROTOCOLS, "t1", TINY)
    _protocol_sweep(["random"], tmp_path / "ref")
    written = []  # the commit reads "-dirty" once a board file is written
    monkeypatch.setattr(build, "git_commit", lambda: "c0ffee" + ("-dirty" if written else ""))
    real_write = build.write_whole
    monkeypatch.setattr(build, "write_whole",
                        lambda *a, **k: (written.append(a[0]), real_write(*a, **k))[1])
    build_archive(tmp_path / "ref", tmp_path / "archive", "t1")
    assert written  # the boards were written, then the manifest
    info = json.loads((tmp_path / "archive" / "manifest.json").read_text(encoding="utf-8"))
    assert info["builds"][-1]["commit"] == "c0ffee"
    assert "built_with_uncommitted_changes" not in info["builds"][-1]


def test_replace_limited_to_boards_keeps_the_rows_on_the_others(tmp_path, monkeypatch):
    """``boards``: a default that changed at some dimensions only rebuilds those boards; the
    optimiser's rows on the other boards stay, every other optimiser's too."""
    monkeypatch.setitem(PROTOCOLS, "t1", TINY)
    _protocol_sweep(["cmaes", "random"], tmp_path / "ref")
    build_archive(tmp_path / "ref", tmp_path / "archive", "t1")
    before = {r.key: r.summary.time_total for r in ArchiveStore(tmp_path / "archive").runs()}
    _protocol_sweep(["random"], tmp_path / "new")
    with open_results(tmp_path / "new") as store:
        new_times = {r.key: r.summary.time_total for r in store.runs()}
    report = build_archive(tmp_path / "new", tmp_path / "archive", "t1", replace=["random"],
                           boards=["sphere-2"])
    # random's two sphere-2 rows swapped, its rosenbrock-3 row kept (the folder's is equal
    # in key, so it counts as already archived)
    assert (report.added, report.kept, report.replaced) == (2, 1, 2)
    after = {r.key: r.summary.time_total for r in ArchiveStore(tmp_path / "archive").runs()}
    assert after.keys() == before.keys()
    for key, t in after.items():
        swapped = key.optimizer == "random" and key.task == "sphere-2"
        assert t == (new_times[key] if swapped else before[key]), key
    with pytest.raises(ReachError, match=r"^--boards: limits --replace to some boards"):
        build_archive(tmp_path / "new", tmp_path / "archive", "t1", boards=["sphere-2"])
    with pytest.raises(ReachError, match=r"unknown board in --boards \(protocol t1\) 'sphere2'; "
                                         r"did you mean 'sphere-2'"):
        build_archive(tmp_path / "new", tmp_path / "archive", "t1", replace=["random"],
                      boards=["sphere2"])


def test_refusals_and_warnings_are_one_line(tmp_path, capsys):
    run_sweep([RunSpec("sphere-2", "cmaes", 0, 200)], tmp_path / "adhoc", workers=1,
              progress=False)
    for argv, expected in [
        (["leaderboard", str(tmp_path / "adhoc"), "--reference", "v1"],
         "--reference v1: the folder holds runs of no protocol"),
        (["archive", str(tmp_path / "adhoc"), "--out", str(tmp_path / "a")],
         "holds runs of no protocol, not of 'v1'"),
        (["run", "v1", "--seeds", "3"], "--seeds: protocol v1 fixes its instances, seeds"),
        (["run", "v1", "--tasks", "viapont"], "unknown task of protocol v1 'viapont'"),
        (["leaderboard", str(tmp_path / "adhoc"), "--page", str(tmp_path / "p")],
         "--page: only with --reference"),
    ]:
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and expected in err, err
    folder = {"versions": {"numpy": "1.0", "python": "3"}, "machine": {"cpu": "A", "blas": "b"}}
    archive = {"versions": {"numpy": "2.0", "python": "4"}, "machine": {"cpu": "A", "blas": "c"}}
    across = ("Numbers repeat bit for bit only on one machine; across machines, compare the "
              "statistics (ranks and ratios of aRT), not single numbers.")
    assert differences(folder, archive) == [
        f"The library versions differ from the reference archive: numpy 1.0 (archive "
        f"2.0). {across}",
        f"The BLAS differs from the reference archive: b (archive c). {across}"]


def test_one_rule_of_comparability_by_hand():
    """comparable(): the libraries of the second manifest whose versions differ (python
    aside), then the CPU model and the BLAS (in any order of its libraries)."""
    from suite.runner.manifest import comparable

    a = {"versions": {"numpy": "1.0", "python": "3", "scipy": "1"},
         "machine": {"cpu": "A", "blas": "x; y"}}
    b = {"versions": {"numpy": "2.0", "python": "4", "scipy": "1"},
         "machine": {"cpu": "B", "blas": "y; x"}}
    assert comparable(a, b) == ["numpy", "CPU"]
    assert comparable(a, b, machine=False) == ["numpy"]
    assert comparable(a, a) == []
