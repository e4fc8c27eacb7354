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
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=True)
import matplotlib.pyplot as plt  # noqa: E402 - the backend must be chosen first
import numpy as np  # noqa: E402

from suite.objectives import ladder  # noqa: E402
from suite.report.files import safe_name  # noqa: E402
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
            ep = np.array([i.episodes for i in its], dtype=np.float64)
            err = np.array([i.error_so_far for i in its], dtype=np.float64)
            curves.append(step_on_grid(ep, np.where(np.isfinite(err), err, np.nan), grid))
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


def write_plots(store: ResultsStore, plot_dir: str | Path) -> list[Path]:
    """Write one learning curve per board and the ECDF; return their paths."""
    boards = _boards(store)
    if not boards:
        return []
    plot_dir = Path(plot_dir)
    plot_dir.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    keys = sorted(boards)
    for key in keys:
        fig = learning_curve(store, key, boards[key])
        path = plot_dir / f"{_board_name(key, keys)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    fig = ecdf_figure(boards)
    path = plot_dir / "ecdf.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    paths.append(path)
    return paths
