"""CI's check of the README's main job: its leaderboard must rank on the via-point task.

Usage: ``python scripts/check_main_job.py results/quick``. Exit code 0 when the folder's
viapoint board has an optimiser that reached the headline target (1 cm) in most of its
runs, every reaching board pools at least five instances, bobyqa has a row, the pooled
ranking ranks someone, and the leaderboard, plots and renders exist; otherwise 1, with the
reason.
"""

from __future__ import annotations

import sys
from pathlib import Path

from suite.report.leaderboard import compute_leaderboard
from suite.runner.store import open_results


def problems(out: Path) -> list[str]:
    """What is wrong with the main job's output folder ``out`` (empty: nothing)."""
    found = []
    with open_results(out) as store:
        board = compute_leaderboard(store)
    viapoint = [b for b in board.boards if b.task == "viapoint"]
    if not viapoint:
        return [f"{out}: no viapoint board"]
    b = viapoint[0]
    h = b.ladder.headline_index
    ranked = [e for e in b.entries if 2 * e.hits[h] > e.runs]
    if not ranked:
        found.append(f"{out}: nobody reached {b.ladder.label(b.ladder.headline)} on viapoint "
                     "in most runs: the leaderboard ranks nobody")
    for other in board.boards:
        if other.task in ("viapoint", "viapoint-noisy", "hole") and len(other.instances) < 5:
            found.append(f"{out}: the {other.task} board pools {len(other.instances)} "
                         "instances (expected at least 5)")
    if not any(e.optimizer == "bobyqa" for e in b.entries):
        found.append(f"{out}: no bobyqa row on viapoint")
    if not any(e.rank for e in board.pooled):
        found.append(f"{out}: the pooled ranking ranks nobody")
    for name in ("leaderboard.md", "plots/ecdf.png", "plots/viapoint.png",
                 "renders/viapoint_sheet.png"):
        if not (out / name).is_file():
            found.append(f"{out / name}: missing")
    return found


def main(argv: list[str]) -> int:
    out = Path(argv[1] if len(argv) > 1 else "results/quick")
    found = problems(out)
    for line in found:
        print(f"check_main_job: {line}", file=sys.stderr)
    if not found:
        print(f"check_main_job: {out}: the viapoint leaderboard ranks; outputs present")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
