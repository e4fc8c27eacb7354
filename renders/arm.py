"""The arm renderer: postures of a model's arm seen from a fixed camera, off-screen.

The arm is what moves: by default the geoms of every body that is not welded to the
world (any number of links, any joint layout); a caller may name the bodies instead.

:class:`ArmRenderer` owns its ``MjData`` and its ``mujoco.Renderer`` (GL context): it
never touches the data of an objective, so rendering cannot change simulation results.
Postures are set by kinematics only (``mj_kinematics`` + ``mj_camlight``), no physics.

Overlays put several postures into one scene: the static geoms once, then the arm's
geoms of each posture (``mjv_addGeoms``), recoloured and lifted a little above the
previous posture (``POSTURE_LIFT``; the top camera then shows later postures on top,
without depth fighting), the first at height ``OVERLAY_Z`` so that no scenery (the hole
task's floor slab reaches z = 0.1) hides a link. One render draws them all, without
shadows (a dozen overlapping shadows only blur the figure).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from renders.camera import CameraProjection
from renders.gl import RenderError, import_mujoco, open_renderer

POSTURE_LIFT = 0.003  # metres between overlaid postures; 13 postures: 0.3 % of the distance
OVERLAY_Z = 0.15  # overlaid arms are drawn at this height: above the floor slabs (top 0.1)
TRAIL_WIDTH = 3.0  # pixels: the tip's trail in video frames (lines: cheaper than capsules)


class ArmRenderer:
    """Renders postures (joint positions) of ``model``'s arm from camera ``camera``.

    Args:
        model: an ``MjModel`` (read only), e.g. a task's scene with its arm.
        width, height: image size in pixels.
        camera: a fixed camera of the model; the project's ``top`` frames the workspace
            top-down.
        shadows: render shadows. Off by default: the scene's light shines straight down,
            so from the top camera shadows hide under the arm, and on Mesa's CPU renderer
            they cost about 60 % of the frame time (16 vs 42 frames/s at 480x480).
        arm_bodies: names of the bodies whose geoms form the arm (recoloured in overlays,
            reported by :meth:`arm_mask`); default: every body not welded to the world.
    """

    def __init__(self, model, width: int = 640, height: int = 480, camera: str = "top",
                 shadows: bool = False, arm_bodies: Sequence[str] | None = None) -> None:
        mujoco = import_mujoco()
        self._mj = mujoco
        self.model = model
        try:
            self.camera_id = model.camera(camera).id
        except KeyError:
            raise RenderError(f"camera: the model has no camera named {camera!r}") from None
        self.width, self.height = int(width), int(height)
        self.data = mujoco.MjData(model)
        self._renderer = open_renderer(model, self.width, self.height)
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = bool(shadows)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = self.camera_id
        self._option = mujoco.MjvOption()
        self._perturb = mujoco.MjvPerturb()
        self.arm_geoms = np.flatnonzero(np.isin(model.geom_bodyid, self._arm_body_ids(arm_bodies)))
        self.set_posture(np.asarray(model.qpos0))
        self.camera = CameraProjection.from_data(model, self.data, camera, self.width, self.height)

    def _arm_body_ids(self, names: Sequence[str] | None) -> np.ndarray:
        if names is None:
            return np.flatnonzero(np.asarray(self.model.body_weldid) != 0)
        ids = []
        for name in names:
            try:
                ids.append(self.model.body(name).id)
            except KeyError:
                raise RenderError(f"arm_bodies: the model has no body named {name!r}") from None
        return np.asarray(ids, dtype=np.int64)

    # -- state ---------------------------------------------------------------------------
    def set_posture(self, qpos) -> None:
        """Put the arm at joint angles ``qpos`` (kinematics only)."""
        self.data.qpos[:] = qpos
        self._mj.mj_kinematics(self.model, self.data)
        self._mj.mj_camlight(self.model, self.data)

    # -- rendering -----------------------------------------------------------------------
    def _update(self, catmask) -> None:
        self._mj.mjv_updateScene(
            self.model, self.data, self._option, None, self._camera, int(catmask),
            self._renderer.scene,
        )

    def frame(self, qpos=None, trail: np.ndarray | None = None) -> np.ndarray:
        """RGB image ``(H, W, 3)`` of the arm at ``qpos`` (default: the current posture).

        ``trail``: optional ``(N, 2)`` tip positions drawn as an orange path under the arm.
        """
        if qpos is not None:
            self.set_posture(qpos)
        self._update(self._mj.mjtCatBit.mjCAT_ALL)
        if trail is not None and len(trail) > 1:
            self._add_path(trail, rgba=(1.0, 0.55, 0.0, 1.0), width=TRAIL_WIDTH)
        return self._renderer.render()

    def background(self) -> np.ndarray:
        """RGB image of the scene without the arm (the static geoms and sites only)."""
        self._update(self._mj.mjtCatBit.mjCAT_STATIC)
        return self._renderer.render()

    def overlay(self, postures: Sequence[np.ndarray], colours: Sequence) -> np.ndarray:
        """RGB image of all ``postures`` in one scene, posture k in ``colours[k]`` (RGBA).

        Later postures are drawn above earlier ones; the arm's plane is lifted to
        :data:`OVERLAY_Z` (project points at that height). The scene stays loaded, so
        :meth:`segmentation` right after gives the pixels of every posture.
        """
        if len(postures) != len(colours) or not len(postures):
            raise ValueError(
                f"postures, colours: expected equal non-zero lengths, got {len(postures)} "
                f"and {len(colours)}"
            )
        scene = self._renderer.scene
        self.set_posture(postures[0])
        self._update(self._mj.mjtCatBit.mjCAT_STATIC)
        for k, (qpos, rgba) in enumerate(zip(postures, colours, strict=True)):
            self.set_posture(qpos)
            first = scene.ngeom
            self._mj.mjv_addGeoms(
                self.model, self.data, self._option, self._perturb,
                int(self._mj.mjtCatBit.mjCAT_DYNAMIC), scene,
            )
            for i in range(first, scene.ngeom):
                geom = scene.geoms[i]
                geom.rgba[:] = rgba
                geom.pos[2] += OVERLAY_Z + k * POSTURE_LIFT
        shadow = self._mj.mjtRndFlag.mjRND_SHADOW
        saved = scene.flags[shadow]
        scene.flags[shadow] = 0
        try:
            return self._renderer.render()
        finally:
            scene.flags[shadow] = saved

    def segmentation(self) -> np.ndarray:
        """``(H, W, 2)`` int32 (object id, object type) of the scene last rendered; -1 = none."""
        self._renderer.enable_segmentation_rendering()
        try:
            return self._renderer.render()
        finally:
            self._renderer.disable_segmentation_rendering()

    def arm_mask(self) -> np.ndarray:
        """``(H, W)`` bool: pixels showing a geom of the arm in the scene last rendered."""
        seg = self.segmentation()
        is_geom = seg[..., 1] == int(self._mj.mjtObj.mjOBJ_GEOM)
        return is_geom & np.isin(seg[..., 0], self.arm_geoms)

    def _add_path(self, points: np.ndarray, rgba, width: float) -> None:
        scene = self._renderer.scene
        pts = np.asarray(points, dtype=np.float64)
        n = min(len(pts) - 1, scene.maxgeom - scene.ngeom)
        size, mat = np.zeros(3), np.eye(3).ravel()
        colour = np.asarray(rgba, dtype=np.float32)
        for a, b in zip(pts[:n], pts[1 : n + 1], strict=True):
            geom = scene.geoms[scene.ngeom]
            self._mj.mjv_initGeom(geom, int(self._mj.mjtGeom.mjGEOM_LINE), size, np.zeros(3),
                                  mat, colour)
            self._mj.mjv_connector(geom, int(self._mj.mjtGeom.mjGEOM_LINE), width,
                                   np.array([a[0], a[1], -0.05]), np.array([b[0], b[1], -0.05]))
            scene.ngeom += 1

    # -- life cycle ----------------------------------------------------------------------
    def close(self) -> None:
        """Free the GL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> ArmRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
