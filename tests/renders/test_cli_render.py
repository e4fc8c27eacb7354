"""``reach render``: results folders, weight vectors and one-line errors (exit code 2)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from suite.cli import main

SMALL = ["--overlay-size", "160x160", "--video-size", "64x64"]


def _results_folder(path, runs, instance: int = 1):
    """A results folder made through the store API: finished runs (task, opt, seed, theta, R)."""
    from suite.runner.records import RunKey, RunSummary, canonical_options
    from suite.runner.store import open_results

    with open_results(path, create=True) as store:
        for task, optimizer, seed, theta, ret in runs:
            key = RunKey(task, optimizer, canonical_options({}), canonical_options({}), seed, 100,
                         instance)
            run_id = store.start_run(key, {"suite": "test"})
            store.finish_run(run_id, RunSummary(status="finished", dim=theta.size, episodes=100,
                                                iterations=10, best_return=ret, best_theta=theta))
    return path


def _one_line_error(capsys, code: int) -> str:
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1, err
    return err


def test_render_results_folder(tmp_path, solved_theta, collision_theta, capsys):
    results = _results_folder(tmp_path / "res", [
        ("viapoint", "cmaes", 0, solved_theta, -0.7),
        ("viapoint", "cmaes", 1, collision_theta, -2e5),  # worse seed: not rendered
        ("viapoint", "more-rls", 0, collision_theta, -2e5),
        ("sphere-2", "cmaes", 0, np.zeros(2), -1.0),  # a test function: skipped
    ])
    assert main(["render", str(results), *SMALL]) == 0
    out = capsys.readouterr().out.split()
    renders = results / "renders"
    expected = [renders / f"viapoint_{o}{s}" for o in ("cmaes", "more-rls")
                for s in ("_overlay.png", ".mp4", ".gif")] + [renders / "viapoint_sheet.png"]
    assert [str(p) for p in expected] + [str(results / "index.html")] == out
    assert sorted(renders.iterdir()) == sorted(expected)
    # the best seed was rendered: the cmaes overlay is the solved movement, not the collision
    import imageio.v3 as iio

    cmaes = iio.imread(renders / "viapoint_cmaes_overlay.png")
    rls = iio.imread(renders / "viapoint_more-rls_overlay.png")
    red = lambda img: ((img[..., 0] > 180) & (img[..., 1] < 60) & (img[..., 2] < 60)).sum()  # noqa: E731
    assert red(rls) > red(cmaes) + 50  # the collision posture is red
    # filters; the function API
    from suite.report.movies import render_results

    only = render_results(results, optimizer="more-rls", videos="none", overlay_size=(96, 96))
    assert [p.name for p in only] == ["viapoint_more-rls_overlay.png", "viapoint_sheet.png"]
    assert render_results(results, task="sphere-2") == []


def test_render_theta(tmp_path, solved_theta, capsys):
    theta = tmp_path / "w.npy"
    np.save(theta, solved_theta)
    assert main(["render", "--task", "viapoint", "--theta", str(theta), "--out",
                 str(tmp_path / "o"), *SMALL]) == 0
    names = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert names == ["w.gif", "w.mp4", "w_overlay.png"]
    assert capsys.readouterr().out.count("\n") == 3


def test_wrong_theta_size(tmp_path, capsys):
    theta = tmp_path / "short.npy"
    np.save(theta, np.zeros(7))
    err = _one_line_error(capsys, main(["render", "--task", "viapoint", "--theta", str(theta)]))
    assert "short.npy" in err and "expected 25" in err and "got 7" in err


def test_results_folder_without_runs(tmp_path, capsys):
    from suite.runner.store import open_results

    open_results(tmp_path / "empty", create=True).close()
    err = _one_line_error(capsys, main(["render", str(tmp_path / "empty")]))
    assert "no finished runs" in err
    err = _one_line_error(capsys, main(["render", str(tmp_path / "missing")]))
    assert "missing" in err


def test_unwritable_output(tmp_path, solved_theta, capsys):
    theta = tmp_path / "w.npy"
    np.save(theta, solved_theta)
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    err = _one_line_error(capsys, main(["render", "--task", "viapoint", "--theta", str(theta),
                                        "--out", str(blocker / "renders"), "--no-video"]))
    assert "cannot write" in err and str(blocker) in err


def test_usage_errors(capsys):
    _one_line_error(capsys, main(["render"]))
    _one_line_error(capsys, main(["render", "--theta", "x.npy"]))
    _one_line_error(capsys, main(["render", "--task", "nope", "--theta", "x.npy"]))


@pytest.mark.parametrize("backend", ["glfw", "no-such-backend"])
def test_no_working_gl_backend(tmp_path, solved_theta, backend):
    theta = tmp_path / "w.npy"
    np.save(theta, solved_theta)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = backend
    result = subprocess.run(
        [sys.executable, "-m", "suite.cli", "render", "--task", "viapoint", "--theta",
         str(theta), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=120, env=env,
    )
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "MUJOCO_GL=egl" in lines[0] and "osmesa" in lines[0] and backend in lines[0]
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_render_dir_refuses_a_seed(tmp_path, solved_theta, capsys):
    results = _results_folder(tmp_path / "res", [("viapoint", "cmaes", 0, solved_theta, -0.7)])
    err = _one_line_error(capsys, main(["render", str(results), "--seed", "-1"]))
    assert "--seed" in err and "-1" in err
    # a valid seed is refused too: the runs of a folder replay their own seeds
    err = _one_line_error(capsys, main(["render", str(results), "--seed", "3"]))
    assert "--seed" in err and "own seeds" in err
    assert not (results / "renders").exists()


def test_negative_seed_with_theta_is_refused(tmp_path, solved_theta, capsys):
    theta = tmp_path / "w.npy"
    np.save(theta, solved_theta)
    err = _one_line_error(capsys, main(["render", "--task", "viapoint-noisy", "--theta",
                                        str(theta), "--seed", "-1"]))
    assert "--seed" in err and "-1" in err


def test_render_limits_are_the_sweeps():
    from suite.cli.render import MAX_INSTANCE, MAX_SEED
    from suite.runner.config import MAX_SEED as SWEEP_MAX_SEED
    from suite.tasks.instances import MAX_INSTANCE as TASK_MAX_INSTANCE

    assert (MAX_SEED, MAX_INSTANCE) == (SWEEP_MAX_SEED, TASK_MAX_INSTANCE)


def _goal_drawn_at(png, model, goal) -> bool:
    """Whether the overlay figure ``png`` has the goal's red star where ``goal`` projects."""
    import imageio.v3 as iio

    from renders.arm import OVERLAY_Z, ArmRenderer
    from renders.overlay import GOAL_COLOUR

    figure = iio.imread(png)[..., :3]
    with ArmRenderer(model, figure.shape[1], figure.shape[1]) as arm:
        u, v = arm.camera.project([(*goal, OVERLAY_Z)])[0]
    head = figure.shape[0] - figure.shape[1]  # the title band above the square render
    red = np.array([int(GOAL_COLOUR[i:i + 2], 16) for i in (1, 3, 5)])
    r, c = head + int(v), int(u)
    patch = figure[r - 2 : r + 3, c - 2 : c + 3].astype(int)
    return bool((np.abs(patch - red).sum(-1) < 60).any())


def test_runs_are_drawn_in_their_own_instance(tmp_path, solved_theta, capsys):
    import suite
    from suite.tasks import get_spec

    results = _results_folder(tmp_path / "res", [("viapoint", "cmaes", 0, solved_theta, -9.0)],
                              instance=4)
    assert main(["render", str(results), "--no-video", *SMALL]) == 0
    png = results / "renders" / "viapoint_cmaes_overlay.png"
    goal_4, goal_1 = get_spec("viapoint", 4).waypoints[-1].target, (5.0, 0.0)
    assert np.hypot(*np.subtract(goal_4, goal_1)) > 0.5
    with suite.objective("viapoint", instance=4, nthread=1) as obj:
        assert _goal_drawn_at(png, obj.model, goal_4)
        assert not _goal_drawn_at(png, obj.model, goal_1)
    # one weight vector, in the instance asked for
    theta = tmp_path / "w.npy"
    np.save(theta, solved_theta)
    assert main(["render", "--task", "viapoint", "--instance", "4", "--theta", str(theta),
                 "--out", str(tmp_path / "o"), "--no-video", *SMALL]) == 0
    with suite.objective("viapoint", instance=4, nthread=1) as obj:
        assert _goal_drawn_at(tmp_path / "o" / "w_overlay.png", obj.model, goal_4)
    err = _one_line_error(capsys, main(["render", str(results), "--instance", "2"]))
    assert "--instance" in err and "own instances" in err


@pytest.mark.parametrize("imag", [1e-3, 0.0])
def test_complex_theta_is_refused(tmp_path, solved_theta, capsys, imag):
    theta = tmp_path / "c.npy"
    np.save(theta, solved_theta + 1j * imag)
    err = _one_line_error(capsys, main(["render", "--task", "viapoint", "--theta", str(theta),
                                        "--out", str(tmp_path / "o"), *SMALL]))
    assert "c.npy" in err and "complex" in err
    assert not (tmp_path / "o").exists()


def _complete(path) -> bool:
    """The file reads back whole: every frame of a video, every pixel of an image."""
    import imageio.v2 as imageio
    import imageio.v3 as iio

    if path.suffix == ".mp4":
        reader = imageio.get_reader(path, format="FFMPEG")
        try:
            return reader.count_frames() == 101  # 201 states at 50 fps
        finally:
            reader.close()
    if path.suffix == ".gif":
        return len(iio.imread(path, index=None)) == 51
    return iio.imread(path).size > 0


def test_interrupted_render_leaves_no_partial_file(tmp_path, solved_theta):
    """Ctrl-C (SIGINT to the process group, ffmpeg included) in the middle of a video."""
    import signal
    import time
    from pathlib import Path

    results = _results_folder(tmp_path / "res", [("viapoint", "cmaes", 0, solved_theta, -0.7)])
    renders = results / "renders"
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen([sys.executable, "-m", "suite.cli", "render", str(results)],
                            cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not (renders.is_dir() and any(".mp4" in p.name for p in renders.iterdir())):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the video was never started"
            time.sleep(0.02)
        time.sleep(0.3)  # some frames in: the MP4 is being written
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    assert "index.html" not in out  # interrupted, not finished
    left = sorted(renders.iterdir())
    assert "viapoint_cmaes.mp4" not in [p.name for p in left] or _complete(
        renders / "viapoint_cmaes.mp4")
    incomplete = [p.name for p in left if not p.name.startswith(".") and not _complete(p)]
    assert not incomplete, f"files under their final names but incomplete: {incomplete}"
    assert not [p.name for p in left if p.name.startswith(".")], "temporary files left behind"
