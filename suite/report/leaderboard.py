"""Leaderboards: per task, optimisers ranked by aRT at the headline target of its ladder.

Runs are grouped by everything that defines them, so that nothing mixes silently: one
board per ``(task, objective options, budget)``, one entry per ``(optimizer, options)``
in it, over every (instance, seed) pair it ran, as COCO aggregates over instances (a
board can also show one instance: ``compute_leaderboard(store, instance=k)``). For each
entry over its finished runs (:mod:`suite.report.performance`):

* success at every target of the task's ladder (:mod:`suite.objectives.targets`) and the
  aRT there; the headline target (1 cm, or ``f - f* < 1e-8``) with its bootstrap
  confidence interval, and the stragglers there (runs that missed it or took more than 3x
  the median run: stalls that the aRT averages away);
* median [IQR] of the best error a run reached (``inf`` for a run with no collision-free
  episode) and of its best return;
* time as well as episodes (COCO's timing experiment): the optimiser's own CPU time per
  episode (median over runs of its ``ask``/``tell`` CPU seconds over its episodes) and the
  wall time to the headline target, as an aRT in seconds;
* whether it differs significantly from the next entry (:mod:`suite.report.significance`:
  rank-sum test on runtimes, failures last, Bonferroni over the boards).

Across the boards, the pooled ranking (:mod:`suite.report.pooled`) ranks the optimisers by
the geometric mean of their aRT relative to the best per board, a failure counting as ten
budgets, so that failing a task costs there.

Ranking: by aRT at the headline target; ties (typically: nobody there) broken by the aRT
at the hardest target where anyone on the board succeeded, then at the next easier ones,
then by the median best error. Failed or unfinished runs are left out and counted.
"""

from __future__ import annotations

import json
import math
from collections.abc import Collection
from dataclasses import dataclass, field, replace

import numpy as np

from suite.errors import unknown_name
from suite.objectives import ladder
from suite.objectives.targets import TargetLadder
from suite.report.performance import (
    art,
    art_interval,
    quartiles,
    stragglers,
)
from suite.report.pooled import BoardResult, PooledEntry, pooled_ranking
from suite.report.significance import Outcome, holm, rank_sum_p
from suite.runner.records import RunRow, options_label, source_label
from suite.runner.store import Store


@dataclass(frozen=True)
class Entry:
    """One optimiser's line on a board."""

    rank: int
    optimizer: str
    options: dict
    runs: int
    hits: tuple[int, ...]  # per target of the ladder: runs that reached it
    art: tuple[float, ...]  # per target: aRT (inf without a success)
    art_interval: tuple[float, float]  # at the headline target
    stragglers: int  # at the headline target: runs unsolved or beyond 3x the median run
    best_error: tuple[float, float, float]  # median, 25 %, 75 %
    best_return: tuple[float, float, float]
    outcomes: tuple[Outcome, ...] = ()  # per run, at the headline target (significance)
    cpu_per_episode: float = math.nan  # seconds: median over runs of the optimiser's CPU
    seconds_to_headline: float = math.inf  # aRT in wall seconds at the headline target
    p_next: float | None = None  # corrected p of the rank-sum test against the next entry
    p_versus: float | None = None  # Holm-corrected p against the named baseline (--versus)
    source: str = ""  # the archive its runs came from (RunRow.source); empty: the folder's

    @property
    def name(self) -> str:
        """The optimiser's name with its non-default options (what ``--versus`` names)."""
        return options_label(self.optimizer, self.options)

    @property
    def label(self) -> str:
        """:attr:`name` with the archive it came from: ``cmaes [ref v1]``."""
        return source_label(self.optimizer, self.options, self.source)


@dataclass(frozen=True)
class Board:
    """The ranked entries of one ``(task, objective options, budget)``."""

    task: str
    objective_options: dict
    budget: int
    ladder: TargetLadder
    entries: list[Entry]
    instances: tuple[int, ...] = (1,)
    seeds: tuple[int, ...] = ()

    @property
    def title(self) -> str:
        opts = "".join(f", {k}={v}" for k, v in sorted(self.objective_options.items()))
        return (f"{self.task}{opts} (budget {self.budget:,} episodes; instances "
                f"{compact_range(self.instances)} x seeds {compact_range(self.seeds)})")

    @property
    def name(self) -> str:
        """The board's short name in the pooled ranking."""
        opts = "".join(f", {k}={v}" for k, v in sorted(self.objective_options.items()))
        return f"{self.task}{opts} @ {self.budget:,}"


@dataclass
class Leaderboard:
    """Every board of a results folder, its manifest, the pooled ranking across the boards
    and a note on runs left out."""

    boards: list[Board]
    manifest: dict
    note: str = ""
    pooled: list[PooledEntry] = field(default_factory=list)
    pooled_left_out: list[str] = field(default_factory=list)
    versus: str | None = None  # the baseline each entry is tested against (--versus)

    @property
    def yours(self) -> frozenset[str]:
        """On a board merged with archives: the labels of the folder's own optimisers (those
        without an archive's mark), which the reports mark; empty elsewhere."""
        if not self.manifest.get("references"):
            return frozenset()
        return frozenset(e.label for b in self.boards for e in b.entries if not e.source)


def compact_range(values: tuple[int, ...] | list[int]) -> str:
    """``(0, 1, 2, 5)`` -> ``"0-2,5"``."""
    out: list[str] = []
    vals = sorted(set(values))
    i = 0
    while i < len(vals):
        j = i
        while j + 1 < len(vals) and vals[j + 1] == vals[j] + 1:
            j += 1
        out.append(str(vals[i]) if i == j else f"{vals[i]}-{vals[j]}")
        i = j + 1
    return ",".join(out) or "-"


def aggregate(optimizer: str, options: dict, runs: list[RunRow], lad: TargetLadder,
              source: str = "") -> Entry:
    """The leaderboard numbers of the finished ``runs`` of one optimiser (from ``source``)
    on one board."""
    spent = [int(r.summary.episodes or 0) for r in runs]
    per_target = [[r.summary.hits.get(t) for r in runs] for t in lad.targets]
    headline = per_target[lad.headline_index]
    cpu = [r.summary.cpu_optimizer / r.summary.episodes for r in runs
           if r.summary.cpu_optimizer is not None and r.summary.episodes]
    seconds = [r.seconds_until(lad.headline) for r in runs]
    solved = sum(h is not None for h in headline)
    return Entry(
        rank=0, optimizer=optimizer, options=options, runs=len(runs),
        hits=tuple(sum(h is not None for h in hs) for hs in per_target),
        art=tuple(art(hs, spent) for hs in per_target),
        art_interval=art_interval(headline, spent),
        stragglers=stragglers(headline),
        best_error=quartiles([r.best_error for r in runs]),
        best_return=quartiles([r.summary.best_return for r in runs]),
        outcomes=tuple(Outcome(h, r.best_error) for h, r in zip(headline, runs, strict=True)),
        cpu_per_episode=float(np.median(cpu)) if cpu else math.nan,
        seconds_to_headline=sum(seconds) / solved if solved else math.inf,
        source=source,
    )


def rank_entries(entries: list[Entry], lad: TargetLadder) -> list[Entry]:
    """Entries ranked as the module doc says, with their ``rank`` set (1 = best)."""
    reached = [k for k in range(len(lad.targets)) if any(e.hits[k] for e in entries)]
    tie_breaks = sorted(reached, reverse=True)  # hardest target anyone reached first

    def key(e: Entry) -> tuple:
        return (e.art[lad.headline_index], *(e.art[k] for k in tie_breaks),
                e.best_error[0], -e.best_return[0], e.label)

    return [replace(e, rank=i + 1) for i, e in enumerate(sorted(entries, key=key))]


def mark_significance(entries: list[Entry], comparisons: int) -> list[Entry]:
    """Ranked ``entries`` with ``p_next``: the corrected rank-sum p against the next one."""
    return [replace(e, p_next=rank_sum_p(e.outcomes, entries[i + 1].outcomes, comparisons))
            if i + 1 < len(entries) else e for i, e in enumerate(entries)]


def same_optimizer(entry: Entry, name: str) -> bool:
    """Whether a board's ``entry`` is the optimiser ``name`` (with its options, whatever
    its source: ``cmaes [ref v1]`` is ``cmaes``)."""
    return entry.name == name


def with_versus(boards: list[Board], versus: str) -> list[Board]:
    """``boards`` with every entry's ``p_versus``: the rank-sum p against ``versus`` on the
    same board, Holm-corrected over every such comparison of every board (None for
    ``versus`` itself and on boards it did not run)."""
    pairs = []
    for b, board in enumerate(boards):
        base = next((e for e in board.entries if same_optimizer(e, versus)), None)
        for i, e in enumerate(board.entries):
            if base is not None and e is not base:
                pairs.append((b, i, rank_sum_p(e.outcomes, base.outcomes)))
    adjusted = holm([p for _, _, p in pairs])
    out = [replace(board, entries=list(board.entries)) for board in boards]
    for (b, i, _), p in zip(pairs, adjusted, strict=True):
        out[b].entries[i] = replace(out[b].entries[i], p_versus=p)
    return out


def compute_leaderboard(store: Store,
                        instance: int | Collection[int] | None = None,
                        tasks: Collection[str] | None = None,
                        versus: str | None = None) -> Leaderboard:
    """The leaderboard of every board in ``store``; with ``instance`` (one or several), of
    the runs on those instances only; with ``tasks``, of those tasks' boards only (the
    corrections and the pooled ranking then cover the boards shown); with ``versus``, every
    entry's rank-sum p against that optimiser on its board, Holm-corrected over all those
    comparisons (:func:`with_versus`)."""
    groups: dict[tuple, dict[tuple, list[RunRow]]] = {}
    left_out = 0
    wanted = None if instance is None else (
        {int(instance)} if isinstance(instance, int) else {int(k) for k in instance})
    for row in store.runs():
        if wanted is not None and row.key.instance not in wanted:
            continue
        if tasks is not None and row.key.task not in tasks:
            continue
        if not row.finished or row.summary.best_return is None:
            left_out += 1
            continue
        board = groups.setdefault(row.key.board, {})
        board.setdefault((row.source, row.key.optimizer, row.key.options), []).append(row)
    boards = []
    for (task, objective_options, budget), entries in sorted(groups.items()):
        lad = ladder(task)
        ranked = rank_entries([aggregate(opt, json.loads(o), runs, lad, source)
                               for (source, opt, o), runs in entries.items()], lad)
        ranked = mark_significance(ranked, len(groups))
        runs = [r for rs in entries.values() for r in rs]
        boards.append(Board(task, json.loads(objective_options), budget, lad, ranked,
                            tuple(sorted({r.key.instance for r in runs})),
                            tuple(sorted({r.key.seed for r in runs}))))
    if versus is not None:
        boards = with_versus(boards, versus)
    note = f"{left_out} runs failed or unfinished, left out" if left_out else ""
    pooled, pooled_left_out = pooled_ranking([
        BoardResult(b.name, b.budget, e.label, e.art[b.ladder.headline_index],
                    e.hits[b.ladder.headline_index], e.runs)
        for b in boards for e in b.entries])
    return Leaderboard(boards, store.manifest(), note, pooled, pooled_left_out, versus)


def check_selection(store: Store, where: str, tasks: Collection[str] | None = None,
                    versus: str | None = None) -> None:
    """Refuse ``--tasks`` naming a task ``store`` has no runs of, and a ``--versus``
    optimiser that ran on none of the boards shown, naming what it holds."""
    rows = store.runs()
    held = sorted({r.key.task for r in rows})
    for task in tasks or ():
        if task not in held:
            raise unknown_name(f"task in --tasks (no runs of it in {where})", task, held)
    if versus is not None:
        names = sorted({r.key.optimizer for r in rows
                        if tasks is None or r.key.task in tasks})
        if versus not in names:
            raise unknown_name(f"optimiser in --versus (no runs of it on these boards of "
                               f"{where})", versus, names)
