"""The physics fingerprint (suite/runner/physics.py, issue 39): one fixed episode's states,
hashed; a sweep records it, a protocol pins it, and a merge with the archive says
"physics identical" or names the boards that differ."""

from __future__ import annotations

import html

import pytest

from suite.cli import main
from suite.objectives import reaching
from suite.runner import RunSpec, run_sweep
from suite.runner.manifest import blas_kernels, machine, numeric_platform, versions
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
    the fingerprint recorded on this machine's BLAS kernels (``V1.physics_recorded_with``
    names where); on kernels it pins none on, or with other versions, the test says so."""
    here = versions()
    differ = [f"{k} {here.get(k)} (pinned {v})" for k, v in PINNED.items() if here.get(k) != v]
    if differ:
        pytest.skip("the protocol's physics was recorded with other versions: "
                    + ", ".join(differ))
    reaching = {b.task for b in V1.boards if b.task != "rosenbrock-8"}
    for kernels in V1.physics_recorded_with:  # each family pins every reaching board
        assert set(V1.physics(kernels)) == reaching, kernels
    kernels = numeric_platform(machine())
    pinned = V1.physics(kernels)
    if not pinned:
        pytest.skip(f"no physics pinned on this machine's numeric platform ({kernels}); pinned on "
                    f"{', '.join(V1.physics_recorded_with)}")
    got = {task: physics_fingerprint(task) for task in pinned}
    assert got == pinned


def test_blas_kernels_by_hand():
    assert blas_kernels("openblas 0.3.30 (SkylakeX kernels, 2 threads); openblas 0.3.31.188.0 "
                        "(SkylakeX kernels, 2 threads)") == "SkylakeX"
    assert blas_kernels("openblas 0.3.30 (Haswell kernels, 2 threads); mkl 2024 (Zen "
                        "kernels, 2 threads)") == "Haswell+Zen"
    assert blas_kernels("unknown") == blas_kernels(None) == "unknown"
    assert blas_kernels(machine()["blas"]) != "unknown"


def test_numeric_platform_by_hand():
    """The kernels, and numpy's AVX-512 beside kernels without it; a record without
    ``simd`` (an older manifest) keyed by its kernels alone."""
    haswell = "openblas 0.3.30 (Haswell kernels, 2 threads)"
    skylake = "openblas 0.3.30 (SkylakeX kernels, 2 threads)"
    assert numeric_platform({"blas": haswell, "simd": "AVX2"}) == "Haswell"
    assert numeric_platform({"blas": haswell}) == "Haswell"
    assert numeric_platform({"blas": haswell, "simd": "AVX-512"}) == "Haswell+numpy-AVX-512"
    assert numeric_platform({"blas": skylake, "simd": "AVX-512"}) == "SkylakeX"
    assert numeric_platform({"blas": "unknown", "simd": "AVX-512"}) == "unknown"
    assert machine()["simd"] in ("AVX-512", "AVX2", "baseline")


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
    # kernels the protocol pins nothing on: a note naming the families it pins
    notes, warnings = physics_notes({"hole": "a" * 16}, {}, "the folder F", "protocol v1",
                                    "Zen", ("SkylakeX", "Haswell"))
    assert warnings == [] and notes == [
        "The physics of the folder F ran on Zen BLAS kernels, where protocol v1 pins none (it "
        "pins SkylakeX, Haswell): whether its episodes repeat the protocol's to the bit is "
        "not known."]
    assert physics_notes({}, {}, "F", "v1", "Zen", ("SkylakeX",)) == ([], [])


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

    def merged_as_if(physics: dict[str, str], blas: str, simd: str = "AVX2"
                     ) -> tuple[str, str]:
        """stderr and leaderboard.md of the merge, as if the folder had run ``physics``'s
        boards on a machine of the BLAS ``blas`` and numpy's vector extension ``simd``."""
        store = ResultsStore(out / "results.sqlite")
        try:
            manifest = store.manifest()
            store.write_manifest({**manifest, "physics": physics, "machine": {
                **manifest["machine"], "blas": blas, "simd": simd}})
        finally:
            store.close()
        assert main(["leaderboard", str(out), "--reference", "v1", "--tasks", "rosenbrock-8",
                     "--page", str(tmp_path / "page")]) == 0
        return (capsys.readouterr().err,
                (tmp_path / "page" / "leaderboard.md").read_text(encoding="utf-8"))

    # hole and viapoint on Haswell kernels, viapoint with other physics
    err, page = merged_as_if({"hole": V1.physics("Haswell")["hole"], "viapoint": "0" * 16},
                             "openblas 0.3.30 (Haswell kernels, 2 threads)")
    assert (f"reach: warning: The physics of the folder {out} differs from protocol v1's on "
            "board viapoint: ") in err
    assert "> **Warning.** The physics of the folder" in page and "identical on hole" in page
    assert "differs from protocol v1's on board viapoint" in html.unescape(
        (tmp_path / "page" / "index.html").read_text(encoding="utf-8"))
    # the same fingerprints on SkylakeX kernels: both differ from that family's pins
    err, page = merged_as_if({"hole": V1.physics("Haswell")["hole"], "viapoint": "0" * 16},
                             "openblas 0.3.30 (SkylakeX kernels, 2 threads)", "AVX-512")
    assert "on boards hole, viapoint: " in err
    # on kernels the protocol pins nothing on: a note, not a warning
    err, page = merged_as_if({"hole": "0" * 16}, "openblas 0.3.30 (Zen kernels, 2 threads)")
    assert "reach: warning: The physics" not in err
    assert (f"> **Note.** The physics of the folder {out} ran on Zen BLAS kernels, where "
            "protocol v1 pins none (it pins SkylakeX, Haswell): whether its episodes repeat "
            "the protocol's to the bit is not known.") in page
    # Haswell kernels beside numpy's AVX-512 loops (a Zen 5 EPYC): pinned on neither family
    err, page = merged_as_if({"hole": V1.physics("Haswell")["hole"]},
                             "openblas 0.3.30 (Haswell kernels, 2 threads)", "AVX-512")
    assert "reach: warning: The physics" not in err
    assert "ran on Haswell+numpy-AVX-512 BLAS kernels, where protocol v1 pins none" in page
