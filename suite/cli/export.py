"""``reach export DIR --format ioh|csv|coco [--out PATH]``: a results folder for other analysers.

* ``ioh`` (default ``DIR/ioh/``): the IOHprofiler format, for IOHanalyzer and
  ``iohinspector`` (:func:`suite.report.export.export_ioh`);
* ``coco`` (default ``DIR/coco/``): COCO's data format, for ``cocopp``
  (``python -m cocopp DIR/coco/<algorithm> ...``; :func:`suite.report.coco.export_coco`);
* ``csv`` (default ``DIR/iterations.csv``): one row per iteration of every finished run.

Each is written under a temporary name beside ``--out`` and renamed into place when
complete, so an interrupted export never leaves a half-written file or folder under the
final name (a previous export there is replaced only then).
"""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

from suite.errors import ReachError
from suite.files import io_error
from suite.report.coco import export_coco
from suite.report.export import FORMATS, export_csv, export_ioh
from suite.runner.store import open_results

DEFAULTS = {"ioh": "ioh", "csv": "iterations.csv", "coco": "coco"}  # under DIR


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``reach export``."""
    parser.add_argument("dir", metavar="DIR", help="a results folder of `reach run --out`")
    parser.add_argument("--format", choices=FORMATS, default="ioh",
                        help="ioh (IOHprofiler folders, default), csv (one row per iteration) "
                             "or coco (COCO's folders, for cocopp)")
    parser.add_argument("--out", metavar="PATH",
                        help="where to write (default DIR/ioh, DIR/iterations.csv or DIR/coco)")


def run(args: argparse.Namespace) -> int:
    """Write the export and print what was written."""
    if args.out is not None and not args.out.strip():  # "" would mean the default
        raise ReachError("--out: expected a path, got an empty string")
    out_dir = Path(args.dir)
    default = out_dir / DEFAULTS[args.format]
    target = Path(args.out) if args.out else default
    temp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    with open_results(out_dir) as store:
        try:
            if args.format == "ioh":
                paths = export_ioh(store, temp)
            elif args.format == "coco":
                paths = export_coco(store, temp)
            else:
                paths = [export_csv(store, temp)]
            if paths:
                _into_place(temp, target)
        except OSError as exc:
            raise io_error("--out", target, exc) from None
        finally:
            _remove(temp)
    paths = [target / p.relative_to(temp) if p != temp else target for p in paths]
    if not paths:
        raise ReachError(f"{out_dir}: no finished runs to export")
    for path in paths:
        print(path)
    return 0


def _remove(path: Path) -> None:
    """Remove the temporary ``path`` if it is there (best effort: where it could not be
    made, as under a file, unlinking fails too, and the error of making it is the one)."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
        return
    try:
        path.unlink(missing_ok=True)
    except OSError:
        pass


def _into_place(temp: Path, target: Path) -> None:
    """Rename the complete ``temp`` to ``target``; an old folder there goes only then."""
    if target.is_dir() and not target.is_symlink():
        old = target.with_name(f".{target.name}.{os.getpid()}.old")
        target.rename(old)
        temp.rename(target)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(temp, target)
