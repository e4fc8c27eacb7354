"""``reach run``: a sweep of task x optimiser x seed into ``DIR/results.sqlite``.

::

    reach run [PRESET | --config FILE.toml] [--tasks ...] [--optimizers ...] [--seeds 0-9]
              [--budget EPISODES] [--engine local|ray] [--workers N] [--address ADDR]
              [--out DIR] [--no-render]

Without PRESET and ``--config`` the ``quick`` preset is the base. ``--tasks``,
``--optimizers``, ``--seeds`` and ``--budget`` override the preset or file (see
:func:`suite.runner.config.apply_overrides`). A sweep started again in the same ``--out``
skips its finished runs. At the end: ``DIR/leaderboard.md``, ``DIR/plots/*.png`` and,
unless ``--no-render``, ``renders.render_results(DIR)`` if the renders package has it.
Exit code 0, or 1 when some runs failed (their error is in the results file).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from suite.errors import ReachError
from suite.runner.config import apply_overrides, load_config, parse_budget, parse_seeds
from suite.runner.presets import PRESETS, preset
from suite.runner.sweep import run_sweep

DEFAULT_PRESET = "quick"


def _names(values: list[str] | None) -> list[str] | None:
    if values is None:
        return None
    return [n for v in values for n in v.split(",") if n]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``reach run``."""
    parser.add_argument("preset", nargs="?", metavar="PRESET",
                        help=f"a preset sweep: {', '.join(PRESETS)} (default {DEFAULT_PRESET})")
    parser.add_argument("--config", metavar="FILE.toml", help="a sweep configuration file")
    parser.add_argument("--tasks", nargs="+", metavar="TASK",
                        help="tasks / test functions (space or comma separated)")
    parser.add_argument("--optimizers", nargs="+", metavar="NAME", help="optimisers")
    parser.add_argument("--seeds", metavar="SEEDS", help="seeds: '0-9', '0,1,2', '0-4,7'")
    parser.add_argument("--budget", metavar="EPISODES", help="episodes per run (all tasks)")
    parser.add_argument("--engine", choices=("local", "ray"), default="local",
                        help="local processes (default) or Ray tasks")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="runs at a time (default: CPU count / the Ray cluster's CPUs)")
    parser.add_argument("--address", metavar="ADDR", help="Ray cluster address (--engine ray)")
    parser.add_argument("--out", metavar="DIR", help="output folder (default results/<sweep>)")
    parser.add_argument("--no-render", action="store_true", help="skip rendering at the end")


def _budget(text: str | None) -> int | None:
    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        raise ReachError(
            f"--budget: expected a positive integer (episodes), got {text!r}"
        ) from None
    return parse_budget(value)


def _check_out_dir(out: Path) -> None:
    """Refuse an output folder that cannot be created or written, before any work."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".reach-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ReachError(f"--out {out}: cannot write there ({exc.strerror or exc})") from exc


def render(out_dir: Path) -> None:
    """Call ``renders.render_results(out_dir)`` if that exists; otherwise say why not."""
    try:
        from renders import render_results
    except ImportError as exc:
        print(f"reach: rendering skipped (renders.render_results not available: {exc})",
              file=sys.stderr)
        return
    print(f"rendering the best runs into {out_dir / 'renders'} ...", file=sys.stderr)
    try:
        paths = render_results(out_dir)
    except Exception as exc:  # noqa: BLE001 - results are stored; report and go on
        print(f"reach: rendering failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return
    print(f"renders: {len(paths)} files in {out_dir / 'renders'}", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    """Plan, check and execute the sweep."""
    if args.preset and args.config:
        raise ReachError(f"give a PRESET or --config, not both (got {args.preset!r} and "
                         f"--config {args.config})")
    if args.config:
        config = load_config(args.config)
    else:
        config = preset(args.preset or DEFAULT_PRESET)
    if args.workers is not None and args.workers < 1:
        raise ReachError(f"--workers: expected a positive integer, got {args.workers}")
    if args.address and args.engine != "ray":
        raise ReachError("--address: only with --engine ray")
    config = apply_overrides(
        config, tasks=_names(args.tasks), optimizers=_names(args.optimizers),
        seeds=parse_seeds(args.seeds) if args.seeds is not None else None,
        budget=_budget(args.budget),
    )
    specs = config.runs()
    out = Path(args.out) if args.out else Path("results") / config.name
    _check_out_dir(out)
    report = run_sweep(specs, out, engine=args.engine, workers=args.workers or None,
                       address=args.address)
    print(f"{report.planned} runs: {report.skipped} already finished, {report.finished} "
          f"finished now, {len(report.failed)} failed; results in {out / 'results.sqlite'}",
          file=sys.stderr)
    if not args.no_render:
        render(out)
    return 1 if report.failed else 0
