"""Off-screen rendering: RGB, metric depth and instance ids from one reused GL context.

A GL context (EGL, or OSMesa as the fallback; chosen by MUJOCO_GL before mujoco is
imported) is created once per process and resolution; per scene only MuJoCo's render
context (~15 ms, it uploads that scene's textures and meshes) is rebuilt. Two passes per
view: a lit pass with shadows for RGB, and a flat segmentation pass that yields both the
object ids and the depth buffer (depth is read from the segmentation pass, as MuJoCo's own
Renderer does, because it is exact there).
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from simgen.scene import TOWEL_INSTANCE, Scene


def gl_backend() -> str:
    return os.environ.get("MUJOCO_GL", "egl")


def gl_available() -> tuple[bool, str]:
    """Whether an off-screen GL context can be made here, with the reason when not."""
    try:
        ctx = mujoco.GLContext(16, 16)
        ctx.make_current()
        ctx.free()
        return True, ""
    except Exception as err:  # noqa: BLE001 - any failure means "no GL here"; the reason is reported
        return False, f"off-screen OpenGL ({gl_backend()}) unavailable: {err}"


class OffscreenRenderer:
    """Renders scenes of one resolution; call :meth:`render` with a scene, get numpy images."""

    def __init__(self, width: int, height: int, max_geom: int = 2000) -> None:
        self.width, self.height = int(width), int(height)
        self._max_geom = max_geom
        try:
            self._gl = mujoco.GLContext(self.width, self.height)
        except Exception as err:
            raise RuntimeError(f"cannot create an off-screen OpenGL context with MUJOCO_GL={gl_backend()}: {err}. "
                               "Install libegl1 libgl1-mesa-dri (EGL) or libosmesa6 (MUJOCO_GL=osmesa).") from err
        self._gl.make_current()
        self._model: mujoco.MjModel | None = None
        self._context: mujoco.MjrContext | None = None
        self._scene: mujoco.MjvScene | None = None
        self._option = mujoco.MjvOption()
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        self._ids = np.empty((self.height, self.width, 3), dtype=np.uint8)
        self._depth = np.empty((self.height, self.width), dtype=np.float32)

    def _bind(self, model: mujoco.MjModel) -> None:
        # the shadow map is allocated with the context: a new model, or a new map size for the
        # same model (simgen.sampler fits it to each view), makes a new context
        if model is self._model and self._context.shadowSize == model.vis.quality.shadowsize:
            return
        self._gl.make_current()
        if self._context is not None:
            self._context.free()
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scene = mujoco.MjvScene(model, maxgeom=self._max_geom)
        self._model = model

    def render(self, scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB uint8 (H, W, 3), depth float32 (H, W) metres along the optical axis (0 where
        nothing was hit) and instance ids uint8 (H, W) (0 table/background, 1 towel, 2.. clutter)."""
        model = scene.model
        self._bind(model)
        self._gl.make_current()
        # shadow settings are read from the model at every render, not fixed when the context is
        # made, so a view-fitted map/shadowclip (simgen.sampler) takes effect for each view
        self._context.shadowClip = model.vis.map.shadowclip * model.stat.extent
        self._context.shadowScale = model.vis.map.shadowscale
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        camera.fixedcamid = scene.camera_id
        mujoco.mjv_updateScene(model, scene.data, self._option, None, camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        flags = self._scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = True
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = False
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False
        mujoco.mjr_render(self._rect, self._scene, self._context)
        mujoco.mjr_readPixels(self._rgb, None, self._rect, self._context)
        rgb = np.flipud(self._rgb).copy()

        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        mujoco.mjr_render(self._rect, self._scene, self._context)
        mujoco.mjr_readPixels(self._ids, self._depth, self._rect, self._context)
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = False
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False
        depth = self._linear_depth(np.flipud(self._depth), model)
        instance = self._instances(np.flipud(self._ids), scene)
        return rgb, depth, instance

    def _linear_depth(self, buffer: np.ndarray, model: mujoco.MjModel) -> np.ndarray:
        """Undo the reversed-Z perspective mapping MuJoCo uses (same maths as mujoco.Renderer)."""
        extent = model.stat.extent
        znear = np.float32(model.vis.map.znear * extent)
        zfar = np.float32(model.vis.map.zfar * extent)
        c = -(zfar + znear) / (zfar - znear)
        d = -(np.float32(2) * zfar * znear) / (zfar - znear)
        c = np.float32(-0.5) * c - np.float32(0.5)
        d = np.float32(-0.5) * d
        z = buffer.astype(np.float64)
        with np.errstate(divide="ignore"):
            depth = d / (z + c)
        depth[z <= 0] = 0.0  # far plane / nothing hit
        return depth.astype(np.float32)

    def _instances(self, ids: np.ndarray, scene: Scene) -> np.ndarray:
        seg = ids[..., 0].astype(np.int64) | (ids[..., 1].astype(np.int64) << 8) | (ids[..., 2].astype(np.int64) << 16)
        ngeom = self._scene.ngeom
        lut = np.zeros(ngeom + 2, dtype=np.uint8)
        for i in range(ngeom):
            g = self._scene.geoms[i]
            if g.segid < 0:
                continue
            if g.objtype in (mujoco.mjtObj.mjOBJ_FLEX, mujoco.mjtObj.mjOBJ_SKIN):
                lut[g.segid + 1] = TOWEL_INSTANCE
            elif g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lut[g.segid + 1] = scene.geom_instance[g.objid]
        seg[(seg < 0) | (seg >= len(lut))] = 0
        return lut[seg]

    def close(self) -> None:
        if self._context is not None:
            self._gl.make_current()
            self._context.free()
            self._context = None
        if self._gl is not None:
            self._gl.free()
            self._gl = None
