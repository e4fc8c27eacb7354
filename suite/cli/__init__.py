"""The ``reach`` command line: one sub-command per job.

Every user error (``ValueError`` from validation, bad paths) becomes one line on stderr
and exit code 2; argparse errors too (usage is one ``--help`` away). A closed pipe on
stdout (``reach tasks --all | head -1``) ends the command quietly with exit code 141
(128 + SIGPIPE), as a command killed by the signal reports in a shell.
"""

from __future__ import annotations

import argparse
import importlib
import os
import select
import signal
import sys

# sub-command -> (module, one-line help). Each module defines
# ``add_arguments(parser)`` and ``run(args) -> int``; modules are imported only when used.
COMMANDS: dict[str, tuple[str, str]] = {
    "tasks": ("suite.cli.tasks", "list the tasks and test functions"),
    "run": ("suite.cli.run", "run a sweep of task x optimiser x seed"),
    "leaderboard": ("suite.cli.leaderboard", "print the leaderboard of a results folder"),
    "render": ("suite.cli.render", "render best episodes or a weight vector off-screen"),
    "export": ("suite.cli.export", "export a results folder (IOHprofiler, COCO, CSV)"),
    "archive": ("suite.cli.archive", "add a protocol folder's runs to a reference archive"),
    "bench": ("suite.cli.bench", "speed and sample-efficiency benchmarks"),
    "docs": ("suite.cli.docs", "list the documentation's pages, or print one"),
}


class UserError(Exception):
    """Raised by the parser instead of printing usage and exiting."""


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line, exit code 2."""

    def error(self, message: str):  # noqa: D102 - argparse API
        raise UserError(f"{self.prog}: error: {message}")


def version_line() -> str:
    """``reach 0.1.0 (commit abc123)``: the installed distribution's version, and the commit
    of the checkout it runs from (``-dirty`` with local changes; none when installed from a
    wheel or an sdist, where no checkout is around)."""
    from importlib import metadata
    from pathlib import Path

    try:
        version = metadata.version("reach-bench")
    except metadata.PackageNotFoundError:
        version = "unknown (not installed)"
    from suite.runner.manifest import git_commit

    commit = git_commit(Path(__file__).resolve().parent)
    where = "not a git checkout" if commit == "unknown" else f"commit {commit}"
    return f"reach {version} ({where})"


class _Version(argparse.Action):
    """``--version``: the line is made only when asked for (it asks git)."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(version_line())
        parser.exit()


def build_parser(command: str | None = None) -> OneLineParser:
    """The parser; only the module of ``command`` (the one being run) is imported.

    Importing a command's module may load MuJoCo's GL stack (rendering); keeping the
    other commands' modules unloaded means a broken GL setting cannot break ``reach tasks``.
    """
    parser = OneLineParser(
        prog="reach",
        description="Benchmark suite for episodic policy search on a simulated 5-link arm.",
    )
    parser.add_argument("--version", action=_Version, nargs=0,
                        help="the suite's version and the commit it runs from")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for name, (module_name, help_text) in COMMANDS.items():
        sp = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            module = importlib.import_module(module_name)
            module.add_arguments(sp)
            sp.set_defaults(_run=module.run)
    return parser


def _reader_gone(stream) -> bool:
    """Whether ``stream`` is a pipe whose reading end was closed (poll reports an error)."""
    try:
        poller = select.poll()
        poller.register(stream.fileno(), select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poller.poll(0))
    except (OSError, ValueError, AttributeError):  # not a file (captured output)
        return False


def _closed_pipe() -> int:
    """Quiet end on a closed stdout: later writes (the interpreter's flush) go nowhere."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a file (captured): nothing to redirect
        pass
    return 128 + signal.SIGPIPE


def main(argv: list[str] | None = None) -> int:
    """The ``reach`` command on ``argv``; its exit code. Without ``argv``, this process's
    command line, and the command owns the process's signals to its end (``reach run``
    ignores a SIGTERM that comes after one has stopped its sweep)."""
    own_process = argv is None
    argv = sys.argv[1:] if argv is None else argv
    try:
        try:
            return _main(argv, own_process)
        finally:
            sys.stdout.flush()  # a closed pipe shows here, while it can still be handled
    except BrokenPipeError:
        return _closed_pipe()


def _main(argv: list[str], own_process: bool = False) -> int:
    try:
        command = next((a for a in argv if not a.startswith("-")), None)
        parser = build_parser(command if command in COMMANDS else None)
        args = parser.parse_args(argv)
        args.argv = list(argv)
        args.own_process = own_process
        if args.command is None:
            parser.print_help()
            return 2
        return int(args._run(args) or 0)
    except UserError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except BrokenPipeError:
        if _reader_gone(sys.stdout) or _reader_gone(sys.stderr):
            raise  # handled by main(): quiet
        print("reach: error: a pipe closed under the command (Broken pipe)", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"reach: error: {_io_message(exc, locals().get('args'))}", file=sys.stderr)
        return 2
    except (ValueError, ImportError, RuntimeError) as exc:
        print(f"reach: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("reach: interrupted", file=sys.stderr)
        return 130


# sub-command -> (its output flag, the default output under DIR): an I/O error that
# escapes a command is told as a failure to write there, in the words of its cause
OUTPUTS: dict[str, tuple[str, str | None]] = {
    "run": ("--out", None), "render": ("--out", "renders"), "export": ("--out", None),
    "archive": ("--out", None), "leaderboard": ("--page", None),
}


def _io_message(exc: OSError, args: argparse.Namespace | None) -> str:
    """One line for an I/O error: the path it concerns and the argument that named it."""
    from suite.files import io_error

    flag, under = OUTPUTS.get(getattr(args, "command", None) or "", (None, None))
    given = getattr(args, flag.lstrip("-"), None) if flag else None
    if given is None and under is not None and getattr(args, "dir", None):
        given = os.path.join(args.dir, under)
    if flag and given:
        return str(io_error(flag, exc.filename or given, exc, given))
    if exc.filename is not None:
        return f"{exc.filename}: {exc.strerror}"
    return str(exc)


if __name__ == "__main__":
    sys.exit(main())
