"""Leaderboards: per task, optimisers ranked by episodes to target (COCO's aRT).

For each task and optimiser (with its options), over the finished runs:

* ``success``: fraction of runs that reached the task's target
  (:mod:`suite.objectives.targets`);
* ``median episodes``: median of the episodes to target over the successful runs
  (the 1-based index of the first episode that reached it);
* ``aRT``: the average running time of COCO (Hansen et al. 2016): episodes spent over all
  runs, a successful run counting its episodes until success and an unsuccessful one all
  the episodes it spent (its budget, less the remainder of an iteration that did not fit,
  or less if the optimiser stopped early), divided by the number of successes; ``inf``
  when no run succeeded;
* median [IQR] of the final return (mean return of the last iteration) and of the best
  return (best episode of the run).

Ranking: by aRT, then by higher success rate, then by higher median best return. Runs
that failed (status ``failed``) or are unfinished are left out and counted in ``note``.
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from suite.runner.store import ResultsStore, RunRow, open_results

FORMATS = ("md", "html", "csv")
LEADERBOARD_FILE = "leaderboard.md"


@dataclass(frozen=True)
class Entry:
    """One optimiser's line on a task's leaderboard."""

    rank: int
    task: str
    optimizer: str
    options: dict
    runs: int
    successes: int
    success_rate: float
    median_episodes: float | None  # over successful runs; None without any
    art: float  # inf without any success
    final_return: tuple[float, float, float]  # median, 25 %, 75 %
    best_return: tuple[float, float, float]

    @property
    def label(self) -> str:
        """The optimiser's name with its non-default options."""
        if not self.options:
            return self.optimizer
        opts = ", ".join(f"{k}={v}" for k, v in sorted(self.options.items()))
        return f"{self.optimizer} ({opts})"


@dataclass
class Leaderboard:
    """Per-task ranked entries, with the targets and a note on runs left out."""

    tasks: dict[str, list[Entry]]
    targets: dict[str, str]
    note: str = ""


def _quartiles(values: list[float]) -> tuple[float, float, float]:
    q1, med, q3 = np.percentile(np.asarray(values, dtype=np.float64), [25, 50, 75])
    return float(med), float(q1), float(q3)


def aggregate(task: str, optimizer: str, options: dict, runs: list[RunRow]) -> Entry:
    """The leaderboard numbers of the finished ``runs`` of one optimiser on one task."""
    solved = [r.solved_at for r in runs if r.solved_at is not None]
    spent = sum(r.solved_at if r.solved_at is not None else (r.episodes or 0) for r in runs)
    art = spent / len(solved) if solved else math.inf
    return Entry(
        rank=0, task=task, optimizer=optimizer, options=options, runs=len(runs),
        successes=len(solved), success_rate=len(solved) / len(runs),
        median_episodes=float(np.median(solved)) if solved else None, art=art,
        final_return=_quartiles([r.final_return for r in runs]),
        best_return=_quartiles([r.best_return for r in runs]),
    )


def compute_leaderboard(store: ResultsStore) -> Leaderboard:
    """The leaderboard of every task in ``store``."""
    from suite.objectives.targets import describe_target

    groups: dict[tuple[str, str, str], list[RunRow]] = {}
    left_out = 0
    for row in store.runs():
        if row.status != "finished" or row.best_return is None:
            left_out += 1
            continue
        groups.setdefault((row.key.task, row.key.optimizer, row.key.options), []).append(row)
    tasks: dict[str, list[Entry]] = {}
    for (task, optimizer, options), runs in groups.items():
        tasks.setdefault(task, []).append(aggregate(task, optimizer, json.loads(options), runs))
    for task, entries in tasks.items():
        entries.sort(key=lambda e: (e.art, -e.success_rate, -e.best_return[0], e.label))
        tasks[task] = [_with_rank(e, i + 1) for i, e in enumerate(entries)]
    note = f"{left_out} runs failed or unfinished, left out" if left_out else ""
    return Leaderboard(dict(sorted(tasks.items())), {t: describe_target(t) for t in tasks}, note)


def _with_rank(entry: Entry, rank: int) -> Entry:
    return Entry(**{**entry.__dict__, "rank": rank})


# -- formatting ----------------------------------------------------------------------------
COLUMNS = ("rank", "optimizer", "runs", "success", "median episodes", "aRT",
           "final return median [IQR]", "best return median [IQR]")


def _num(x: float | None) -> str:
    if x is None:
        return "-"
    if math.isinf(x):
        return "inf"
    return f"{x:.0f}" if abs(x) >= 100 or float(x).is_integer() else f"{x:.4g}"


def _iqr(q: tuple[float, float, float]) -> str:
    return f"{q[0]:.4g} [{q[1]:.4g}, {q[2]:.4g}]"


def _cells(e: Entry) -> list[str]:
    return [str(e.rank), e.label, str(e.runs), f"{e.successes}/{e.runs}",
            _num(e.median_episodes), _num(e.art), _iqr(e.final_return), _iqr(e.best_return)]


def format_markdown(board: Leaderboard) -> str:
    lines = ["# Leaderboard", ""]
    if not board.tasks:
        lines.append("No finished runs yet.")
    for task, entries in board.tasks.items():
        lines += [f"## {task}", "", f"Target: {board.targets[task]}. Ranked by aRT "
                  "(episodes spent over all runs / successes).", ""]
        lines.append("| " + " | ".join(COLUMNS) + " |")
        lines.append("|" + "|".join("---:" if c not in ("optimizer",) else "---"
                                    for c in COLUMNS) + "|")
        lines += ["| " + " | ".join(_cells(e)) + " |" for e in entries]
        lines.append("")
    if board.note:
        lines += [f"_{board.note}_", ""]
    return "\n".join(lines)


def format_html(board: Leaderboard) -> str:
    out = ["<!doctype html>", "<html><head><meta charset='utf-8'><title>Leaderboard</title>"
           "</head><body>", "<h1>Leaderboard</h1>"]
    for task, entries in board.tasks.items():
        out.append(f"<h2>{html.escape(task)}</h2><p>Target: {html.escape(board.targets[task])}"
                   "</p><table border='1'>")
        out.append("<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in COLUMNS) + "</tr>")
        for e in entries:
            out.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in _cells(e)) + "</tr>")
        out.append("</table>")
    if board.note:
        out.append(f"<p><em>{html.escape(board.note)}</em></p>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


CSV_COLUMNS = ("task", "rank", "optimizer", "options", "runs", "successes", "success_rate",
               "median_episodes", "aRT", "final_return_median", "final_return_q1",
               "final_return_q3", "best_return_median", "best_return_q1", "best_return_q3")


def format_csv(board: Leaderboard) -> str:
    """Full-precision numbers (``repr`` of floats), one row per entry."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for task, entries in board.tasks.items():
        for e in entries:
            w.writerow([task, e.rank, e.optimizer, json.dumps(e.options, sort_keys=True), e.runs,
                        e.successes, repr(e.success_rate),
                        "" if e.median_episodes is None else repr(e.median_episodes),
                        repr(e.art), *map(repr, e.final_return), *map(repr, e.best_return)])
    return buf.getvalue()


def format_leaderboard(board: Leaderboard, fmt: str = "md") -> str:
    """The leaderboard as ``md``, ``html`` or ``csv`` text."""
    if fmt not in FORMATS:
        from suite.errors import unknown_name

        raise unknown_name("format", str(fmt), FORMATS)
    return {"md": format_markdown, "html": format_html, "csv": format_csv}[fmt](board)


def write_leaderboard(store: ResultsStore, out_dir: str | Path) -> Path:
    """Write ``out_dir/leaderboard.md`` and return its path."""
    path = Path(out_dir) / LEADERBOARD_FILE
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text(format_markdown(compute_leaderboard(store)), encoding="utf-8")
    tmp.replace(path)
    return path


def leaderboard_of(out_dir: str | Path, fmt: str = "md") -> str:
    """The leaderboard text of results folder ``out_dir``."""
    if fmt not in FORMATS:
        format_leaderboard(Leaderboard({}, {}), fmt)  # raises with close matches
    with open_results(out_dir) as store:
        return format_leaderboard(compute_leaderboard(store), fmt)
