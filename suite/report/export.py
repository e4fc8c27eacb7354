"""Exports of a results folder for the standard analysers: IOHprofiler, COCO, plain CSV.

``ioh``: the IOHprofiler format that IOHanalyzer and ``iohinspector`` read (the layout the
``ioh`` package's ``Analyzer`` logger writes): one folder per algorithm, in it per
function a meta file ``IOHprofiler_f<id>_<name>.json`` and a data file
``data_f<id>_<name>/IOHprofiler_f<id>_DIM<d>.dat`` with one block per run (in the order
of the meta file's ``runs``: by instance, then seed), a header line ``evaluations raw_y``
and a line for every improvement. Here an *algorithm* is an optimiser with its options, a
*function* a task with its objective options (and its budget where a folder holds
several), ``raw_y`` the target error of :mod:`suite.objectives.targets` (largest waypoint
error in metres, or ``f - f*``; minimised) and a run's instance the task's instance
(:mod:`suite.tasks.instances`; the seeds of one instance are repeated runs of it, as COCO
and IOH count them).

The lines of a block (:func:`improvements`) are the episodes known to have improved the
best error: the best episode of each stored iteration that improved it, with its error
(the store keeps only that episode of an iteration), and the first episode that reached
each target of the task's ladder (``RunSummary.hits``), with the target as its value
(the store keeps that episode, not its error, which is at or below the target). They are
sorted by evaluation, one per evaluation, each value strictly below the one before (as
the ``Analyzer`` writes improvements only). So the first line at or below a target is
the run's first hit of it as the suite counts it, even where that episode was not the
best of its iteration, and a run that never reached a target has no line at or below
it. IOH readers split runs at evaluation 1, so a block whose episode 1 is not among those
(not the best of its iteration and below no target) starts with ``1 inf``, the value of
an episode without a valid error. Values are written in full precision (``repr``), so
that a target reads back as itself and an error just above a target does not round onto
it. No line is added at the run's last episode: the meta file's ``evals`` is all the run
spent, its ``best`` the block's last line. The ERT of a target computed from these files
(a successful run counting the evaluation of its first line at or below the target, an
unsuccessful one its ``evals``, divided by the successes) is then the suite's aRT
(:func:`suite.report.performance.art`) of the same runs (``tests/suite/test_export.py``
compares them). ``iohinspector.aggregate_running_time`` differs from it by its
conventions: it takes its own grid of targets, and counts an unsuccessful run as the
largest evaluation in the data it is given, not the run's ``evals``.

``coco``: COCO's data format, for ``cocopp``, in :mod:`suite.report.coco` (with the same
algorithm and function names and function ids).

``csv``: one row per stored iteration of every finished run, with the run's key.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import fields
from pathlib import Path

from suite.objectives import ladder
from suite.report.files import safe_name
from suite.runner.records import IterationRecord, RunRow
from suite.runner.schema import KEY_FIELDS
from suite.runner.store import Store

FORMATS = ("ioh", "csv", "coco")
IOH_VERSION = "0.3.22"  # the ioh release whose Analyzer layout this follows


def _algorithm(row: RunRow) -> str:
    return safe_name(row.key.optimizer_label)


def _function(row: RunRow, budgets: dict[tuple, set[int]]) -> str:
    k = row.key
    name = k.task + "".join(f"_{o}-{v}" for o, v in sorted(k.objective_options_dict.items()))
    if len(budgets[(k.task, k.objective_options)]) > 1:
        name += f"_budget{k.budget}"
    return safe_name(name)


def improvements(records: list[IterationRecord],
                 hits: dict[float, int | None] | None = None) -> list[tuple[int, float]]:
    """``(episode, best error)`` of each episode known to have improved the best error:
    the best episode of each stored iteration that did, and the first episode that
    reached each target of ``hits`` (``RunSummary.hits``: target -> episode or None), with
    the target as its error. Sorted by episode, one per episode, strictly decreasing, led
    by episode 1 (``inf`` where its error is unknown)."""
    known = [(r.error_episode, r.error) for r in records]
    known += [(h, t) for t, h in (hits or {}).items() if h is not None]
    out: list[tuple[int, float]] = []
    best = math.inf
    # by episode, the smallest value of an episode first: later ones of it do not improve
    for episode, error in sorted(known):
        if error < best:
            best = error
            out.append((int(episode), float(best)))
    if not out or out[0][0] != 1:
        out.insert(0, (1, math.inf))
    return out


def export_ioh(store: Store, out_dir: str | Path) -> list[Path]:
    """Write the IOHprofiler folders of every finished run; returns the meta files."""
    out_dir = Path(out_dir)
    rows = store.runs(status="finished")
    budgets: dict[tuple, set[int]] = {}
    for r in rows:
        budgets.setdefault((r.key.task, r.key.objective_options), set()).add(r.key.budget)
    function_ids = {name: i + 1 for i, name in enumerate(sorted({_function(r, budgets)
                                                                 for r in rows}))}
    groups: dict[tuple[str, str], list[RunRow]] = {}
    for r in rows:
        groups.setdefault((_algorithm(r), _function(r, budgets)), []).append(r)
    written = []
    for (algorithm, function), runs in sorted(groups.items()):
        fid = function_ids[function]
        folder = out_dir / algorithm
        dim = int(runs[0].summary.dim)
        data_rel = Path(f"data_f{fid}_{function}") / f"IOHprofiler_f{fid}_DIM{dim}.dat"
        (folder / data_rel.parent).mkdir(parents=True, exist_ok=True)
        meta_runs, blocks = [], []
        for r in sorted(runs, key=lambda r: (r.key.instance, r.key.seed)):
            steps = improvements(store.iterations(r.id), r.summary.hits)
            lines = ["evaluations raw_y"] + [f"{e} {float(y)!r}" for e, y in steps]
            blocks.append("\n".join(lines))
            best_e, best_y = steps[-1]
            meta_runs.append({"instance": int(r.key.instance),
                              "evals": int(r.summary.episodes),
                              "best": {"evals": int(best_e), "y": best_y, "x": []}})
        (folder / data_rel).write_text("\n".join(blocks) + "\n", encoding="utf-8")
        lad = ladder(runs[0].key.task)
        meta = {
            "version": IOH_VERSION, "suite": "reach-bench", "function_id": fid,
            "function_name": function, "maximization": False,
            "algorithm": {"name": algorithm,
                          "info": f"reach-bench; raw_y = {lad.measure}"},
            "attributes": ["evaluations", "raw_y"],
            "scenarios": [{"dimension": dim, "path": str(data_rel),
                           "runs": meta_runs}],
        }
        path = folder / f"IOHprofiler_f{fid}_{function}.json"
        path.write_text(json.dumps(meta, indent=1), encoding="utf-8")
        written.append(path)
    return written


CSV_COLUMNS = (*KEY_FIELDS, *(f.name for f in fields(IterationRecord)))


def export_csv(store: Store, path: str | Path) -> Path:
    """Write one row per iteration of every finished run (full-precision floats)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(CSV_COLUMNS)
        for r in store.runs(status="finished"):
            key = [getattr(r.key, f) for f in KEY_FIELDS]
            for rec in store.iterations(r.id):
                w.writerow(key + [repr(v) if isinstance(v, float) else v
                                  for v in (getattr(rec, f.name) for f in fields(rec))])
    return path


__all__ = ["CSV_COLUMNS", "FORMATS", "export_csv", "export_ioh", "improvements"]
