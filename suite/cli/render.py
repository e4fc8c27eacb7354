"""``reach render``: off-screen renders of best runs or of one weight vector.

* ``reach render DIR [--task T] [--optimizer O]``: the best run of each (task, optimiser)
  of results folder DIR -> ``DIR/renders/`` (overlay PNG, MP4, GIF each; a sheet per task).
* ``reach render --task T [--instance K] --theta FILE.npy [--out OUT]``: one weight vector
  in instance K of task T -> OUT (default: the folder of FILE), files
  ``<FILE stem>_overlay.png``, ``.mp4``, ``.gif``.

Rendering uses MuJoCo's renderer on EGL (``MUJOCO_GL=egl`` unless set); a GL backend that
does not work is one line on stderr and exit code 2, like every user error.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from suite.errors import MAX_SEED, int_in

# = suite.tasks.instances.MAX_INSTANCE; that module loads MuJoCo, which must wait for the
# GL check
MAX_INSTANCE = 1_000_000


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT like 600x600, got {text!r}") from None
    return w, h


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", nargs="?", metavar="DIR", help="results folder of `reach run`")
    parser.add_argument("--task", help="only this task (with --theta: the task to render)")
    parser.add_argument("--optimizer", help="only this optimiser (results folder)")
    parser.add_argument("--theta", metavar="FILE.npy", help="render this weight vector instead")
    parser.add_argument("--out", metavar="OUT",
                        help="output folder (default: DIR/renders, or the folder of FILE.npy)")
    parser.add_argument("--no-video", action="store_true", help="write the overlay PNGs only")
    parser.add_argument("--overlay-size", type=_size, default=(600, 600), metavar="WxH",
                        help="overlay image size in pixels (default 600x600)")
    parser.add_argument("--video-size", type=_size, default=(480, 480), metavar="WxH",
                        help="video frame size in pixels, even numbers (default 480x480)")
    parser.add_argument("--seed", type=int_in("--seed", 0, MAX_SEED), default=None,
                        help=f"noise seed of a noisy task (with --theta; 0-{MAX_SEED}); the runs "
                             "of a results folder replay their own seeds")
    parser.add_argument("--instance", type=int_in("--instance", 1, MAX_INSTANCE), default=None,
                        metavar="K", help="the task's instance (with --theta; default 1: the "
                        "task as published); the runs of a results folder replay their own")


def run(args: argparse.Namespace) -> int:
    # Imports sit here, after argument parsing: the suite's report and store load MuJoCo,
    # which must not happen before check_backend() has vetted MUJOCO_GL (else a broken
    # backend prints GL warnings before the one-line error).
    from suite.errors import ReachError

    if args.theta is None and args.dir is None:
        raise ReachError("render: give a results folder DIR, or --task T --theta FILE.npy")
    if args.theta is not None and args.dir is not None:
        raise ReachError(f"render: give either DIR ({args.dir}) or --theta, not both")
    if args.theta is not None and args.task is None:
        raise ReachError("--theta: needs --task (the task the weights are for)")
    for flag, value in (("seed", args.seed), ("instance", args.instance)):
        if args.dir is not None and value is not None:
            raise ReachError(f"--{flag}: only with --theta; the runs of {args.dir} replay their "
                             f"own {flag}s (got --{flag} {value})")
    from renders.gl import check_backend

    check_backend()  # a GL backend that does not work is one line here, before any work
    sizes = {"overlay_size": args.overlay_size, "video_size": args.video_size}
    video = not args.no_video
    if args.theta is not None:
        from suite.report.movies import load_theta, render_theta

        theta_path = Path(args.theta)
        theta = load_theta(theta_path)
        out = Path(args.out) if args.out else theta_path.parent
        try:
            paths = render_theta(args.task, theta, out, stem=theta_path.stem, video=video,
                                 seed=args.seed, instance=args.instance or 1, **sizes)
        except ReachError as exc:
            if str(exc).startswith("theta:"):
                raise ReachError(f"--theta {theta_path}: {str(exc)[len('theta: '):]}") from None
            raise
    else:
        from suite.report.movies import render_results

        paths = render_results(args.dir, task=args.task, optimizer=args.optimizer,
                               videos="all" if video else "none", renders_dir=args.out, **sizes)
        if args.out is None:  # the folder's own renders: its report page links them
            from suite.report.page import write_report_page
            from suite.runner.store import open_results

            with open_results(args.dir) as store:
                paths.append(write_report_page(store, args.dir, "DIR"))
    for path in paths:
        print(path)
    return 0
