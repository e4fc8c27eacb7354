"""Exports of a results folder for the standard analysers: IOHprofiler and plain CSV.

``ioh``: the IOHprofiler format that IOHanalyzer and ``iohinspector`` read (the layout the
``ioh`` package's ``Analyzer`` logger writes): one folder per algorithm, in it per
function a meta file ``IOHprofiler_f<id>_<name>.json`` and a data file
``data_f<id>_<name>/IOHprofiler_f<id>_DIM<d>.dat`` with one block per run, a header line
``evaluations raw_y`` and a line for every improvement. Here an *algorithm* is an
optimiser with its options, a *function* a task with its objective options (and its
budget where a folder holds several), ``raw_y`` the target error of
:mod:`suite.objectives.targets` (largest waypoint error in metres, or ``f - f*``;
minimised) and a run's instance the task's instance (:mod:`suite.tasks.instances`; the
seeds of one instance are repeated runs of it, as COCO and IOH count them). A
line is written at every episode that improved the best error; the store keeps the best
episode of every iteration, which is each improvement. IOH readers split runs at
evaluation 1, so a run whose first episode was not the best of its iteration (whose error
is not stored) starts with ``1 inf``, the value of an episode without a valid error.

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
from suite.runner.store import KEY_FIELDS, ResultsStore

FORMATS = ("ioh", "csv")
IOH_VERSION = "0.3.22"  # the ioh release whose Analyzer layout this follows


def _algorithm(row: RunRow) -> str:
    return safe_name(row.key.optimizer_label)


def _function(row: RunRow, budgets: dict[tuple, set[int]]) -> str:
    k = row.key
    name = k.task + "".join(f"_{o}-{v}" for o, v in sorted(k.objective_options_dict.items()))
    if len(budgets[(k.task, k.objective_options)]) > 1:
        name += f"_budget{k.budget}"
    return safe_name(name)


def improvements(records: list[IterationRecord]) -> list[tuple[int, float]]:
    """``(episode, error)`` of each episode that improved the best error, led by episode 1."""
    out: list[tuple[int, float]] = []
    best = math.inf
    for r in records:
        if r.error < best:
            best = r.error
            out.append((r.error_episode, best))
    if not out or out[0][0] != 1:
        out.insert(0, (1, math.inf))
    return out


def export_ioh(store: ResultsStore, out_dir: str | Path) -> list[Path]:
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
            steps = improvements(store.iterations(r.id))
            lines = ["evaluations raw_y"] + [f"{e} {y:.10g}" for e, y in steps]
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


def export_csv(store: ResultsStore, path: str | Path) -> Path:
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
