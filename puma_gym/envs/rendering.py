"""Off-screen frames of a puma_gym env: MuJoCo's own renderer, the reference drawn in, two qualities.

Gymnasium's ``MujocoRenderer`` makes its OpenGL context current once, when it is created; under
EGL, closing another env's renderer releases the current context and every later frame of this
one comes out blank. ``mujoco.Renderer`` makes its own context current for every frame, so each
env's frames stay its own whatever other envs do. The reference path is drawn as a line strip
(a sphere per point costs about 0.2 ms each in a software rasteriser) and the current target as
one sphere, so a frame is a pure function of the state and the episode's reference.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import mujoco
import numpy as np

RENDER_QUALITIES = ("fast", "pretty")
# Off-screen multisampling in "pretty"; "fast" renders one sample per pixel.
_PRETTY_SAMPLES = 4
_PATH_RGBA = np.array([0.2, 0.5, 1.0, 1.0], dtype=np.float32)
_TARGET_RGBA = np.array([0.1, 0.9, 0.2, 1.0], dtype=np.float32)
_PATH_WIDTH = 3  # px
_TARGET_RADIUS = 0.018  # m
# The markers sit this far in front of the arm's plane (toward the camera at y < 0), m.
_PATH_Y, _TARGET_Y = -0.05, -0.06


def _marker_points(path: np.ndarray, y: float) -> np.ndarray:
    """(x, z) points (n, 2) as world points (n, 3) at depth ``y``."""
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    return np.column_stack([path[:, 0], np.full(len(path), y), path[:, 1]])


def human_markers(path: np.ndarray, target: Sequence[float]) -> list[dict]:
    """The same markers for Gymnasium's window viewer (``add_marker`` keyword sets): dots and the target."""
    markers = [{"pos": p, "size": np.full(3, 0.006), "rgba": _PATH_RGBA} for p in _marker_points(path, _PATH_Y)]
    target_point = _marker_points(np.asarray(target[:2]), _TARGET_Y)[0]
    return [*markers, {"pos": target_point, "size": np.full(3, _TARGET_RADIUS), "rgba": _TARGET_RGBA}]


DEFAULT_CAMERA = "side"  # the bundled scene's view of the arm's plane


def camera_index(model: mujoco.MjModel, camera_name: str | None, camera_id: int | None) -> int:
    """The camera to render from: ``camera_id`` if given, else the camera named ``camera_name``.

    With neither, the model's ``DEFAULT_CAMERA`` if it has one, else MuJoCo's free camera (-1).
    Raises ValueError naming the valid ids or the model's cameras.
    """
    names = [model.camera(k).name for k in range(model.ncam)]
    if camera_id is not None:
        valid = isinstance(camera_id, (int, np.integer)) and not isinstance(camera_id, bool)
        if not valid or not -1 <= camera_id < model.ncam:
            raise ValueError(
                f"camera_id must be an integer in [-1, {model.ncam - 1}] (-1: the free camera; "
                f"{', '.join(f'{k}: {n!r}' for k, n in enumerate(names))}), got {camera_id!r}"
            )
        return int(camera_id)
    if camera_name is None:
        return names.index(DEFAULT_CAMERA) if DEFAULT_CAMERA in names else -1
    if camera_name not in names:
        raise ValueError(f"camera_name must be one of the model's cameras {names} (or None), got {camera_name!r}")
    return names.index(camera_name)


class FrameRenderer:
    """RGB or depth frames of ``data`` from one camera, with the reference path and target drawn.

    Args:
        model: the env's compiled model. ``quality="fast"`` sets its off-screen multisampling to
            0 before the context is created (the env owns this model).
        width, height: frame size in pixels.
        camera: a camera id (-1 for the free camera).
        quality: "fast" (no shadows, reflections or multisampling: a few ms per frame) or "pretty"
            (the scene's shadows and reflections, 4x multisampling).
    """

    def __init__(self, model: mujoco.MjModel, width: int, height: int, camera: int, quality: str) -> None:
        if quality not in RENDER_QUALITIES:
            raise ValueError(f"render_quality must be one of {RENDER_QUALITIES}, got {quality!r}")
        model.vis.quality.offsamples = _PRETTY_SAMPLES if quality == "pretty" else 0
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self._camera = camera
        self._pretty = quality == "pretty"
        self._identity = np.eye(3).ravel()

    def render(self, data: mujoco.MjData, path: np.ndarray, target: Sequence[float], depth: bool = False) -> np.ndarray:
        """The frame (height, width, 3) uint8, or depth (height, width) float32 in m.

        ``path`` (n, 2) is the reference's tool positions (x, z) in m, ``target`` the current one.
        """
        renderer = self._renderer
        renderer.update_scene(data, self._camera)
        scene = renderer.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self._pretty
        scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = self._pretty
        points = _marker_points(path, _PATH_Y)
        for start, end in itertools.pairwise(points):
            geom = self._new_geom(scene)
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3), self._identity, _PATH_RGBA)
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_LINE, _PATH_WIDTH, start, end)
        geom = self._new_geom(scene)
        position = _marker_points(np.asarray(target[:2]), _TARGET_Y)[0]
        mujoco.mjv_initGeom(
            geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.full(3, _TARGET_RADIUS), position, self._identity, _TARGET_RGBA
        )
        if depth:
            renderer.enable_depth_rendering()
        try:
            return renderer.render()
        finally:
            renderer.disable_depth_rendering()

    @staticmethod
    def _new_geom(scene: mujoco.MjvScene) -> mujoco.MjvGeom:
        if scene.ngeom >= scene.maxgeom:
            raise RuntimeError(f"the scene holds at most {scene.maxgeom} geoms")
        geom = scene.geoms[scene.ngeom]
        scene.ngeom += 1
        return geom

    def close(self) -> None:
        self._renderer.close()


DEFAULT_SIZE = 480  # px, a frame's width and height unless given
# The render modes of PumaEnv and PumaVectorEnv (the vector env draws its first arm, off-screen only).
PUMA_METADATA = {"render_modes": ["human", "rgb_array", "depth_array"]}


def check_rendering(render_mode: str | None, render_quality: str) -> None:
    """ValueError for a render mode or quality the envs do not have, naming the accepted ones."""
    modes = PUMA_METADATA["render_modes"]
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode must be None or one of {modes}, got {render_mode!r}")
    if render_quality not in RENDER_QUALITIES:
        raise ValueError(f"render_quality must be one of {RENDER_QUALITIES}, got {render_quality!r}")


RENDER_OPTIONS = ("width", "height", "camera_name", "camera_id", "render_quality")


def pop_render_options(kwargs: dict) -> dict:
    """Take ``PumaEnv``'s frame options (``RENDER_OPTIONS``) out of ``kwargs``, with its defaults."""
    defaults = {"width": DEFAULT_SIZE, "height": DEFAULT_SIZE, "camera_name": None, "camera_id": None}
    return {**defaults, "render_quality": "fast", **{k: kwargs.pop(k) for k in RENDER_OPTIONS if k in kwargs}}
