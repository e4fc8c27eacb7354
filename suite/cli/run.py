"""``reach run``: a sweep of task x optimiser x seed into ``DIR/results.sqlite``.

::

    reach run [PRESET | PROTOCOL | --config FILE.toml] [--tasks ...] [--optimizers ...]
              [--seeds 0-9] [--instances 1-15]
              [--budget EPISODES] [--engine local|ray] [--workers N] [--address ADDR]
              [--out DIR] [--no-render]

Without PRESET and ``--config`` the ``quick`` preset is the base. A PROTOCOL (``v1``:
:mod:`suite.runner.protocol`) runs the frozen benchmark: its boards, instances, seeds and
budgets cannot be overridden; ``--optimizers`` chooses what runs (default: the reference
roster of every built-in optimiser, :func:`suite.runner.reference.reference_roster`) and
``--tasks`` a subset of its boards (a build that grows board by board); the manifest names the
protocol, and ``reach leaderboard DIR --reference v1`` ranks the runs beside the archive.
Otherwise ``--tasks``, ``--optimizers``, ``--seeds``, ``--instances`` and ``--budget``
override the preset or file (see
:func:`suite.runner.config.apply_overrides`). A sweep started again in the same ``--out``
skips its finished runs and adds runs of new optimisers, instances or seeds to a folder
whose runs they are compatible with; anything else is refused in one line. ``DIR/leaderboard.md``
is rewritten after every run; at the end ``DIR/plots/*.png`` and, unless ``--no-render``,
the renders of the best runs (overlays and sheets, one MP4 per task: ``--videos best``;
``--videos all`` as ``reach render DIR``). Exit code 0, or 1 when some runs failed (their
error is in the results file).
"""

from __future__ import annotations

import argparse
import errno
import os
import shlex
import signal
import sys
import tempfile
from pathlib import Path

from suite.docs_pages import cite
from suite.errors import ReachError, unknown_name
from suite.report.leaderboard import compact_range
from suite.report.page import write_report_page
from suite.report.plots import write_plots
from suite.report.tables import write_leaderboard
from suite.runner.config import (
    OptimizerChoice,
    SweepConfig,
    apply_overrides,
    load_config,
    parse_budget,
    parse_instances,
    parse_seeds,
)
from suite.runner.engines import interrupt_on_sigterm
from suite.runner.manifest import Manifest
from suite.runner.plan import SweepPlan
from suite.runner.presets import PRESETS, preset
from suite.runner.protocol import PROTOCOLS, Protocol, get_protocol
from suite.runner.reference import reference_roster, skip_reason
from suite.runner.spec import RunSpec
from suite.runner.store import open_results
from suite.runner.sweep import WARNING_MODES, WARNINGS_LOG, run_sweep

DEFAULT_PRESET = "quick"


def _names(values: list[str] | None, flag: str = "--tasks") -> list[str] | None:
    if values is None:
        return None
    names = [n for v in values for n in v.split(",") if n]
    if not names and flag != "--tasks":  # an empty --tasks is "the sweep has no runs"
        raise ReachError(f"{flag}: expected names, got {' '.join(map(repr, values))}")
    return names


def _given(value: str | None, flag: str, what: str) -> str | None:
    """``value`` of a path-like flag; an empty one is refused (it would mean 'the default')."""
    if value is not None and not value.strip():
        raise ReachError(f"{flag}: expected {what}, got an empty string")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``reach run``."""
    parser.add_argument("preset", nargs="?", metavar="PRESET",
                        help=f"a preset sweep: {', '.join(PRESETS)} (default {DEFAULT_PRESET}), "
                        f"or a benchmark protocol: {', '.join(PROTOCOLS)} ({cite('protocol')})")
    parser.add_argument("--config", metavar="FILE.toml", help="a sweep configuration file")
    parser.add_argument("--tasks", nargs="+", metavar="TASK",
                        help="tasks / test functions (space or comma separated)")
    parser.add_argument("--optimizers", nargs="+", metavar="NAME",
                        help="optimisers: built-in names (more-rls, cmaes, bobyqa, ...), "
                        "module:factory plug-ins or installed reach_bench.optimizers entry points")
    parser.add_argument("--seeds", metavar="SEEDS", help="seeds: '0-9', '0,1,2', '0-4,7'")
    parser.add_argument("--instances", metavar="INSTANCES",
                        help="problem instances of every task: '1-15', '1,3' (1: the task as "
                        f"published; {cite('instances')})")
    parser.add_argument("--budget", metavar="EPISODES", help="episodes per run (all tasks)")
    parser.add_argument("--engine", choices=("local", "ray"), default="local",
                        help="local processes (default) or Ray tasks")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="runs at a time (default: CPU count / the Ray cluster's CPUs)")
    parser.add_argument("--address", metavar="ADDR", help="Ray cluster address (--engine ray)")
    parser.add_argument("--out", metavar="DIR", help="output folder (default results/<sweep>)")
    parser.add_argument("--no-render", action="store_true", help="skip rendering at the end")
    parser.add_argument("--videos", choices=("best", "all", "none"), default="best",
                        help="videos rendered at the end: one MP4 of the best run per task "
                        "(default), MP4 and GIF of every optimiser, or none")
    parser.add_argument("--rerun", nargs="+", metavar="NAME",
                        help="optimisers whose code changed since their runs in --out were "
                        "made: their runs there are replaced, every other run is kept")
    parser.add_argument("--warnings", choices=WARNING_MODES, default="log",
                        help="warnings raised in the runs: counted on each run's line, text "
                        f"in DIR/{WARNINGS_LOG} (log, default), or also printed (show)")


def _budget(text: str | None) -> int | None:
    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        raise ReachError(
            f"--budget: expected a positive integer (episodes), got {text!r}"
        ) from None
    return parse_budget(value, "--budget")


def _check_out_dir(out: Path) -> None:
    """Refuse an output folder that cannot be created or written, before any work, without
    creating it (a refused sweep leaves no folder): a file is written and removed in the
    folder, or in its nearest existing parent, where the folder would be made."""
    existing = out.absolute()
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    try:
        if not existing.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR))
        fd, probe = tempfile.mkstemp(prefix=".reach-write-test-", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ReachError(f"--out {out}: cannot write there ({exc.strerror or exc})") from exc


def describe_runs(specs: list) -> str:
    """What a sweep runs, in one line: its tasks, optimisers, seeds, instances, budgets."""
    def listed(values) -> str:
        return ", ".join(dict.fromkeys(values))

    budgets = sorted({s.budget for s in specs})
    return (f"tasks {listed(s.task for s in specs)}; optimisers "
            f"{listed(s.optimizer for s in specs)}; seeds "
            f"{compact_range(sorted({s.seed for s in specs}))}; instances "
            f"{compact_range(sorted({s.instance for s in specs}))}; budget "
            f"{', '.join(f'{b:,}' for b in budgets)} episodes")


def render(out_dir: Path, videos: str) -> None:
    """Render the best runs of ``out_dir``; a failure (e.g. no GL) is one line, not fatal."""
    try:
        from suite.report.movies import render_results  # the GL stack: only when rendering
    except ImportError as exc:
        print(f"reach: rendering skipped ({exc})", file=sys.stderr)
        return
    print(f"rendering the best runs into {out_dir / 'renders'} ...", file=sys.stderr)
    try:
        paths = render_results(out_dir, videos=videos)
    except Exception as exc:  # noqa: BLE001 - results are stored; report and go on
        print(f"reach: rendering failed ({type(exc).__name__}: {exc}); the results and the "
              f"leaderboard are complete. Install Mesa's EGL (Debian: apt-get install libegl1 "
              f"libegl-mesa0 libgl1-mesa-dri) and run `reach render {out_dir}`",
              file=sys.stderr)
        return
    print(f"renders: {len(paths)} files in {out_dir / 'renders'}", file=sys.stderr)


def write_outputs(out: Path) -> None:
    """The leaderboard and the plots of ``out``, each path on a line of stderr."""
    with open_results(out) as store:
        print(f"leaderboard: {write_leaderboard(store, out, '--out')}", file=sys.stderr)
        for path in write_plots(store, out / "plots"):
            print(f"plot: {path}", file=sys.stderr)


def _interrupted(exc: KeyboardInterrupt, out: Path) -> int:
    """One line for an interrupted sweep; exit code 128 + the signal (130 SIGINT, 143 SIGTERM)."""
    signum = int(getattr(exc, "signum", signal.SIGINT))
    print(f"reach: interrupted ({signal.Signals(signum).name}); the finished runs are stored in "
          f"{out / 'results.sqlite'}, run the same command again to resume", file=sys.stderr)
    return 128 + signum


def _note_skipped_cells(protocol: Protocol, chosen: list[str], tasks: list[str] | None) -> None:
    """One note line per named built-in optimiser that runs on a board the reference build
    leaves out (its spec's ``unaffordable``: hours to days per run there)."""
    boards = protocol.chosen_boards(tasks)
    for name in chosen:
        left_out = [(b, why) for b in boards if (why := skip_reason(name, b.dim))]
        if left_out:
            where = ", ".join(f"{b.task} (d = {b.dim})" for b, _ in left_out)
            print(f"note: --optimizers {name} runs on {where}, which the reference build "
                  f"leaves out: {left_out[0][1]}; --tasks chooses the boards", file=sys.stderr)


def _unknown_preset(name: str) -> None:
    """Refuse ``name``, naming the presets and protocols (and close matches of both)."""
    try:
        preset(name)  # its hint for a task given where a preset goes
    except ReachError as exc:
        hint = str(exc).partition("; to run the task")[2]
        error = unknown_name("preset or protocol", name, [*PRESETS, *PROTOCOLS])
        raise ReachError(f"{error}; to run the task{hint}" if hint else str(error)) from None


def protocol_plan(args: argparse.Namespace, command: str) -> tuple[SweepPlan, str]:
    """The sweep of ``reach run v1 ...`` and its default folder name: the protocol's boards
    (``--tasks`` a subset), the named optimisers or the reference roster; ``--seeds``,
    ``--instances`` and ``--budget`` refused (the protocol fixes them)."""
    protocol = get_protocol(args.preset)
    for flag in ("seeds", "instances", "budget"):
        if getattr(args, flag) is not None:
            raise ReachError(f"--{flag}: protocol {protocol.name} fixes its instances, "
                             f"seeds and budgets ({cite('protocol')}); --optimizers "
                             "chooses what runs, --tasks a subset of its boards")
    chosen = _names(args.optimizers, "--optimizers")
    tasks = _names(args.tasks)
    if tasks == []:
        raise ReachError(f"--tasks: expected board names of protocol {protocol.name} "
                         f"({', '.join(b.task for b in protocol.boards)}), got "
                         f"{' '.join(map(repr, args.tasks))}")
    config = protocol.config([OptimizerChoice(n, where="--optimizers") for n in chosen]
                             if chosen else reference_roster(protocol),
                             tasks=tasks if args.tasks is not None else None)
    _note_skipped_cells(protocol, chosen or [], tasks)
    name = (f"{config.name}, optimizers {' '.join(args.optimizers)}" if args.optimizers
            else f"{config.name}, the reference roster")
    if args.tasks is not None:
        name += f", boards {' '.join(args.tasks)}"
    specs = config.runs()
    overridden = args.optimizers is not None or args.tasks is not None
    manifest = Manifest.of(name, describe_runs(specs) if overridden else config.description,
                           specs, command=command, protocol=protocol.name)
    return _plan(config, specs, manifest, args), config.name


def preset_plan(args: argparse.Namespace, command: str) -> tuple[SweepPlan, str]:
    """The sweep of a preset or ``--config FILE`` with the command line's overrides, and
    its default folder name."""
    if args.preset is not None and args.preset not in PRESETS:
        _unknown_preset(args.preset)
    config = load_config(args.config) if args.config else preset(args.preset or DEFAULT_PRESET)
    config = apply_overrides(
        config, tasks=_names(args.tasks), optimizers=_names(args.optimizers, "--optimizers"),
        seeds=parse_seeds(args.seeds, "--seeds") if args.seeds is not None else None,
        instances=(parse_instances(args.instances, "--instances")
                   if args.instances is not None else None),
        budget=_budget(args.budget),
    )
    specs = config.runs()
    overridden = any(v is not None for v in (args.tasks, args.optimizers, args.seeds,
                                             args.instances, args.budget))
    # the preset's description says what the preset runs; an overridden sweep, what it ran
    manifest = Manifest.of(f"{config.name}, overridden on the command line" if overridden
                           else config.name,
                           describe_runs(specs) if overridden else config.description, specs,
                           command=command)
    return _plan(config, specs, manifest, args), config.name


def _plan(config: SweepConfig, specs: list[RunSpec], manifest: Manifest,
          args: argparse.Namespace) -> SweepPlan:
    return SweepPlan(specs, manifest, config.origin, config.task_origin,
                     tuple(_names(args.rerun, "--rerun") or ()))


def run(args: argparse.Namespace) -> int:
    """Plan, check and execute the sweep."""
    for flag, what in (("config", "a TOML file"), ("out", "a folder"),
                       ("address", "HOST:PORT or ray://HOST:PORT")):
        _given(getattr(args, flag), f"--{flag}", what)
    if args.preset and args.config:
        raise ReachError(f"give a PRESET or --config, not both (got {args.preset!r} and "
                         f"--config {args.config})")
    if args.workers is not None and args.workers < 1:
        raise ReachError(f"--workers: expected a positive integer, got {args.workers}")
    if args.address and args.engine != "ray":
        raise ReachError("--address: only with --engine ray")
    command = shlex.join(["reach", *(args.argv or [])])
    plan, name = (protocol_plan if args.preset in PROTOCOLS else preset_plan)(args, command)
    out = Path(args.out) if args.out else Path("results") / name
    _check_out_dir(out)
    try:
        # SIGTERM is handled like Ctrl-C, during the sweep and while the outputs are written;
        # once it has stopped the sweep, the reach process ignores more of it to its exit
        with interrupt_on_sigterm(then_ignore=getattr(args, "own_process", False)):
            report = run_sweep(plan, out, engine=args.engine, workers=args.workers or None,
                               address=args.address,
                               on_run_stored=lambda store: write_leaderboard(store, out, "--out"),
                               warnings=args.warnings)
            print(f"{report.planned} runs: {report.skipped} already finished, "
                  f"{report.finished} finished now, {len(report.failed)} failed; results in "
                  f"{out / 'results.sqlite'}", file=sys.stderr)
            write_outputs(out)
            if not args.no_render and args.videos is not None:
                render(out, args.videos)
            with open_results(out) as store:
                print(f"report page: {write_report_page(store, out, '--out')}", file=sys.stderr)
    except KeyboardInterrupt as exc:
        return _interrupted(exc, out)
    return 1 if report.failed else 0
