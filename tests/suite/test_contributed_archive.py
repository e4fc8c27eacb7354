"""Contributed archives (issue 39): anyone's protocol runs, of any optimiser, from any
machine, written by ``reach archive --contributed NAME`` and merged beside the repository's
archive, each row marked with its source; refused only for another protocol or a changed
instance."""

from __future__ import annotations

import json

import pytest
from test_code_fingerprint import PLUGIN as STEP_PLUGIN

from suite.cli import main
from suite.errors import ReachError
from suite.report.leaderboard import compute_leaderboard
from suite.report.tables import manifest_lines
from suite.runner import run_sweep
from suite.runner.config import OptimizerChoice
from suite.runner.manifest import Manifest, machine
from suite.runner.plan import SweepPlan
from suite.runner.protocol import PROTOCOLS, Protocol, ProtocolBoard
from suite.runner.reference import ArchiveStore, build_archive, open_reference
from suite.runner.store import ResultsStore, open_results

TINY = Protocol("t1", "a tiny protocol of the tests", (
    ProtocolBoard("sphere-2", 200, (11, 12), (), 1e-8),
    ProtocolBoard("rosenbrock-3", 300, (11,), (), 1e-8)))

PLUGIN = STEP_PLUGIN.format(shrink=0.9)  # a user's greedy step search (test_code_fingerprint)
OTHER_MACHINE = {"cpu": "Some Other CPU @ 3.0GHz", "architecture": "aarch64", "cores": 64,
                 "blas": "openblas 0.3.9 (neoversen1, 64 threads)"}


@pytest.fixture
def tiny(monkeypatch, tmp_path):
    monkeypatch.setitem(PROTOCOLS, "t1", TINY)
    (tmp_path / "greedy39.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))  # the sweep's worker processes
    return tmp_path


def _sweep(choices: list[OptimizerChoice], out) -> None:
    specs = TINY.config(choices).runs()
    run_sweep(SweepPlan(specs, Manifest.of("t1", "", specs, protocol="t1")),
              out, workers=1, progress=False)


def _edit_manifest(folder, **fields) -> None:
    store = ResultsStore(folder / "results.sqlite")
    try:
        store.write_manifest({**store.manifest(), **fields})
    finally:
        store.close()


def test_a_contributed_archive_from_another_machine_merges_beside_the_repositorys(tiny):
    _sweep([OptimizerChoice("cmaes"), OptimizerChoice("random")], tiny / "ref")
    build_archive(tiny / "ref", tiny / "repo", "t1")
    mine = tiny / "mine"
    _sweep([OptimizerChoice("greedy39:make"), OptimizerChoice("cmaes", {"samples": 8})],
           mine)
    _edit_manifest(mine, machine=OTHER_MACHINE)
    # the repository's kind of archive takes runs of its own BLAS and registered defaults
    with pytest.raises(ReachError, match="The BLAS differs from the reference archive"):
        build_archive(mine, tiny / "repo", "t1")
    report = build_archive(mine, tiny / "alice", "t1", contributor_name="alice")
    assert (report.added, report.ignored) == (6, 0)  # a plug-in and non-default options
    assert report.rows == {"sphere-2": 4, "rosenbrock-3": 2}
    assert report.missing == []  # the cells of the optimisers it holds are all there
    info = json.loads((tiny / "alice" / "manifest.json").read_text())
    assert info["source"] == {"kind": "contributed", "name": "alice"}
    assert info["builds"][-1]["machine"] == OTHER_MACHINE and info["machine"] == OTHER_MACHINE
    assert set(info["instances"]) == {"sphere-2/11", "sphere-2/12", "rosenbrock-3/11"}
    # growing it again adds nothing and keeps its bytes
    before = sorted(p.read_bytes() for p in (tiny / "alice").glob("*.jsonl.gz"))
    assert build_archive(mine, tiny / "alice", "t1", contributor_name="alice").kept == 6
    assert sorted(p.read_bytes() for p in (tiny / "alice").glob("*.jsonl.gz")) == before

    _sweep([OptimizerChoice("more-ls-block")], tiny / "user")
    merged, warnings = open_reference(tiny / "user", [tiny / "repo", tiny / "alice"])
    with merged, open_results(mine) as own:
        board = compute_leaderboard(merged)
        labels = sorted(e.label for e in board.boards[0].entries)
        assert labels == ["cmaes [alice] (samples=8)", "cmaes [ref t1]",
                          "greedy39:make [alice]", "more-ls-block", "random [ref t1]"]
        # the contributed rows are the contributor's runs, number for number
        theirs = {(r.key.task, r.key.instance, r.key.optimizer): r.summary.best_return
                  for r in merged.runs() if r.source == "alice"}
        assert theirs == {(r.key.task, r.key.instance, r.key.optimizer): r.summary.best_return
                          for r in own.runs()}
        lines = "\n".join(manifest_lines(board.manifest))
        assert "rows marked [alice] are 6 runs of the archive contributed as 'alice'" in lines
        assert "rows marked [ref t1] are 6 runs of the protocol t1 archive" in lines
    assert len(warnings) == 2 and all("the archive contributed as 'alice' (" in w for w in warnings)
    assert any("The CPU differs" in w and "Some Other CPU" in w for w in warnings)


def test_a_contributed_archive_refuses_another_protocol_a_changed_instance_and_bad_names(
        tiny, capsys):
    mine = tiny / "mine"
    _sweep([OptimizerChoice("greedy39:make")], mine)
    with open_results(mine) as store:
        instances = store.manifest()["instances"]
    _edit_manifest(mine, instances={**instances, "sphere-2/12": "0" * 16})
    with pytest.raises(ReachError, match=r"instance sphere-2/12 is another problem than this "
                       "code's"):
        build_archive(mine, tiny / "alice", "t1", contributor_name="alice")
    _edit_manifest(mine, instances=instances)
    for name in ("ref-v1", "two words", "", "x" * 41):
        with pytest.raises(ReachError, match="--contributed: expected a name"):
            build_archive(mine, tiny / "alice", "t1", contributor_name=name)
    assert not (tiny / "alice").exists()  # a refused build leaves no folder
    build_archive(mine, tiny / "alice", "t1", contributor_name="alice")
    with pytest.raises(ReachError, match="holds the contributed archive 'alice'; give "
                       "--contributed alice"):
        build_archive(mine, tiny / "alice", "t1", contributor_name="bob")
    # on a merged board the archive's marks must differ, and the protocols agree
    _sweep([OptimizerChoice("random")], tiny / "user")
    with pytest.raises(ReachError, match=r"two archives mark their rows \[alice\]"):
        open_reference(tiny / "user", [tiny / "alice", tiny / "alice"])
    for argv, expected in [
        (["leaderboard", str(tiny / "user"), "--reference", "v1"],
         "the folder holds runs of protocol 't1', the archive of protocol 'v1'"),
        (["leaderboard", str(tiny / "user"), "--reference", str(tiny / "nowhere")],
         "neither a protocol (v1"),
        (["archive", str(mine), "--out", str(tiny / "b"), "--contributed", "b", "--protocol",
          "v1"], "holds runs of protocol 't1', not of 'v1'"),
    ]:
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and expected in err, err


def test_a_contributed_archive_is_read_as_strictly_as_the_repositorys(tiny):
    _sweep([OptimizerChoice("greedy39:make")], tiny / "mine")
    build_archive(tiny / "mine", tiny / "alice", "t1", contributor_name="alice")
    assert {r.key.optimizer for r in ArchiveStore(tiny / "alice").runs()} == {"greedy39:make"}
    path = tiny / "alice" / "manifest.json"
    info = json.loads(path.read_text())
    info["rows"]["sphere-2"] += 1
    path.write_text(json.dumps(info))
    with pytest.raises(ReachError, match="sphere-2.jsonl.gz: 2 rows, where"):
        ArchiveStore(tiny / "alice")


def test_the_repositorys_archive_takes_another_cpu_model_with_the_same_blas(tiny):
    """The CPU model aside, versions and BLAS kernels decide the numbers (the archive's
    cells rerun bit for bit on another CPU with the same kernels): such a folder is taken,
    and its build records where it ran."""
    _sweep([OptimizerChoice("cmaes")], tiny / "ref")
    build_archive(tiny / "ref", tiny / "repo", "t1")
    other = tiny / "other"
    _sweep([OptimizerChoice("random")], other)
    _edit_manifest(other, machine={**machine(), "cpu": "Some Other CPU"})
    report = build_archive(other, tiny / "repo", "t1")
    assert report.added == 3 and report.rows == {"sphere-2": 4, "rosenbrock-3": 2}
    builds = json.loads((tiny / "repo" / "manifest.json").read_text())["builds"]
    assert builds[-1]["machine"]["cpu"] == "Some Other CPU"
