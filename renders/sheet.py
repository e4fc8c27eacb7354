"""The side-by-side sheet of one scene: one movement per panel (the suite puts the best
episode of each optimiser on a task's sheet).

:func:`render_sheet` lays the overlays out in a grid (up to :data:`MAX_COLUMNS` per row),
each titled with its label and the movement's caption, and returns the image together with the
pixel box of every panel (:attr:`Sheet.boxes`), so callers and tests know the layout.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from renders.movement import Movement
from renders.output import writing
from renders.overlay import Overlay, draw_overlay, figure_to_array

MAX_COLUMNS = 4
PANEL_INCHES = 3.2
DPI = 100


@dataclass(frozen=True)
class SheetPanel:
    """One panel: a label (e.g. the optimiser), its rendered overlay and the movement."""

    label: str
    overlay: Overlay
    movement: Movement


@dataclass(frozen=True)
class Sheet:
    """The sheet's RGB pixels and each panel's box ``(left, top, right, bottom)`` in pixels."""

    image: np.ndarray
    boxes: tuple[tuple[int, int, int, int], ...]
    labels: tuple[str, ...]

    def save(self, path: str | Path) -> Path:
        """Write the sheet as a PNG (complete or not at all)."""
        import imageio.v3 as iio

        path = Path(path)
        with writing(path) as tmp:
            iio.imwrite(tmp, self.image, extension=".png")
        return path


def panel_title(label: str, movement: Movement) -> str:
    """``label`` and the movement's caption, on two lines."""
    return f"{label}\n{movement.caption}" if movement.caption else label


def render_sheet(panels: Sequence[SheetPanel], title: str | None = None) -> Sheet:
    """One image with a panel per entry of ``panels`` (one scene), in a grid.

    ``title`` defaults to the name of the first movement.
    """
    from matplotlib.figure import Figure

    if not panels:
        raise ValueError("panels: expected at least one panel, got none")
    cols = min(len(panels), MAX_COLUMNS)
    rows = math.ceil(len(panels) / cols)
    header = 0.85  # inches above the first row: the sheet title, then the panel titles
    height_in = rows * (PANEL_INCHES + 0.45) + header
    fig = Figure(figsize=(cols * PANEL_INCHES, height_in), dpi=DPI)
    grid = fig.add_gridspec(rows, cols, left=0.01, right=0.99, bottom=0.01,
                            top=1 - header / height_in, wspace=0.04, hspace=0.16)
    axes = []
    for k, panel in enumerate(panels):
        ax = fig.add_subplot(grid[k // cols, k % cols])
        draw_overlay(ax, panel.overlay, panel.movement,
                     title=panel_title(panel.label, panel.movement),
                     legend=k == 0, colourbar=k == 0)
        axes.append(ax)
    name = panels[0].movement.name
    fig.suptitle(title or name, fontsize=12,
                 y=1 - 0.12 / height_in, va="top")
    image = figure_to_array(fig)
    height = image.shape[0]
    boxes = []
    for ax in axes:
        x0, y0, x1, y1 = ax.get_window_extent().extents  # display pixels, origin bottom left
        boxes.append((int(round(x0)), int(round(height - y1)), int(round(x1)),
                      int(round(height - y0))))
    return Sheet(image=image, boxes=tuple(boxes), labels=tuple(p.label for p in panels))
