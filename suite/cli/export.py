"""``reach export DIR --format ioh|csv [--out PATH]``: a results folder for other analysers.

* ``ioh`` (default ``DIR/ioh/``): the IOHprofiler format, for IOHanalyzer and
  ``iohinspector`` (:func:`suite.report.export.export_ioh`);
* ``csv`` (default ``DIR/iterations.csv``): one row per iteration of every finished run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from suite.errors import ReachError
from suite.report.export import FORMATS, export_csv, export_ioh
from suite.runner.store import open_results


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``reach export``."""
    parser.add_argument("dir", metavar="DIR", help="a results folder of `reach run --out`")
    parser.add_argument("--format", choices=FORMATS, default="ioh",
                        help="ioh (IOHprofiler folders, default) or csv (one row per iteration)")
    parser.add_argument("--out", metavar="PATH",
                        help="where to write (default DIR/ioh or DIR/iterations.csv)")


def run(args: argparse.Namespace) -> int:
    """Write the export and print what was written."""
    if args.out is not None and not args.out.strip():  # "" would mean the default
        raise ReachError("--out: expected a path, got an empty string")
    out_dir = Path(args.dir)
    default = out_dir / ("ioh" if args.format == "ioh" else "iterations.csv")
    target = Path(args.out) if args.out else default
    with open_results(out_dir) as store:
        try:
            if args.format == "ioh":
                paths = export_ioh(store, target)
            else:
                paths = [export_csv(store, target)]
        except OSError as exc:
            raise ReachError(f"--out {target}: cannot write there ({exc.strerror or exc})") \
                from exc
    if not paths:
        raise ReachError(f"{out_dir}: no finished runs to export")
    for path in paths:
        print(path)
    return 0
