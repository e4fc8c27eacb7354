"""A damaged reference archive is refused in one line naming the file, the line and the
field; the writer holds a lock and leaves boards and manifest agreeing (issue 38).

Damage is done to a copy of the committed v1 archive (read only: no run is made) and to
a tiny archive built here from real runs (the builder's lock and its repair)."""

from __future__ import annotations

import gzip
import json
import os
import shutil
import subprocess
import sys
import textwrap

import pytest
from test_reference import TINY, _protocol_sweep

from suite.errors import ReachError
from suite.runner.protocol import PROTOCOLS
from suite.runner.reference import ArchiveStore, build_archive, reference_dir
from suite.runner.reference.codec import digest


@pytest.fixture()
def v1_copy(tmp_path):
    copy = tmp_path / "v1"
    shutil.copytree(reference_dir("v1"), copy, ignore=shutil.ignore_patterns(".lock"))
    return copy


def _lines(path):
    return gzip.decompress(path.read_bytes()).decode().splitlines()


def _rewrite(path, lines, manifest_too=True):
    """Write ``lines`` as the board ``path``; with ``manifest_too`` its digest and count
    follow (damage that a digest cannot catch: the content checks must)."""
    data = gzip.compress(("\n".join(lines) + "\n").encode(), mtime=0)
    path.write_bytes(data)
    if manifest_too:
        mpath = path.parent / "manifest.json"
        m = json.loads(mpath.read_text())
        task = path.name.removesuffix(".jsonl.gz")
        m["sha256"][task], m["rows"][task] = digest(data), len(lines)
        mpath.write_text(json.dumps(m))


def _refused(directory, *words):
    with pytest.raises(ReachError) as caught:
        ArchiveStore(directory)
    message = str(caught.value)
    assert "\n" not in message
    for word in words:
        assert word in message, message
    return message


def test_the_committed_archive_reads_whole(v1_copy):
    assert len(ArchiveStore(v1_copy).runs()) == sum(
        json.loads((v1_copy / "manifest.json").read_text())["rows"].values())


def test_a_truncated_board_names_its_file(v1_copy):
    board = v1_copy / "viapoint.jsonl.gz"
    board.write_bytes(board.read_bytes()[:-200])
    _refused(v1_copy, "viapoint.jsonl.gz", "not a whole gzip file")


def test_an_emptied_board_differs_from_its_digest(v1_copy):
    (v1_copy / "hole.jsonl.gz").write_bytes(b"")
    _refused(v1_copy, "hole.jsonl.gz")


def test_a_manifest_of_the_wrong_type_is_named(v1_copy):
    (v1_copy / "manifest.json").write_text("[1, 2]")
    _refused(v1_copy, "manifest.json", "expected a JSON object, got list")


@pytest.mark.parametrize("field, value, words", [
    ("seed", "many", ["field 'seed'", "expected an integer", "'many'"]),
    ("episodes", 1.5, ["field 'episodes'", "expected an integer"]),
    ("best_error", "x", ["field 'best_error'", "expected a number or null"]),
    ("status", "won", ["field 'status'"]),
    ("task", "hole", ["field 'task'", "in the board file of 'viapoint'"]),
    ("budget", 123, ["field 'budget'", "123"]),
    ("optimizer", "mine", ["field 'optimizer'", "not a registered optimiser"]),
    ("instance", 99, ["field 'instance'", "99"]),
    ("best_return", float("nan"), ["field 'best_return'", "NaN where a number is due"]),
])
def test_a_wrong_field_names_file_line_and_field(v1_copy, field, value, words):
    board = v1_copy / "viapoint.jsonl.gz"
    lines = _lines(board)
    row = json.loads(lines[4])
    row[field] = value
    lines[4] = json.dumps(row)
    _rewrite(board, lines)
    message = _refused(v1_copy, "viapoint.jsonl.gz", *words)
    assert "line 5" in message or "row 5" in message, message


def test_a_missing_field_is_named(v1_copy):
    board = v1_copy / "rosenbrock-8.jsonl.gz"
    lines = _lines(board)
    row = json.loads(lines[0])
    del row["hits"]
    lines[0] = json.dumps(row)
    _rewrite(board, lines)
    _refused(v1_copy, "rosenbrock-8.jsonl.gz", "line 1", "field 'hits' is missing")


def test_a_duplicated_row_is_refused_even_with_a_matching_manifest(v1_copy):
    board = v1_copy / "viapoint.jsonl.gz"
    lines = _lines(board)
    _rewrite(board, [*lines, lines[7]])
    _refused(v1_copy, "viapoint.jsonl.gz", f"row {len(lines) + 1}", "row 8 again")


def test_a_copied_board_file_is_refused(v1_copy):
    shutil.copy(v1_copy / "hole.jsonl.gz", v1_copy / "hole-copy.jsonl.gz")
    _refused(v1_copy, "hole-copy.jsonl.gz", "does not list")


def test_a_row_count_or_digest_that_disagrees_is_refused(v1_copy):
    board = v1_copy / "viapoint.jsonl.gz"
    _rewrite(board, _lines(board)[:-1], manifest_too=False)  # a stale manifest
    _refused(v1_copy, "viapoint.jsonl.gz", "SHA-256")


def test_the_cli_gives_one_line_for_a_damaged_archive(v1_copy, tmp_path, capsys, monkeypatch):
    """``reach leaderboard --reference v1`` on a folder of v1 runs reads the damaged copy."""
    from suite.cli import main
    from suite.runner.reference import merge

    folder = tmp_path / "mine"
    _tiny_v1_folder(folder)
    board = v1_copy / "hole.jsonl.gz"
    board.write_bytes(board.read_bytes()[:100])
    monkeypatch.setattr(merge, "reference_dir", lambda protocol: v1_copy)
    assert main(["leaderboard", str(folder), "--reference", "v1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "hole.jsonl.gz: not a whole gzip file" in err, err


def _tiny_v1_folder(folder):
    from suite.runner import RunSpec, run_sweep
    from suite.runner.manifest import Manifest
    from suite.runner.plan import SweepPlan

    spec = [RunSpec("rosenbrock-8", "random", 0, 20, instance=11)]
    run_sweep(SweepPlan(spec, Manifest.of("v1", "", spec, protocol="v1")),
              folder, workers=1, progress=False)


# -- the writer --------------------------------------------------------------------------
KILLED_BUILD = textwrap.dedent("""
    import os, sys
    from suite.runner.protocol import PROTOCOLS
    from suite.runner.reference import build
    sys.path.insert(0, {tests!r})
    from test_reference import TINY
    PROTOCOLS["t1"] = TINY
    build._manifest_text = lambda *a: os._exit(9)  # killed between boards and manifest
    build.build_archive({runs!r}, {archive!r}, "t1", replace=["random"])
""")


def test_a_build_killed_before_its_manifest_is_refused_then_repaired(tmp_path, monkeypatch):
    monkeypatch.setitem(PROTOCOLS, "t1", TINY)
    _protocol_sweep(["cmaes"], tmp_path / "ref")
    build_archive(tmp_path / "ref", tmp_path / "archive", "t1")
    _protocol_sweep(["random"], tmp_path / "more")
    stale = tmp_path / "archive" / ".sphere-2.jsonl.gz.999999.tmp"  # a dead writer's
    stale.write_bytes(b"partial")
    code = KILLED_BUILD.format(tests=os.path.dirname(__file__), runs=str(tmp_path / "more"),
                               archive=str(tmp_path / "archive"))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 9, done.stderr
    with pytest.raises(ReachError, match="SHA-256"):  # boards new, manifest old
        ArchiveStore(tmp_path / "archive")
    report = build_archive(tmp_path / "more", tmp_path / "archive", "t1")
    assert report.kept == 3 and report.added == 0  # the killed build's boards were whole
    rows = ArchiveStore(tmp_path / "archive").runs()
    assert sorted({r.key.optimizer for r in rows}) == ["cmaes", "random"] and len(rows) == 6
    assert not stale.exists()


def test_a_second_writer_is_refused_while_the_first_holds_the_archive(tmp_path, monkeypatch):
    from suite.runner.lock import FolderLock

    monkeypatch.setitem(PROTOCOLS, "t1", TINY)
    _protocol_sweep(["random"], tmp_path / "ref")
    with FolderLock(tmp_path / "archive", doing="archive build"):
        with pytest.raises(ReachError, match=r"another archive build \(pid \d+\)"):
            build_archive(tmp_path / "ref", tmp_path / "archive", "t1")
    assert build_archive(tmp_path / "ref", tmp_path / "archive", "t1").added == 3


def test_the_repositorys_archive_is_refused_from_a_dirty_checkout(tmp_path, monkeypatch):
    from suite.runner.reference import build

    monkeypatch.setitem(PROTOCOLS, "t1", TINY)
    _protocol_sweep(["random"], tmp_path / "ref")
    monkeypatch.setattr(build, "REFERENCE_ROOT", tmp_path / "reference")
    monkeypatch.setattr(build, "git_commit", lambda: "abc-dirty")
    ours = tmp_path / "reference" / "t1"
    with pytest.raises(ReachError, match="uncommitted changes.*--allow-dirty"):
        build_archive(tmp_path / "ref", ours, "t1")
    assert not ours.exists()
    build_archive(tmp_path / "ref", tmp_path / "elsewhere", "t1")  # any other folder: built
    build_archive(tmp_path / "ref", ours, "t1", allow_dirty=True)
    entry = json.loads((ours / "manifest.json").read_text())["builds"][-1]
    assert entry["built_with_uncommitted_changes"] is True
