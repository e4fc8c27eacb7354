"""The physics fingerprint (suite/runner/physics.py, issue 39): one fixed episode's states,
hashed; a sweep records it, a protocol pins it, and a merge with the archive says
"physics identical" or names the boards that differ."""

from __future__ import annotations

import html

import pytest

from suite.cli import main
from suite.objectives import reaching
from suite.runner import RunSpec, run_sweep
from suite.runner.manifest import machine, versions
from suite.runner.physics import physics_fingerprint, physics_notes
from suite.runner.protocol import V1
from suite.runner.store import ResultsStore, open_results
from suite.tasks import scene

PINNED = {"mujoco": "4.1.0", "dm-control": "1.0.53"}  # constraints-v1.txt


def test_the_fingerprint_is_the_physics_not_the_run():
    """Repeatable, independent of the optimiser's stream and threads; a 1e-12 change of the
    integrator's time step (a physics that is not the protocol's) changes it."""
    first = physics_fingerprint("hole")
    assert first == physics_fingerprint("hole") and len(first) == 16
    assert physics_fingerprint("viapoint") != first
    assert physics_fingerprint("rosenbrock-8") is None  # a test function has no physics


def test_another_time_step_is_another_physics(monkeypatch):
    build = scene.build_model

    def nudged(spec):
        model = build(spec)
        model.opt.timestep *= 1 + 1e-12
        return model

    before = physics_fingerprint("viapoint")
    monkeypatch.setattr(reaching.scene, "build_model", nudged)
    assert physics_fingerprint("viapoint") != before


def test_the_protocol_pins_what_this_code_simulates_with_its_versions():
    """With the protocol's library versions, every reaching board's fixed episode repeats
    its recorded fingerprint (recorded on the machine ``V1.physics_recorded_with`` names);
    elsewhere the test names the versions that differ."""
    here = versions()
    differ = [f"{k} {here.get(k)} (pinned {v})" for k, v in PINNED.items() if here.get(k) != v]
    if differ:
        pytest.skip("the protocol's physics was recorded with other versions: "
                    + ", ".join(differ))
    got = {b.task: physics_fingerprint(b.task) for b in V1.boards if b.physics}
    assert set(got) == {b.task for b in V1.boards if b.task != "rosenbrock-8"}
    mismatched = {t: (f, V1.board(t).physics) for t, f in got.items()
                  if f != V1.board(t).physics}
    if mismatched and machine()["cpu"] not in V1.physics_recorded_with:
        pytest.skip(f"recorded on another CPU ({V1.physics_recorded_with}), this is "
                    f"{machine()['cpu']}: {mismatched}")
    assert not mismatched, mismatched


def test_notes_and_warnings_by_hand():
    expected = {"hole": "a" * 16, "viapoint": "b" * 16}
    notes, warnings = physics_notes({"hole": "a" * 16, "viapoint": "b" * 16, "x": "c"},
                                    expected, "the folder F", "protocol v1")
    assert warnings == [] and notes == [
        "Physics identical: the fixed episode of each of the 2 reaching boards of the folder "
        "F (hole, viapoint) repeats protocol v1's bit for bit."]
    notes, warnings = physics_notes({"hole": "a" * 16, "viapoint": "0" * 16}, expected,
                                    "the folder F", "protocol v1")
    assert notes == [] and len(warnings) == 1
    assert warnings[0].startswith("The physics of the folder F differs from protocol v1's on "
                                  "board viapoint: ")
    assert "; identical on hole." in warnings[0]
    assert physics_notes({}, expected, "F", "v1") == ([], [])  # no reaching board shared
    notes, warnings = physics_notes(None, expected, "the folder F", "protocol v1")
    assert warnings == [] and "was not fingerprinted" in notes[0]


def test_a_sweep_records_its_physics_and_the_merge_checks_it(tmp_path, capsys):
    run_sweep([RunSpec("viapoint", "random", 0, 13)], tmp_path / "adhoc", workers=1,
              progress=False)
    with open_results(tmp_path / "adhoc") as store:
        assert store.manifest()["physics"] == {"viapoint": physics_fingerprint("viapoint")}
    out = tmp_path / "v1"
    assert main(["run", "v1", "--tasks", "rosenbrock-8", "--optimizers", "random",
                 "--workers", "1", "--no-render", "--out", str(out)]) == 0
    with open_results(out) as store:
        assert store.manifest()["physics"] == {}  # rosenbrock-8 has none
    capsys.readouterr()
    # as if the folder had also run hole and viapoint, viapoint with other physics
    store = ResultsStore(out / "results.sqlite")
    try:
        store.write_manifest({**store.manifest(), "physics": {
            "hole": V1.board("hole").physics, "viapoint": "0" * 16}})
    finally:
        store.close()
    assert main(["leaderboard", str(out), "--reference", "v1", "--tasks", "rosenbrock-8",
                 "--page", str(tmp_path / "page")]) == 0
    err = capsys.readouterr().err
    assert (f"reach: warning: The physics of the folder {out} differs from protocol v1's on "
            "board viapoint: ") in err
    page = (tmp_path / "page" / "leaderboard.md").read_text(encoding="utf-8")
    assert "> **Warning.** The physics of the folder" in page and "identical on hole" in page
    assert "differs from protocol v1's on board viapoint" in html.unescape(
        (tmp_path / "page" / "index.html").read_text(encoding="utf-8"))
