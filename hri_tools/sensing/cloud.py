"""Organised depth image → point cloud in the robot base frame, eq. (4.12).

A pixel (u, v) with depth z_p gives, in the depth optical frame,
x_d = (u − c_x) z_p / (f s_x), y_d = (v − c_y) z_p / (f s_y), z_d = z_p, and in the
base frame p_b = R_bd p_d + p_bd (4.12). Depth 0 is no reading; readings outside the
working range [0.4, 4.0] m are gated out (dissertation §4.2). The cloud keeps the
image layout (H, W, 3), so each point is still addressed by its pixel.

A camera with lens distortion (:class:`~hri_tools.geometry.distortion.DistortedCamera`)
replaces (u − c_x)/(f s_x) and (v − c_y)/(f s_y) by its per-pixel ray table
(x/z, y/z of the undistorted ray, the ROS/OpenCV model): x_d = (x/z) z_p,
y_d = (y/z) z_p. A pixel whose ray has no inverse (NaN in the table) is no reading.
Depth is uint16 millimetres or float metres (:func:`depth_scale`); a float NaN is
no reading.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import transform_points
from hri_tools.sensing.errors import SensingError
from hri_tools.sensing.noise import MAX_RANGE, MIN_RANGE
from hri_tools.sensing.parallel import kernel_threads

Array = NDArray[np.float64]

VALID = 0
NO_READING = 1
OUT_OF_RANGE = 2
VALID_OUTSIDE_ROI = 3  # valid, but outside the region of interest (a ball) if one was given


@dataclass(frozen=True)
class Cloud:
    """An organised cloud: base-frame points (H, W, 3) (NaN where not valid) and a
    per-pixel status (H, W) uint8: ``VALID``, ``NO_READING``, ``OUT_OF_RANGE`` or
    ``VALID_OUTSIDE_ROI`` (a valid point outside the ball ``roi`` = (centre, radius),
    when one was given: ‖p − c‖² ≥ r²)."""

    points: Array
    status: NDArray[np.uint8]
    roi: tuple[Array, float] | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """Image size (H, W)."""
        return self.status.shape  # type: ignore[return-value]

    @property
    def valid(self) -> NDArray[np.bool_]:
        """Pixels with a reading inside the working range."""
        return (self.status == VALID) | (self.status == VALID_OUTSIDE_ROI)

    def valid_points(self) -> Array:
        """The valid points, (N, 3), in row-major pixel order."""
        return self.points[self.valid]


def depth_scale(depth: np.ndarray, where: str = "depth") -> float:
    """Metres per unit: 0.001 for 16UC1 millimetres, 1 for float metres."""
    if depth.dtype == np.uint16:
        return 0.001
    if depth.dtype in (np.float32, np.float64):
        return 1.0
    raise SensingError(f"{where}: depth must be uint16 millimetres or float metres, "
                       f"got dtype {depth.dtype}")


@njit(cache=True)
def _check_pose(T: Array) -> int:
    """0 for a finite 4×4 with an orthonormal rotation (|R Rᵀ − I| within
    np.allclose's tolerance: atol 1e-6, rtol 1e-5) and det R > 0; 1 if not finite;
    2 if not a rotation."""
    for i in range(4):
        for j in range(4):
            if not np.isfinite(T[i, j]):
                return 1
    for i in range(3):
        for j in range(3):
            d = T[i, 0] * T[j, 0] + T[i, 1] * T[j, 1] + T[i, 2] * T[j, 2]
            if i == j:
                d -= 1.0
            if not abs(d) <= 1e-6 + (1e-5 if i == j else 0.0):
                return 2
    det = (T[0, 0] * (T[1, 1] * T[2, 2] - T[1, 2] * T[2, 1])
           - T[0, 1] * (T[1, 0] * T[2, 2] - T[1, 2] * T[2, 0])
           + T[0, 2] * (T[1, 0] * T[2, 1] - T[1, 1] * T[2, 0]))
    return 2 if det < 0 else 0


def check_inputs(depth: ArrayLike, camera: PinholeCamera, T_bd: ArrayLike,
                 where: str = "depth") -> tuple[np.ndarray, Array]:
    """Validate a depth image against its camera and a 4×4 extrinsic transform."""
    d = np.asarray(depth)
    if d.ndim != 2:
        raise SensingError(f"{where}: expected an organised (H, W) image, got shape {d.shape}")
    if d.shape != (camera.height, camera.width):
        raise SensingError(f"{where}: image is {d.shape[1]}×{d.shape[0]} but the camera model "
                           f"is {camera.width}×{camera.height}")
    depth_scale(d, where)
    T = np.ascontiguousarray(T_bd, dtype=float)
    if T.shape != (4, 4):
        raise SensingError(f"{where}: extrinsics T_bd must be a finite 4×4 matrix")
    bad = _check_pose(T)
    if bad == 1:
        raise SensingError(f"{where}: extrinsics T_bd must be a finite 4×4 matrix")
    if bad == 2:
        raise SensingError(f"{where}: extrinsics T_bd rotation is not orthonormal")
    return np.ascontiguousarray(d), T


#: the ray table of a pinhole camera: none (the rays are separable)
NO_RAYS = np.zeros((0, 0, 2))


def ray_inputs(camera: PinholeCamera) -> tuple[Array, Array]:
    """What the kernels take for the rays of ``camera``: ``xcol[u] = (u − c_x)/(f s_x)``
    and the (H, W, 2) ray table of a distorted camera (:data:`NO_RAYS` for a pinhole)."""
    xcol = (np.arange(camera.width) - float(camera.cx)) / float(camera.fx)
    return xcol, (camera.rays if camera.distorted else NO_RAYS)


@njit(parallel=True, cache=True)
def _cloud_kernel(depth, scale, xcol, fy, cy, rays, R, t, zmin, zmax, roi_c, roi_r2, points,
                  status):
    """(4.5) and (4.12) per pixel; ``xcol[u] = (u − c_x)/(f s_x)``, or, when ``rays`` is
    not empty, the ray table ``rays[v, u]`` = (x/z, y/z) (NaN: no reading); valid
    points with ‖p − roi_c‖² ≥ roi_r2 get status 3 (roi_r2 = inf: no region of
    interest)."""
    h, w = depth.shape
    use_rays = rays.shape[0] > 0
    nan = np.nan
    r00, r01, r02 = R[0, 0], R[0, 1], R[0, 2]
    r10, r11, r12 = R[1, 0], R[1, 1], R[1, 2]
    r20, r21, r22 = R[2, 0], R[2, 1], R[2, 2]
    t0, t1, t2 = t[0], t[1], t[2]
    c0, c1, c2 = roi_c[0], roi_c[1], roi_c[2]
    for v in prange(h):
        yv = (v - cy) / fy
        for u in range(w):
            z = depth[v, u] * scale
            if use_rays:  # a distorted camera: the pixel's ray from the table
                xr = rays[v, u, 0]
                yr = rays[v, u, 1]
                if xr != xr:  # NaN: no ray, no reading
                    z = 0.0
            else:
                xr = xcol[u]
                yr = yv
            if z >= zmin and z <= zmax:
                xd = xr * z
                yd = yr * z
                x = r00 * xd + r01 * yd + r02 * z + t0
                y = r10 * xd + r11 * yd + r12 * z + t1
                zz = r20 * xd + r21 * yd + r22 * z + t2
                points[v, u, 0] = x
                points[v, u, 1] = y
                points[v, u, 2] = zz
                dx = x - c0
                dy = y - c1
                dz = zz - c2
                status[v, u] = 0 if dx * dx + dy * dy + dz * dz < roi_r2 else 3
            else:  # 0 and NaN: no reading; else out of the working range
                status[v, u] = 1 if not z > 0.0 else 2
                points[v, u, 0] = nan
                points[v, u, 1] = nan
                points[v, u, 2] = nan


def depth_to_cloud(depth: ArrayLike, camera: PinholeCamera, T_bd: ArrayLike,
                   min_range: float = MIN_RANGE, max_range: float = MAX_RANGE,
                   out: Cloud | None = None, threads: int | None = None,
                   roi: tuple[ArrayLike, float] | None = None) -> Cloud:
    """Organised base-frame cloud of a depth image, eqs. (4.5) and (4.12), with range
    gating; compiled, rows split over ``threads`` (default 1). ``out`` reuses a
    cloud's buffers. ``roi`` = (centre, radius): valid points outside that ball are
    flagged ``VALID_OUTSIDE_ROI`` (the test costs nothing while the point is at hand)."""
    d, T = check_inputs(depth, camera, T_bd)
    if not 0.0 < min_range < max_range:
        raise SensingError(f"range gate [{min_range}, {max_range}] m is not valid")
    h, w = d.shape
    if roi is None:
        roi_c, roi_r, roi_r2 = np.zeros(3), float("inf"), float("inf")
    else:
        roi_c, roi_r = np.asarray(roi[0], dtype=float).reshape(3), float(roi[1])
        if not (np.all(np.isfinite(roi_c)) and roi_r > 0):
            raise SensingError(f"region of interest needs a finite centre and a radius > 0, "
                               f"got {roi_c.tolist()}, {roi_r}")
        roi_r2 = roi_r * roi_r
    if out is None or out.shape != (h, w):
        points, status = np.empty((h, w, 3)), np.empty((h, w), dtype=np.uint8)
    else:
        points, status = out.points, out.status
    with kernel_threads(threads):
        xcol, rays = ray_inputs(camera)
        _cloud_kernel(d, depth_scale(d), xcol, float(camera.fy), float(camera.cy), rays,
                      np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]),
                      float(min_range), float(max_range), roi_c, roi_r2, points, status)
    return Cloud(points, status, None if roi is None else (roi_c.copy(), roi_r))


def depth_to_cloud_reference(depth: ArrayLike, camera: PinholeCamera, T_bd: ArrayLike,
                             min_range: float = MIN_RANGE,
                             max_range: float = MAX_RANGE) -> Cloud:
    """Plain numpy version of :func:`depth_to_cloud` (the camera's back_project, which
    undoes a distortion by its own iteration, then p_b = R_bd p_d + p_bd), for tests
    and benchmarks."""
    d, T = check_inputs(depth, camera, T_bd)
    z = d.astype(float) * depth_scale(d)
    v, u = np.mgrid[0:d.shape[0], 0:d.shape[1]]
    p_d = camera.back_project(u, v, z)
    status = np.full(d.shape, VALID, dtype=np.uint8)
    no = ~(z > 0) | np.isnan(p_d[..., 0])
    status[no] = NO_READING
    status[~no & ((z < min_range) | (z > max_range))] = OUT_OF_RANGE
    p_b = transform_points(T, p_d.reshape(-1, 3)).reshape(p_d.shape)
    p_b[status != VALID] = np.nan
    return Cloud(p_b, status)
