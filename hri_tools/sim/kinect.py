"""A synthetic Kinect v1 (sensor spec): depth, RGB and a ground-truth label image,
rendered by pybullet's software renderer (``ER_TINY_RENDERER``, no screen).

Optical frames follow REP 103 (z forward, x right, y down). The depth camera's
optical frame sits at ``SensorConfig.position`` looking at ``look_at`` (base
frame up = +z); the RGB camera is offset by T_cd, the pose of the depth frame in
the RGB frame, so ``T_bc = T_bd T_cd⁻¹`` and ``T_bd = T_bc T_cd`` (4.10)-(4.11).

Projection is exact for the pinhole model of ``geometry.camera``: pixel (u, v)
samples the ray through ``((u − c_x)/f_x, (v − c_y)/f_y, 1)``. The tiny renderer
samples pixel column k at screen x = k (not k + ½) and flips rows, which the
projection matrix below accounts for. Its depth buffer d ∈ [0, 1] becomes metric
z with ``z = f n / (f − (f − n) d)`` (n, f the near and far planes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools.config import CameraConfig, SensorConfig
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import homogeneous, invert
from hri_tools.sensing.noise import apply_noise, to_millimetres
from hri_tools.sim._bullet import Bullet
from hri_tools.sim.errors import SimError

Array = NDArray[np.float64]

LINK_SHIFT = 24  # pybullet segmentation: body + ((link + 1) << 24)


def seg_key(body: int, link: int = -1) -> int:
    """The value pybullet's segmentation mask holds for ``(body, link)``."""
    return body + ((link + 1) << LINK_SHIFT)


def look_at_pose(position: ArrayLike, target: ArrayLike,
                 up: ArrayLike = (0.0, 0.0, 1.0)) -> Array:
    """Pose (4×4, base frame) of an optical frame at ``position`` whose z axis points
    at ``target``, x to the right and y down with respect to ``up`` (REP 103)."""
    p = np.asarray(position, dtype=float)
    z = np.asarray(target, dtype=float) - p
    if np.linalg.norm(z) < 1e-9:
        raise SimError("camera placement: position and look_at coincide")
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=float))
    if np.linalg.norm(x) < 1e-9:
        raise SimError("camera placement: the camera looks straight along 'up'")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return homogeneous(np.column_stack([x, y, z]), p)


def camera_model(cfg: CameraConfig, resolution: tuple[int, int]) -> PinholeCamera:
    """The configured intrinsics scaled to ``resolution`` (width, height)."""
    base = PinholeCamera(cfg.width, cfg.height, cfg.fx, cfg.fy, cfg.cx, cfg.cy)
    w, h = resolution
    return base if (w, h) == (cfg.width, cfg.height) else base.scaled(w, h)


def projection_matrix(cam: PinholeCamera, near: float, far: float) -> list[float]:
    """OpenGL projection (column-major) putting pixel (u, v) of ``cam`` on the tiny
    renderer's sample (x_s, y_s) = (u, H − 1 − v) before its vertical flip."""
    W, H = cam.width, cam.height
    P = np.zeros((4, 4))
    P[0, 0] = 2.0 * cam.fx / W
    P[0, 2] = 1.0 - 2.0 * cam.cx / W
    P[1, 1] = 2.0 * cam.fy / H
    P[1, 2] = 2.0 * (cam.cy + 1.0) / H - 1.0
    P[2, 2] = -(far + near) / (far - near)
    P[2, 3] = -2.0 * far * near / (far - near)
    P[3, 2] = -1.0
    return P.T.reshape(-1).tolist()


def view_matrix(T_world_optical: ArrayLike) -> list[float]:
    """OpenGL view matrix (column-major) of an optical frame: the eye frame is the
    optical frame with y and z flipped."""
    V = np.diag([1.0, -1.0, -1.0, 1.0]) @ invert(T_world_optical)
    return V.T.reshape(-1).tolist()


def buffer_to_depth(buffer: ArrayLike, near: float, far: float) -> Array:
    """OpenGL depth buffer values d ∈ [0, 1] to metric z: ``f n / (f − (f − n) d)``."""
    d = np.asarray(buffer, dtype=np.float64)
    return far * near / (far - (far - near) * d)


@dataclass(frozen=True)
class KinectFrame:
    """One capture: depth (uint16 mm, 0 = no reading), labels (uint16, same grid),
    RGB (uint8 H×W×3, or None) and the noise-free depth (float32 m, 0 = nothing)."""

    depth_mm: NDArray[np.uint16]
    labels: NDArray[np.uint16]
    rgb: NDArray[np.uint8] | None
    depth_true: NDArray[np.float32]


class Kinect:
    """Depth and RGB cameras rendered from a :class:`Bullet` world.

    ``noise=False`` gives the exact depth (range-gated, rounded to mm). The label
    image maps pybullet segmentation values through a table set with
    :meth:`set_labels`; a visible body missing from the table is an error.
    """

    def __init__(self, bullet: Bullet, sensor: SensorConfig | None = None,
                 resolution: tuple[int, int] = (320, 240), *, seed: int | None = None,
                 noise: bool = True, rgb: bool = True, lateral_px: float = 0.0,
                 near: float = 0.1, far: float = 10.0, T_bd: ArrayLike | None = None) -> None:
        self.bullet = bullet
        self.sensor = sensor if sensor is not None else SensorConfig()
        self.resolution = (int(resolution[0]), int(resolution[1]))
        self.depth_camera = camera_model(self.sensor.depth, self.resolution)
        self.rgb_camera = camera_model(self.sensor.rgb, self.resolution)
        self.noise = noise
        self.rgb = rgb
        self.lateral_px = float(lateral_px)
        self.near, self.far = float(near), float(far)
        self._rng = np.random.default_rng(seed)
        self.T_cd = homogeneous(None, self.sensor.t_cd)
        if T_bd is None:
            T_bd = look_at_pose(self.sensor.position, self.sensor.look_at)
        self.T_bd = np.asarray(T_bd, dtype=float)
        self.T_bc = self.T_bd @ invert(self.T_cd)
        self._depth_proj = projection_matrix(self.depth_camera, self.near, self.far)
        self._rgb_proj = projection_matrix(self.rgb_camera, self.near, self.far)
        self._depth_view = view_matrix(self.T_bd)
        self._rgb_view = view_matrix(self.T_bc)
        self._keys = np.zeros(0, dtype=np.int64)
        self._vals = np.zeros(0, dtype=np.uint16)

    def set_labels(self, table: dict[int, int]) -> None:
        """Segmentation value (see :func:`seg_key`) → label; -1 (nothing) is always 0."""
        items = sorted({**table, -1: 0}.items())
        self._keys = np.array([k for k, _ in items], dtype=np.int64)
        self._vals = np.array([v for _, v in items], dtype=np.uint16)

    def _render(self, cam: PinholeCamera, view: list[float], proj: list[float],
                segmentation: bool) -> tuple[Array, Array, Array]:
        p = self.bullet.p
        flags = p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if segmentation \
            else p.ER_NO_SEGMENTATION_MASK
        _, _, rgba, depth, seg = self.bullet.call(
            "getCameraImage", cam.width, cam.height, viewMatrix=view, projectionMatrix=proj,
            renderer=p.ER_TINY_RENDERER, flags=flags, shadow=0)
        shape = (cam.height, cam.width)
        return (np.asarray(rgba, dtype=np.uint8).reshape(*shape, 4),
                np.asarray(depth, dtype=np.float32).reshape(shape),
                np.asarray(seg, dtype=np.int64).reshape(shape))

    def labels_from_segmentation(self, seg: NDArray[np.int64]) -> NDArray[np.uint16]:
        """Map a segmentation mask to ground-truth labels through the table."""
        idx = np.searchsorted(self._keys, seg)
        idx = np.clip(idx, 0, max(len(self._keys) - 1, 0))
        if len(self._keys) == 0 or np.any(self._keys[idx] != seg):
            bad = np.setdiff1d(np.unique(seg), self._keys)
            body = int(bad[0]) & ((1 << LINK_SHIFT) - 1)
            raise SimError(f"label image: pybullet body {body} (value {int(bad[0])}) is visible "
                           "but has no label")
        return self._vals[idx]

    def capture(self) -> KinectFrame:
        """Render the depth camera (depth + labels) and, if enabled, the RGB camera."""
        _, buf, seg = self._render(self.depth_camera, self._depth_view, self._depth_proj, True)
        z = buffer_to_depth(buf, self.near, self.far)
        z[seg < 0] = 0.0
        labels = self.labels_from_segmentation(seg)
        if self.noise:
            s = self.sensor
            measured = apply_noise(z, self._rng, s.noise_a, s.noise_b, s.disparity_step,
                                   s.min_range, s.max_range, self.lateral_px)
        else:
            measured = np.where((z >= self.sensor.min_range) & (z <= self.sensor.max_range),
                                z, 0.0)
        rgb = None
        if self.rgb:
            rgba, _, _ = self._render(self.rgb_camera, self._rgb_view, self._rgb_proj, False)
            rgb = np.ascontiguousarray(rgba[..., :3])
        return KinectFrame(to_millimetres(measured), labels, rgb, z.astype(np.float32))
