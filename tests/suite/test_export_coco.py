"""The COCO export read back by cocopp: its ERT is the suite's aRT, cell by cell."""

from __future__ import annotations

import json
import math
import socket
import warnings

import pytest

from suite.cli import main
from suite.objectives import ladder
from suite.report.coco import FUNCTIONS_FILE, SUITE, UNKNOWN, dat_lines, tdat_lines
from suite.report.leaderboard import compute_leaderboard
from suite.report.performance import art
from suite.runner import RunSpec, run_sweep
from suite.runner.records import IterationRecord
from suite.runner.store import open_results

# two seeds on each of two instances (COCO's trials, balanced), two optimisers; the test
# functions' ladders lie on cocopp's targets 10**(k/5), so every cell can agree exactly
SPECS = [RunSpec(task, opt, seed, budget, instance=instance)
         for task, budget in (("sphere-3", 300), ("rosenbrock-4", 400))
         for opt in ("cmaes", "more-rls") for instance in (1, 2) for seed in (0, 1)]


@pytest.fixture(scope="module")
def cocopp():
    # importing cocopp looks for its online archives; never wait long for them
    before = socket.getdefaulttimeout()
    socket.setdefaulttimeout(10)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import cocopp.pproc
    finally:
        socket.setdefaulttimeout(before)
    return cocopp


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("export_coco")
    assert run_sweep(SPECS, out, workers=2, progress=False).finished == len(SPECS)
    return out


def _load(cocopp, folder):
    with warnings.catch_warnings():  # fewer than 15 instances, no x columns, ...
        warnings.simplefilter("ignore")
        return cocopp.pproc.DataSetList(str(folder))


@pytest.mark.slow
def test_cocopp_ert_is_the_suites_art_in_every_cell(results, cocopp, tmp_path, capsys):
    out = tmp_path / "coco.d"
    assert main(["export", str(results), "--format", "coco", "--out", str(out)]) == 0
    printed = capsys.readouterr().out.split()
    assert str(out / FUNCTIONS_FILE) in printed
    assert sorted(p.name for p in out.iterdir()) == ["cmaes", FUNCTIONS_FILE, "more-rls"]
    mapping = json.loads((out / FUNCTIONS_FILE).read_text())
    assert mapping["suite"] == SUITE
    ids = {f["task"]: int(k) for k, f in mapping["functions"].items()}
    assert ids == {"rosenbrock-4": 1, "sphere-3": 2}  # sorted names -> 1..K
    with open_results(results) as store:
        board = compute_leaderboard(store)
        rows = store.runs()
    cells = 0
    for b in board.boards:
        for e in b.entries:
            data = [d for d in _load(cocopp, out / e.label) if d.funcId == ids[b.task]]
            assert len(data) == 1, data
            ds = data[0]
            mine = [r for r in rows if r.key.task == b.task and r.key.optimizer == e.label]
            assert ds.dim == mine[0].summary.dim and ds.nbRuns() == len(mine) == 4
            assert sorted(ds.instancenumbers) == [1, 1, 2, 2]
            trials = sorted(mine, key=lambda r: (r.key.instance, r.key.seed))
            assert ds.readmaxevals == [r.summary.episodes for r in trials]
            # cocopp's maxevals: the episodes until the final target, else all spent
            assert list(ds.maxevals) == [r.spent_until(b.ladder.targets[-1]) for r in trials]
            erts = ds.detERT(list(b.ladder.targets))
            for k, (target, ert) in enumerate(zip(b.ladder.targets, erts, strict=True)):
                suite_art = e.art[k]
                assert suite_art == art([r.summary.hits[target] for r in mine],
                                        [r.summary.episodes for r in mine])
                if math.isinf(suite_art):
                    assert math.isinf(ert), (b.task, e.label, target)
                else:
                    assert ert == pytest.approx(suite_art, rel=1e-12, abs=0), \
                        (b.task, e.label, target)
                cells += 1
    assert cells == 2 * 2 * len(ladder("sphere-3").targets)


@pytest.mark.slow
def test_default_folder_is_dir_coco(results, cocopp, capsys):
    assert main(["export", str(results), "--format", "coco"]) == 0
    info = results / "coco" / "cmaes" / "bbobexp_f2.info"
    lines = info.read_text().splitlines()
    assert lines[0].startswith(f"suite = '{SUITE}', funcId = 2, DIM = 3, Precision = 1.000e-08")
    assert lines[1].startswith("% reach-bench: cmaes on f2 = sphere-3; fitness = f - f*")
    assert lines[2].startswith("data_f2/bbobexp_f2_DIM3.dat, 1:")
    assert (results / "coco" / "cmaes" / "data_f2" / "bbobexp_f2_DIM3.tdat").is_file()
    assert not list(results.glob(".coco.*"))  # the temporary folder went into place


def _rec(i, episodes, error, at, so_far):
    return IterationRecord(i, episodes, 0, 0, 0, error, at, so_far, 0, 0, 0, 0)


def test_dat_lines_hold_the_first_hits_the_iteration_bests_hide():
    # episode 2 reached target 10 (and 1) first, but episode 4 was its iteration's best
    records = [_rec(0, 5, 0.5, 4, 0.5), _rec(1, 10, 0.7, 8, 0.5), _rec(2, 15, 0.05, 13, 0.05)]
    hits = {10.0: 2, 1.0: 2, 0.1: 12, 0.01: None}
    lines = dat_lines(records, hits, 20)
    assert lines == [(1, math.inf), (2, 1.0), (4, 0.5), (12, 0.1), (13, 0.05), (20, 0.05)]
    assert tdat_lines(records, lines[0], 20) == [(1, math.inf), (5, 0.5), (10, 0.5),
                                                 (15, 0.05), (20, 0.05)]
    # an episode 1 that is its iteration's best leads with its error; none is added at the end
    assert dat_lines([_rec(0, 5, 3.0, 1, 3.0)], {10.0: 1, 1.0: None}, 5) == [(1, 3.0),
                                                                             (5, 3.0)]
    assert dat_lines([_rec(0, 5, 3.0, 5, 3.0)], {}, 5) == [(1, math.inf), (5, 3.0)]
    assert UNKNOWN > 3e21  # above cocopp's largest ("inf-like") target
