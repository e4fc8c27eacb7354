"""Movement overlays (thesis Figure 5.3): a dozen postures of one movement in one image.

:func:`render_overlay` renders the postures at evenly spaced instants into one scene of
the model's top camera, coloured along a ramp from light (start) to dark (end), and keeps
the camera and the arm's pixel mask. :func:`draw_overlay` draws it on a matplotlib axes
with the tip's path, the movement's targets (via-points, goal) and the collision (tip
position and step) projected through the camera; :func:`overlay_figure` /
:func:`save_overlay` make the titled figure. What is drawn comes from the
:class:`~renders.movement.Movement` the caller hands over.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from renders.arm import OVERLAY_Z, ArmRenderer
from renders.camera import CameraProjection
from renders.movement import Movement
from renders.output import writing

DEFAULT_INSTANTS = 12  # intervals: 13 postures (start, every 1/12 of the movement, end)
RAMP = ("#c6dbef", "#08306b")  # light to dark blue: early to late
COLLISION_RGBA = (0.85, 0.1, 0.1, 1.0)
PATH_COLOUR = "#ff8c00"
VIA_COLOUR = "#1a9641"
GOAL_COLOUR = "#d7191c"


@dataclass(frozen=True)
class Overlay:
    """The rendered postures of one movement, in the camera's pixels.

    Attributes:
        image: ``(H, W, 3)`` uint8 render with every posture.
        arm_mask: ``(H, W)`` bool, pixels showing the arm in any posture.
        steps: the instants drawn (state indices 0..n of ``movement.qpos``).
        colours: ``(K, 4)`` RGBA of each instant's posture.
        camera: the camera's projection (world -> pixels of ``image``).
        dt: seconds per step.
        z: height of the plane the arm is drawn in (project the arm's points at it).
    """

    image: np.ndarray
    arm_mask: np.ndarray
    steps: tuple[int, ...]
    colours: np.ndarray
    camera: CameraProjection
    dt: float
    z: float = OVERLAY_Z

    def project(self, xy) -> np.ndarray:
        """Pixel coordinates ``(N, 2)`` (u, v) of plane points ``xy`` ``(N, 2)`` as drawn."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        return self.camera.project(np.column_stack([xy, np.full(len(xy), self.z)]))


def instants(n_steps: int, intervals: int = DEFAULT_INSTANTS) -> tuple[int, ...]:
    """Evenly spaced state indices ``0..n_steps`` (both ends included), no repeats."""
    if n_steps < 0 or intervals < 1:
        raise ValueError(f"n_steps, intervals: expected >= 0 and >= 1, got {n_steps}, {intervals}")
    return tuple(sorted({int(round(x)) for x in np.linspace(0, n_steps, intervals + 1)}))


def ramp_colours(k: int) -> np.ndarray:
    """``(k, 4)`` RGBA from the light to the dark end of :data:`RAMP`."""
    from matplotlib.colors import to_rgba

    light, dark = np.array(to_rgba(RAMP[0])), np.array(to_rgba(RAMP[1]))
    t = np.linspace(0.0, 1.0, k)[:, None] if k > 1 else np.ones((1, 1))
    return (1 - t) * light + t * dark


def render_overlay(
    model,
    movement: Movement,
    *,
    width: int = 600,
    height: int = 600,
    intervals: int = DEFAULT_INSTANTS,
    renderer: ArmRenderer | None = None,
) -> Overlay:
    """Render the postures of ``movement`` at 13 instants (by default) into one image.

    Args:
        model: the ``MjModel`` whose arm moved (e.g. a task's ``obj.model``); only read.
        movement: its ``qpos`` rows are the states 0..n.
        width, height: image size (ignored when ``renderer`` is given).
        intervals: the movement is cut into this many equal parts (``intervals + 1``
            postures).
        renderer: an open :class:`ArmRenderer` to reuse (it stays open).
    """
    steps = instants(len(movement.qpos) - 1, intervals)
    colours = ramp_colours(len(steps))
    if movement.collision_step is not None:
        colours[-1] = COLLISION_RGBA  # the last state is the one that collided
    own = renderer is None
    arm = ArmRenderer(model, width, height) if own else renderer
    try:
        image = arm.overlay([movement.qpos[s] for s in steps], colours)
        mask = arm.arm_mask()
        camera = arm.camera
    finally:
        if own:
            arm.close()
    return Overlay(image=image, arm_mask=mask, steps=steps, colours=colours, camera=camera,
                   dt=float(movement.dt))


def draw_overlay(ax, overlay: Overlay, movement: Movement, *, title: str | None = None,
                 legend: bool = True, colourbar: bool = True) -> None:
    """Draw ``overlay`` on matplotlib axes ``ax`` with the tip path, targets and collision.

    The axes' data coordinates are the image's continuous pixel coordinates.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LinearSegmentedColormap, Normalize

    cam = overlay.camera
    ax.imshow(overlay.image, extent=(0, cam.width, cam.height, 0), interpolation="antialiased")
    path = overlay.project(movement.tip)
    ax.plot(path[:, 0], path[:, 1], color=PATH_COLOUR, lw=1.6, label="tip path", zorder=3)
    tips = path[list(overlay.steps)]
    ax.scatter(tips[:, 0], tips[:, 1], s=10, c=overlay.colours, edgecolors="k",
               linewidths=0.4, zorder=4)
    for target in movement.targets:
        u, v = overlay.project([target.position])[0]
        goal = target.final
        ax.scatter([u], [v], s=150 if goal else 110, marker="*" if goal else "o",
                   facecolors=GOAL_COLOUR if goal else "none",
                   edgecolors="k" if goal else VIA_COLOUR, linewidths=0.8 if goal else 2.2,
                   zorder=7, label=target.label)
    if movement.collision_step is not None:
        u, v = path[-1]
        ax.scatter([u], [v], s=170, marker="X", c=[COLLISION_RGBA], edgecolors="k",
                   linewidths=0.8, zorder=6,
                   label=f"collision (step {movement.collision_step}, "
                         f"{movement.collision_step * overlay.dt:.2f} s)")
    ax.set_xlim(0, cam.width)
    ax.set_ylim(cam.height, 0)
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=10)
    if legend:
        ax.legend(loc="lower left", fontsize=7, framealpha=0.85, scatterpoints=1)
    if colourbar:
        cmap = LinearSegmentedColormap.from_list("ramp", list(RAMP))
        cax = ax.inset_axes([0.62, 0.06, 0.34, 0.025])
        duration = (len(movement.qpos) - 1) * overlay.dt
        bar = ax.figure.colorbar(ScalarMappable(Normalize(0, duration), cmap), cax=cax,
                                 orientation="horizontal")
        bar.set_label("time of posture (s)", fontsize=7)
        bar.ax.tick_params(labelsize=6)


def figure_to_array(fig) -> np.ndarray:
    """RGB ``(H, W, 3)`` uint8 pixels of a matplotlib figure (Agg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def overlay_figure(overlay: Overlay, movement: Movement, title: str | None = None) -> np.ndarray:
    """RGB image of the annotated overlay with ``title`` above it (default: the movement's)."""
    from matplotlib.figure import Figure

    dpi = 100
    cam = overlay.camera
    head = 0.35  # inches for the title
    fig = Figure(figsize=(cam.width / dpi, cam.height / dpi + head), dpi=dpi)
    ax = fig.add_axes((0.0, 0.0, 1.0, cam.height / (cam.height + head * dpi)))
    draw_overlay(ax, overlay, movement)
    fig.suptitle(title or movement.title, fontsize=10, y=1 - 0.12 * head)
    return figure_to_array(fig)


def save_overlay(path: str | Path, overlay: Overlay, movement: Movement,
                 title: str | None = None) -> Path:
    """Write the annotated overlay as a PNG (complete or not at all); returns its path."""
    import imageio.v3 as iio

    path = Path(path)
    image = overlay_figure(overlay, movement, title)
    with writing(path) as tmp:
        iio.imwrite(tmp, image, extension=".png")
    return path
