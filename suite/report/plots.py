"""Plots of a results folder (matplotlib, Agg backend), written to ``DIR/plots/``.

* ``<task>.png``: median and interquartile band over seeds of the best-so-far return
  against episodes, one line per optimiser. Reaching tasks on a symlog y axis; test
  functions as the regret ``f_best - f_min = -best_so_far`` on a log axis (noise-free
  for noise-free functions; for ``-noisy`` ones the noisy returns, clipped at 1e-12).
* ``ecdf.png``: COCO-style empirical distribution of episodes to target: for each task
  and optimiser the fraction of runs that reached the target within x episodes (log x).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from suite.runner.store import ResultsStore, RunRow

GRID_POINTS = 200
REGRET_FLOOR = 1e-12


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _label(row: RunRow) -> str:
    opts = row.key.options_dict
    if not opts:
        return row.key.optimizer
    return f"{row.key.optimizer} ({', '.join(f'{k}={v}' for k, v in sorted(opts.items()))})"


def best_so_far_on_grid(episodes: np.ndarray, best: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Best-so-far at each grid point (step function; NaN before the first iteration)."""
    idx = np.searchsorted(episodes, grid, side="right") - 1
    return np.where(idx >= 0, best[np.clip(idx, 0, None)], np.nan)


def _finished(store: ResultsStore) -> dict[str, dict[str, list[RunRow]]]:
    by_task: dict[str, dict[str, list[RunRow]]] = {}
    for row in store.runs(status="finished"):
        by_task.setdefault(row.key.task, {}).setdefault(_label(row), []).append(row)
    return by_task


def write_plots(store: ResultsStore, plot_dir: str | Path) -> list[Path]:
    """Write one convergence plot per task and the ECDF; return their paths."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from suite.objectives.targets import describe_target, is_reaching_task

    by_task = _finished(store)
    if not by_task:
        return []
    plot_dir = Path(plot_dir)
    plot_dir.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    for task, groups in sorted(by_task.items()):
        reaching = is_reaching_task(task)
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for label, rows in sorted(groups.items()):
            budget = max(r.key.budget for r in rows)
            grid = np.unique(np.geomspace(1, budget, GRID_POINTS).round())
            curves = []
            for r in rows:
                its = store.iterations(r.id)
                ep = np.array([i.episodes for i in its], dtype=np.float64)
                best = np.array([i.best_so_far for i in its], dtype=np.float64)
                y = best_so_far_on_grid(ep, best, grid)
                curves.append(y if reaching else np.maximum(-y, REGRET_FLOOR))
            curves = np.asarray(curves)
            with np.errstate(all="ignore"):
                ok = np.any(np.isfinite(curves), axis=0)
                if not ok.any():
                    continue
                q1, med, q3 = np.nanpercentile(curves[:, ok], [25, 50, 75], axis=0)
            (line,) = ax.plot(grid[ok], med, label=f"{label} ({len(rows)})")
            ax.fill_between(grid[ok], q1, q3, color=line.get_color(), alpha=0.2, lw=0)
        ax.set_xscale("log")
        if reaching:
            ax.set_yscale("symlog", linthresh=1.0)
            ax.set_ylabel("best return so far (median, IQR)")
        else:
            ax.set_yscale("log")
            ax.set_ylabel("regret f(best) - f_min (median, IQR)")
        ax.set_xlabel("episodes")
        ax.set_title(f"{task} (target: {describe_target(task)})", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = plot_dir / f"{_safe(task)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    paths.append(_ecdf(plt, by_task, plot_dir / "ecdf.png"))
    return paths


def ecdf_points(solved_at: list[int | None], xs: np.ndarray) -> np.ndarray:
    """Fraction of runs whose episodes to target is <= each of ``xs`` (unsolved: never)."""
    hits = np.array([s for s in solved_at if s is not None], dtype=np.float64)
    n = max(len(solved_at), 1)
    return np.array([(hits <= x).sum() / n for x in xs])


def _ecdf(plt, by_task: dict[str, dict[str, list[RunRow]]], path: Path) -> Path:
    n = len(by_task)
    cols = min(n, 3)
    rows_n = -(-n // cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(4.5 * cols, 3.5 * rows_n), squeeze=False)
    for ax, (task, groups) in zip(list(axes.flat)[:n], sorted(by_task.items()), strict=True):
        budget = max(r.key.budget for rows in groups.values() for r in rows)
        hits = [r.solved_at for rows in groups.values() for r in rows if r.solved_at]
        xs = np.unique(np.concatenate([np.geomspace(1, budget, GRID_POINTS), hits]))
        for label, rows in sorted(groups.items()):
            ax.step(xs, ecdf_points([r.solved_at for r in rows], xs), where="post", label=label)
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(task, fontsize=9)
        ax.set_xlabel("episodes")
        ax.set_ylabel("fraction of runs solved")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle("ECDF of episodes to target")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
