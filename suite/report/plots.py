"""Plots of a results folder (matplotlib, Agg backend), written to ``DIR/plots/``.

* ``<task>[_budget<B>].png``, one per leaderboard board: the learning curve, i.e. the
  smallest target error reached so far against episodes (both log axes), median and
  interquartile band over the runs (its (instance, seed) pairs), one line per optimiser.
  For reaching tasks the error is the largest waypoint error in metres (collision-free);
  for test functions the noise-free ``f - f*``; the headline target is a dashed line.
* ``ecdf.png``: COCO's runtime distribution: for each optimiser, the fraction of
  ``(run, target)`` pairs whose target was reached within x episodes (log x), over every
  target of the ladder; one panel per task and one pooled over all tasks. Because it
  counts easy targets too, it separates optimisers even where nobody reaches the last one.
* ``scaling.png``, when a task family (``viapoint``, ``viapoint-10x5``, ``viapoint-20x5``,
  ...: the arm family of :mod:`suite.tasks`) has boards at two or more dimensions: COCO's
  scaling figure, aRT / d against d on log-log axes, one line per optimiser for the
  headline target (solid) and the ladder's first target (dashed, where the slow starts
  show), one panel per family; beside it the optimiser's own CPU time per episode
  against d (median over its runs), so that the cost in time stands beside the cost in
  episodes. Sizes where an optimiser never reached a target have no point.

On a board merged with an archive (``reach leaderboard DIR --reference v1 --page OUT``)
the folder's own optimisers (``yours``: the labels without an archive's mark) are drawn
with thick lines and named first in every legend. Every optimiser keeps one colour and
line style in all figures (:func:`line_styles`: 20 colours, then dashed and dotted), and
legends stand outside the axes, so that 25 optimisers stay readable. A board whose runs
keep no iterations (an archive's rows) gets no learning curve rather than an empty one.

Every figure is written to a temporary name and renamed when complete
(:func:`renders.output.writing`).
"""

from __future__ import annotations

from collections.abc import Collection
from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=True)
import matplotlib.pyplot as plt  # noqa: E402 - the backend must be chosen first
import numpy as np  # noqa: E402

from renders.output import writing  # noqa: E402
from suite.objectives import ladder  # noqa: E402
from suite.objectives.targets import is_reaching_task  # noqa: E402
from suite.objectives.testfunctions import parse_name  # noqa: E402
from suite.report.files import safe_name  # noqa: E402
from suite.report.leaderboard import compute_leaderboard  # noqa: E402
from suite.runner.records import RunRow  # noqa: E402
from suite.runner.store import Store  # noqa: E402
from suite.tasks.ids import task_id  # noqa: E402

GRID_POINTS = 200
PALETTE = "tab20"  # 20 distinguishable colours; then the line styles change
LINE_STYLES = ("-", "--", ":", "-.")
THICK, THIN = 2.6, 1.1  # line widths of your optimisers and of the others


def line_styles(labels: list[str], yours: Collection[str] = ()) -> dict[str, dict]:
    """One matplotlib style per optimiser label (colour, line style, width, z-order), in
    legend order: ``yours`` first, thick; the same label gets the same style in every
    figure of one report."""
    mine = sorted(lab for lab in labels if lab in yours)
    others = sorted(lab for lab in labels if lab not in yours)
    strong = ("black", *plt.get_cmap("tab10").colors)  # yours: black first, then dark colours
    light = plt.get_cmap(PALETTE).colors
    styles = {lab: {"color": strong[i % len(strong)], "ls": "-", "lw": THICK, "zorder": 3}
              for i, lab in enumerate(mine)}
    styles |= {lab: {"color": light[i % len(light)],
                     "ls": LINE_STYLES[(i // len(light)) % len(LINE_STYLES)], "lw": THIN,
                     "zorder": 2} for i, lab in enumerate(others)}
    return styles


def _legend_outside(ax, fontsize: float = 7) -> None:
    """The axes' legend to their right, in the order the lines were drawn (the styles'
    order: yours first)."""
    ax.legend(fontsize=fontsize, loc="upper left", bbox_to_anchor=(1.01, 1.0),
              borderaxespad=0.0)


def step_on_grid(episodes: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A step function's value at each grid point (NaN before its first step)."""
    idx = np.searchsorted(episodes, grid, side="right") - 1
    return np.where(idx >= 0, values[np.clip(idx, 0, None)], np.nan)


def _boards(store: Store, tasks: Collection[str] | None = None
            ) -> dict[tuple, dict[str, list[RunRow]]]:
    """Finished runs by ``(task, objective options, budget)`` and optimiser label (of
    ``tasks`` only, if given)."""
    out: dict[tuple, dict[str, list[RunRow]]] = {}
    for row in store.runs(status="finished"):
        if tasks is not None and row.key.task not in tasks:
            continue
        out.setdefault(row.key.board, {}).setdefault(row.label, []).append(row)
    return out


def _board_name(key: tuple, keys: list[tuple]) -> str:
    task, objective_options, budget = key
    same_task = [k for k in keys if k[0] == task]
    name = task if objective_options == "{}" else f"{task}_{objective_options}"
    return safe_name(name if len(same_task) == 1 else f"{name}_budget{budget}")


def learning_curve(store: Store, key: tuple, groups: dict[str, list[RunRow]],
                   styles: dict[str, dict] | None = None):
    """The learning-curve figure of one board (returned open; the caller saves it), or
    None when none of its runs kept iterations (an archive's rows only)."""
    task, objective_options, budget = key
    lad = ladder(task)
    styles = styles or line_styles(list(groups))
    grid = np.unique(np.geomspace(1, budget, GRID_POINTS).round())
    fig, ax = plt.subplots(figsize=(8.5, 4.5))
    drawn = 0
    for label in styles:  # the legend's order: yours first
        rows = groups.get(label)
        if not rows:
            continue
        curves = []
        for r in rows:
            its = store.iterations(r.id)
            if not its:  # a reference archive's run: summaries and hits only
                continue
            ep = np.array([i.episodes for i in its], dtype=np.float64)
            err = np.array([i.error_so_far for i in its], dtype=np.float64)
            curves.append(step_on_grid(ep, np.where(np.isfinite(err), err, np.nan), grid))
        if not curves:
            continue
        curves = np.asarray(curves)
        with np.errstate(all="ignore"):
            ok = np.any(np.isfinite(curves), axis=0)
            if not ok.any():
                continue
            q1, med, q3 = np.nanpercentile(curves[:, ok], [25, 50, 75], axis=0)
        (line,) = ax.plot(grid[ok], med, label=f"{label} ({len(rows)} runs)", **styles[label])
        ax.fill_between(grid[ok], q1, q3, color=line.get_color(), alpha=0.2, lw=0)
        drawn += 1
    if not drawn:
        plt.close(fig)
        return None
    without = len(groups) - drawn  # an archive's optimisers: summaries only
    ax.axhline(lad.headline, color="0.3", ls="--", lw=0.8,
               label=f"headline target {lad.label(lad.headline)}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    unit = " (m)" if lad.unit == "m" else ""
    ax.set_ylabel(f"{lad.measure}{unit}, best so far\n(median and IQR over instances x seeds)")
    ax.set_xlabel("episodes")
    opts = "" if objective_options == "{}" else f" {objective_options}"
    kept = (f"; {without} optimisers without iterations (an archive's rows) are in the ECDF"
            if without else "")
    ax.set_title(f"{task}{opts}, budget {budget:,}{kept}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    _legend_outside(ax)
    fig.tight_layout()
    return fig


def runtime_fractions(hits: list[list[int | None]], xs: np.ndarray) -> np.ndarray:
    """Fraction of (run, target) pairs reached within each of ``xs`` episodes.

    Args:
        hits: per run, the first-hit episode of every target (None: never).
    """
    flat = [h for run in hits for h in run]
    reached = np.array([h for h in flat if h is not None], dtype=np.float64)
    total = max(len(flat), 1)
    return np.searchsorted(np.sort(reached), xs, side="right") / total


def _hits(rows: list[RunRow], task: str) -> list[list[int | None]]:
    targets = ladder(task).targets
    return [[r.summary.hits.get(t) for t in targets] for r in rows]


def ecdf_figure(boards: dict[tuple, dict[str, list[RunRow]]],
                styles: dict[str, dict] | None = None):
    """The runtime-distribution figure: one panel per board and one pooled over all, one
    legend for all panels (to their right)."""
    keys = sorted(boards)
    panels = [*keys, None]
    cols = min(len(panels), 3)
    nrows = -(-len(panels) // cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.6 * cols, 3.6 * nrows), squeeze=False)
    budget = max(k[2] for k in keys)
    xs = np.unique(np.geomspace(1, budget, GRID_POINTS * 2).round())
    styles = styles or line_styles(sorted({lab for g in boards.values() for lab in g}))
    labels = [lab for lab in styles if any(lab in g for g in boards.values())]
    handles = {}
    for ax, key in zip(axes.flat, panels, strict=False):
        for lab in labels:
            if key is None:
                hits = [h for k in keys for h in _hits(boards[k].get(lab, []), k[0])]
            else:
                hits = _hits(boards[key].get(lab, []), key[0])
            if hits:
                (handles[lab],) = ax.step(xs, runtime_fractions(hits, xs), where="post",
                                          label=lab, **styles[lab])
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title("all tasks, pooled" if key is None else
                     f"{key[0]} (budget {key[2]:,})", fontsize=9)
        ax.set_xlabel("episodes")
        ax.set_ylabel("fraction of (run, target) pairs")
        ax.grid(True, which="both", alpha=0.3)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    fig.suptitle("Runtime distribution over the target ladders (COCO ECDF)")
    fig.tight_layout()
    named = [lab for lab in labels if lab in handles]
    fig.legend([handles[lab] for lab in named], named, loc="upper left", fontsize=8,
               bbox_to_anchor=(1.0, 0.97), borderaxespad=0.0)
    return fig


def family_of(task: str) -> str:
    """The family of a task over its dimensions: ``viapoint-20x5`` -> ``viapoint`` (the arm
    family: :class:`suite.tasks.ids.TaskId`), ``rosenbrock-15-noisy`` -> ``rosenbrock-noisy``
    (a test function: :func:`suite.objectives.testfunctions.parse_name`)."""
    if is_reaching_task(task):
        return task_id(task).published
    try:
        parts = parse_name(task)
    except ValueError:  # no family: a board of its own
        return task
    return parts["fn"] + ("-noisy" if parts["noisy"] else "")


def scaling_points(store: Store, tasks: Collection[str] | None = None
                   ) -> dict[str, dict[str, list[tuple]]]:
    """Per family and optimiser label: ``(d, aRT headline, aRT first target, CPU s/episode,
    task)`` for every board of the family (of ``tasks`` only, if given); only families with
    two or more dimensions."""
    dims: dict[str, int] = {}
    for row in store.runs(status="finished"):
        if tasks is not None and row.key.task not in tasks:
            continue
        if row.summary.dim:
            dims.setdefault(row.key.task, int(row.summary.dim))
    sizes: dict[str, set[int]] = {}
    for task, d in dims.items():
        sizes.setdefault(family_of(task), set()).add(d)
    if all(len(v) < 2 for v in sizes.values()):
        return {}  # no family spans two dimensions: spare the leaderboard's bootstrap
    out: dict[str, dict[str, list[tuple]]] = {}
    for board in compute_leaderboard(store, tasks=tasks).boards:
        if board.task not in dims:
            continue
        h = board.ladder.headline_index
        for e in board.entries:
            out.setdefault(family_of(board.task), {}).setdefault(e.label, []).append(
                (dims[board.task], e.art[h], e.art[0], e.cpu_per_episode, board.task))
    return {f: v for f, v in out.items()
            if len({p[0] for pts in v.values() for p in pts}) >= 2}


def scaling_figure(points: dict[str, dict[str, list[tuple]]],
                   styles: dict[str, dict] | None = None):
    """COCO's scaling figure and the CPU time per episode beside it (module doc): aRT / d
    at the headline target, one line per optimiser in its style; one legend per family,
    to the right of its two panels."""
    families = sorted(points)
    fig, axes = plt.subplots(len(families), 2, figsize=(12, 4.2 * len(families)),
                             squeeze=False)
    styles = styles or line_styles(sorted({label for f in families for label in points[f]}))
    for row, family in zip(axes, families, strict=True):
        lad = ladder(next(iter(points[family].values()))[0][4])  # the family shares a ladder
        handles = {}
        for label, style in styles.items():
            pts = sorted(points[family].get(label, []))
            if not pts:
                continue
            d = np.array([p[0] for p in pts], dtype=float)
            y = np.array([p[1] for p in pts], dtype=float) / d
            ok = np.isfinite(y)
            if ok.any():
                (handles[label],) = row[0].plot(d[ok], y[ok], marker="o", ms=4, **style)
            cpu = np.array([p[3] for p in pts], dtype=float) * 1e3
            ok = np.isfinite(cpu) & (cpu > 0)
            if ok.any():
                (line,) = row[1].plot(d[ok], cpu[ok], marker="o", ms=4, **style)
                handles.setdefault(label, line)
        row[0].set(xscale="log", yscale="log", xlabel="dimension d",
                   ylabel="aRT / d (episodes per parameter)",
                   title=f"{family}: aRT / d to {lad.label(lad.headline)} (no point: never "
                   "reached)")
        row[1].set(xscale="log", yscale="log", xlabel="dimension d",
                   ylabel="optimiser CPU ms per episode", title=f"{family}: the optimiser's cost")
        for ax in row:
            ax.grid(True, which="both", alpha=0.3)
        row[1].legend(list(handles.values()), list(handles), fontsize=7, loc="upper left",
                      bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    return fig


def _save(fig, path: Path) -> Path:
    with writing(path) as tmp:  # "tight": the legends outside the axes are kept
        fig.savefig(tmp, dpi=110, format="png", bbox_inches="tight")
    plt.close(fig)
    return path


def write_plots(store: Store, plot_dir: str | Path,
                tasks: Collection[str] | None = None,
                yours: Collection[str] = ()) -> list[Path]:
    """Write one learning curve per board with iterations, the ECDF and, where a family
    spans several dimensions, the scaling figure (of ``tasks``' boards only, if given; the
    labels ``yours`` drawn thick and named first); return their paths. Plots of an earlier
    call that this one does not write are removed, so that the folder shows no stale
    board."""
    boards = _boards(store, tasks)
    plot_dir = Path(plot_dir)
    if not boards:
        return []
    plot_dir.mkdir(parents=True, exist_ok=True)
    styles = line_styles(sorted({lab for g in boards.values() for lab in g}), yours)
    paths: list[Path] = []
    keys = sorted(boards)
    for key in keys:
        fig = learning_curve(store, key, boards[key], styles)
        if fig is not None:
            paths.append(_save(fig, plot_dir / f"{_board_name(key, keys)}.png"))
    paths.append(_save(ecdf_figure(boards, styles), plot_dir / "ecdf.png"))
    points = scaling_points(store, tasks)
    if points:
        paths.append(_save(scaling_figure(points, styles), plot_dir / "scaling.png"))
    for old in plot_dir.glob("*.png"):
        if old not in paths:
            old.unlink()
    return paths
