"""``reach tasks``: a table of the tasks (and test functions) with one line each."""

from __future__ import annotations

import argparse

from suite import tasks
from suite.objectives import testfunctions


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--all", action="store_true", help="also list the optimisation test functions"
    )


def task_table(include_test_functions: bool = False) -> str:
    rows = [(name, spec.description) for name, spec in tasks.TASKS.items()]
    if include_test_functions:
        rows += [(f"{name}-D", desc) for name, desc in testfunctions.describe().items()]
    width = max(len(name) for name, _ in rows)
    lines = [f"{'task'.ljust(width)}  description", f"{'-' * width}  {'-' * 11}"]
    lines += [f"{name.ljust(width)}  {desc}" for name, desc in rows]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    print(task_table(args.all))
    return 0
