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

Every figure is written to a temporary name and renamed when complete
(:func:`renders.output.writing`).
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=True)
import matplotlib.pyplot as plt  # noqa: E402 - the backend must be chosen first
import numpy as np  # noqa: E402

from renders.output import writing  # noqa: E402
from suite.objectives import ladder  # noqa: E402
from suite.report.files import safe_name  # noqa: E402
from suite.report.leaderboard import compute_leaderboard  # noqa: E402
from suite.runner.records import RunRow  # noqa: E402
from suite.runner.store import ResultsStore  # noqa: E402

GRID_POINTS = 200


def step_on_grid(episodes: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A step function's value at each grid point (NaN before its first step)."""
    idx = np.searchsorted(episodes, grid, side="right") - 1
    return np.where(idx >= 0, values[np.clip(idx, 0, None)], np.nan)


def _boards(store: ResultsStore) -> dict[tuple, dict[str, list[RunRow]]]:
    """Finished runs by ``(task, objective options, budget)`` and optimiser label."""
    out: dict[tuple, dict[str, list[RunRow]]] = {}
    for row in store.runs(status="finished"):
        out.setdefault(row.key.board, {}).setdefault(row.key.optimizer_label, []).append(row)
    return out


def _board_name(key: tuple, keys: list[tuple]) -> str:
    task, objective_options, budget = key
    same_task = [k for k in keys if k[0] == task]
    name = task if objective_options == "{}" else f"{task}_{objective_options}"
    return safe_name(name if len(same_task) == 1 else f"{name}_budget{budget}")


def learning_curve(store: ResultsStore, key: tuple, groups: dict[str, list[RunRow]]):
    """The learning-curve figure of one board (returned open; the caller saves it)."""
    task, objective_options, budget = key
    lad = ladder(task)
    grid = np.unique(np.geomspace(1, budget, GRID_POINTS).round())
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, rows in sorted(groups.items()):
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
        (line,) = ax.plot(grid[ok], med, label=f"{label} ({len(rows)} runs)")
        ax.fill_between(grid[ok], q1, q3, color=line.get_color(), alpha=0.2, lw=0)
    ax.axhline(lad.headline, color="0.3", ls="--", lw=0.8,
               label=f"headline target {lad.label(lad.headline)}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    unit = " (m)" if lad.unit == "m" else ""
    ax.set_ylabel(f"{lad.measure}{unit}, best so far\n(median and IQR over instances x seeds)")
    ax.set_xlabel("episodes")
    opts = "" if objective_options == "{}" else f" {objective_options}"
    ax.set_title(f"{task}{opts}, budget {budget:,}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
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


def ecdf_figure(boards: dict[tuple, dict[str, list[RunRow]]]):
    """The runtime-distribution figure: one panel per board and one pooled over all."""
    keys = sorted(boards)
    panels = [*keys, None]
    cols = min(len(panels), 3)
    nrows = -(-len(panels) // cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.6 * cols, 3.6 * nrows), squeeze=False)
    budget = max(k[2] for k in keys)
    xs = np.unique(np.geomspace(1, budget, GRID_POINTS * 2).round())
    labels = sorted({lab for g in boards.values() for lab in g})
    colours = {lab: f"C{i % 10}" for i, lab in enumerate(labels)}
    for ax, key in zip(axes.flat, panels, strict=False):
        for lab in labels:
            if key is None:
                hits = [h for k in keys for h in _hits(boards[k].get(lab, []), k[0])]
            else:
                hits = _hits(boards[key].get(lab, []), key[0])
            if hits:
                ax.step(xs, runtime_fractions(hits, xs), where="post", label=lab,
                        color=colours[lab])
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title("all tasks, pooled" if key is None else
                     f"{key[0]} (budget {key[2]:,})", fontsize=9)
        ax.set_xlabel("episodes")
        ax.set_ylabel("fraction of (run, target) pairs")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    fig.suptitle("Runtime distribution over the target ladders (COCO ECDF)")
    fig.tight_layout()
    return fig


def family_of(task: str) -> str:
    """The family of a task over its dimensions: ``viapoint-20x5`` -> ``viapoint`` (the arm
    family), ``rosenbrock-15-noisy`` -> ``rosenbrock-noisy`` (a test function)."""
    arm = re.sub(r"-\d+x\d+$", "", task)
    return arm if arm != task else re.sub(r"-\d+(-noisy)?$", r"\1", task)


def scaling_points(store: ResultsStore) -> dict[str, dict[str, list[tuple]]]:
    """Per family and optimiser label: ``(d, aRT headline, aRT first target, CPU s/episode,
    task)`` for every board of the family; only families with two or more dimensions."""
    dims: dict[str, int] = {}
    for row in store.runs(status="finished"):
        if row.summary.dim:
            dims.setdefault(row.key.task, int(row.summary.dim))
    sizes: dict[str, set[int]] = {}
    for task, d in dims.items():
        sizes.setdefault(family_of(task), set()).add(d)
    if all(len(v) < 2 for v in sizes.values()):
        return {}  # no family spans two dimensions: spare the leaderboard's bootstrap
    out: dict[str, dict[str, list[tuple]]] = {}
    for board in compute_leaderboard(store).boards:
        if board.task not in dims:
            continue
        h = board.ladder.headline_index
        for e in board.entries:
            out.setdefault(family_of(board.task), {}).setdefault(e.label, []).append(
                (dims[board.task], e.art[h], e.art[0], e.cpu_per_episode, board.task))
    return {f: v for f, v in out.items()
            if len({p[0] for pts in v.values() for p in pts}) >= 2}


def scaling_figure(points: dict[str, dict[str, list[tuple]]]):
    """COCO's scaling figure and the CPU time per episode beside it (module doc)."""
    families = sorted(points)
    fig, axes = plt.subplots(len(families), 2, figsize=(11, 4.2 * len(families)),
                             squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    labels = sorted({label for f in families for label in points[f]})
    for row, family in zip(axes, families, strict=True):
        lad = ladder(next(iter(points[family].values()))[0][4])  # the family shares a ladder
        for i, label in enumerate(labels):
            pts = sorted(points[family].get(label, []))
            if not pts:
                continue
            colour = colours[i % len(colours)]
            d = np.array([p[0] for p in pts], dtype=float)
            for k, style, target in ((1, "-", lad.headline), (2, "--", lad.targets[0])):
                y = np.array([p[k] for p in pts], dtype=float) / d
                ok = np.isfinite(y)
                if ok.any():
                    row[0].plot(d[ok], y[ok], style, marker="o", color=colour,
                                label=f"{label} ({lad.label(target)})")
            cpu = np.array([p[3] for p in pts], dtype=float) * 1e3
            ok = np.isfinite(cpu) & (cpu > 0)
            if ok.any():
                row[1].plot(d[ok], cpu[ok], marker="o", color=colour, label=label)
        row[0].set(xscale="log", yscale="log", xlabel="dimension d",
                   ylabel="aRT / d (episodes per parameter)",
                   title=f"{family}: aRT / d (solid {lad.label(lad.headline)}, dashed "
                   f"{lad.label(lad.targets[0])})")
        row[1].set(xscale="log", yscale="log", xlabel="dimension d",
                   ylabel="optimiser CPU ms per episode", title=f"{family}: the optimiser's cost")
        for ax in row:
            ax.grid(True, which="both", alpha=0.3)
        row[0].legend(fontsize=7)
        row[1].legend(fontsize=7)
    fig.tight_layout()
    return fig


def _save(fig, path: Path) -> Path:
    with writing(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def write_plots(store: ResultsStore, plot_dir: str | Path) -> list[Path]:
    """Write one learning curve per board, the ECDF and, where a family spans several
    dimensions, the scaling figure; return their paths."""
    boards = _boards(store)
    if not boards:
        return []
    plot_dir = Path(plot_dir)
    plot_dir.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    keys = sorted(boards)
    for key in keys:
        fig = learning_curve(store, key, boards[key])
        paths.append(_save(fig, plot_dir / f"{_board_name(key, keys)}.png"))
    paths.append(_save(ecdf_figure(boards), plot_dir / "ecdf.png"))
    points = scaling_points(store)
    if points:
        paths.append(_save(scaling_figure(points), plot_dir / "scaling.png"))
    return paths
