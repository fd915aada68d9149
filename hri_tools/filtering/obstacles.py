"""Obstacle points straight from a depth frame, in one compiled pass.

What the controller needs of a frame is the list of obstacle points (the pixels a
:class:`~hri_tools.filtering.pipeline.RobotFilter` labels ``KEPT``) and how many
pixels were robot; not the organised cloud and label image that ``hri filter``
reports. :func:`obstacle_points` gets exactly those points (same values, same pixel
order) without building either: the kernel of the label image
(:func:`kernels.tiles`) back-projects each square tile of the depth image ((4.5),
(4.12): the arithmetic of :func:`sensing.cloud.depth_to_cloud`) and puts its valid
points through the same decisions, writing out the kept ones.

A kept point is an obstacle only with enough neighbours (:func:`isolated`): a single
leftover pixel is not. The criterion lives here, used by the replay's perception
(:func:`drop_isolated` on the points) and by ``hri filter`` (:func:`drop_isolated_labels`
on the label image).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hri_tools.filtering import fast
from hri_tools.filtering import kernels as kern
from hri_tools.filtering import labels as lab
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import invert
from hri_tools.sensing.cloud import check_inputs, depth_scale, ray_inputs
from hri_tools.sensing.parallel import kernel_threads

if TYPE_CHECKING:
    from hri_tools.filtering.pipeline import RobotFilter

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ObstaclePoints:
    """Kept points (N, 3, base frame) and their flat pixel indices, in pixel order;
    the number of robot pixels and, on request, their points and indices."""

    points: Array
    index: NDArray[np.int64]
    n_robot: int
    robot_points: Array | None = None
    robot_index: NDArray[np.int64] | None = None


@njit(cache=True)
def _gather(pts: Array, idx: NDArray[np.int64], counts: NDArray[np.int64], col: int,
            width: int, tile: int) -> tuple[Array, NDArray[np.int64]]:
    """The points the kernel wrote per band of ``tile`` rows (``counts[:, col]`` at
    ``b × tile × width``), in pixel order: within a band the kernel goes tile by
    tile, left to right, and row by row inside a tile, so a stable counting sort by
    row puts them in pixel order."""
    n = 0
    for b in range(counts.shape[0]):
        n += counts[b, col]
    out = np.empty((n, 3))
    out_idx = np.empty(n, dtype=np.int64)
    start = np.empty(tile + 1, dtype=np.int64)
    base = 0
    for b in range(counts.shape[0]):
        c = counts[b, col]
        s0 = b * tile * width
        v0 = b * tile
        start[:] = 0
        for i in range(c):
            start[idx[s0 + i] // width - v0 + 1] += 1
        for r in range(tile):
            start[r + 1] += start[r]
        for i in range(c):
            r = idx[s0 + i] // width - v0
            m = base + start[r]
            start[r] += 1
            out[m, 0] = pts[s0 + i, 0]
            out[m, 1] = pts[s0 + i, 1]
            out[m, 2] = pts[s0 + i, 2]
            out_idx[m] = idx[s0 + i]
        base += c
    return out, out_idx


def _buffers(filt: RobotFilter, h: int, w: int, with_robot: bool
             ) -> tuple[Array, NDArray[np.int64], Array, NDArray[np.int64], NDArray[np.int64]]:
    """The kernel's output buffers for an h × w image, kept on the filter between
    frames (the results are copied out of them)."""
    key = (h, w, with_robot)
    if filt.obstacle_buffers is None or filt.obstacle_buffers[0] != key:
        n_rob = h * w if with_robot else 0
        filt.obstacle_buffers = (key, (
            np.empty((h * w, 3)), np.empty(h * w, dtype=np.int64), np.empty((n_rob, 3)),
            np.empty(n_rob, dtype=np.int64),
            np.zeros(((h + fast.TILE - 1) // fast.TILE, 2), dtype=np.int64)))
    return filt.obstacle_buffers[1]


def _pose(filt: RobotFilter, T: Array, camera: PinholeCamera
          ) -> tuple[Array, Array, Array, Array, Array]:
    """T_bd⁻¹, T_bd's rotation and translation, x/z per image column ((u − c_x)/f_x)
    and the ray table of a distorted camera (:func:`sensing.cloud.ray_inputs`), kept
    on the filter while T_bd and the camera stay the same (a fixed camera: every
    frame of a log)."""
    key = (T.tobytes(), camera)
    if filt.pose_cache is None or filt.pose_cache[0] != key:
        filt.pose_cache = (key, (invert(T), np.ascontiguousarray(T[:3, :3]),
                                 np.ascontiguousarray(T[:3, 3]), *ray_inputs(camera)))
    return filt.pose_cache[1]


def obstacle_points(filt: RobotFilter, depth: ArrayLike, camera: PinholeCamera,
                    T_bd: ArrayLike, q: ArrayLike, with_robot: bool = False) -> ObstaclePoints:
    """The kept points of ``filt`` on one frame at ``q``, equal to
    ``filt(depth, camera, T_bd, q).kept_points()`` (module doc), on ``filt.threads``
    threads (bands of tile rows)."""
    d, T = check_inputs(depth, camera, T_bd)
    h, w = d.shape
    T_db, R, t, xcol, rays = _pose(filt, T, camera)
    shapes = filt.shapes(q)
    enlarged = shapes.enlarged(filt.reach_margin) if filt.reach_margin is not None else None
    j = fast.tile_job(shapes, enlarged, filt.workspace, camera, T, filt.min_range,
                      filt.max_range, filt.min_height, T_db)
    r, c = j.r, j.c
    kept_pts, kept_idx, rob_pts, rob_idx, counts = _buffers(filt, h, w, with_robot)
    with kernel_threads(filt.threads):
        kern.tiles(True, d, depth_scale(d), xcol, float(camera.fy), float(camera.cy), rays,
                   R, t, float(filt.min_range), float(filt.max_range), fast.NO_CLOUD,
                   fast.NO_LABELS, fast.NO_STATUS, False, 0, 0, j.codes, r.method, r.scale,
                   r.offset, r.per, r.windows, r.boxes, r.axis, r.rows, j.crop, c.windows,
                   c.boxes, c.axis, c.rows, j.wc, j.wr2, j.ball_first, j.cull2, j.floor,
                   fast.TILE, with_robot, kept_pts, kept_idx, rob_pts, rob_idx, counts)
    pts, idx = _gather(kept_pts, kept_idx, counts, 0, w, fast.TILE)
    n_robot = int(counts[:, 1].sum())
    if not with_robot:
        return ObstaclePoints(pts, idx, n_robot)
    return ObstaclePoints(pts, idx, n_robot, *_gather(rob_pts, rob_idx, counts, 1, w, fast.TILE))


# ---------------------------------------------------------------- isolated points
# A real obstacle is a surface: at the sensor's farthest range (4 m) a 320×240 Kinect
# samples it every z/f_x = 4/287.9 ≈ 14 mm, and two samples of it differ along the
# ray by the axial noise, σ = √2 σ_z(4 m) ≈ 37 mm (noise model). Within 8 cm ≈ 2.2 σ
# a point of even a one-pixel-wide edge keeps ≥ 3 of its ~6 nearest samples (1-3
# pixels either side). A point with fewer than 3 others there is a leftover pixel
# (a robot edge the shapes just missed, a flying pixel), not an obstacle.
NEIGHBOUR_RADIUS = 0.08  # m
MIN_NEIGHBOURS = 3


# The 27 cells around a point's own, its own first: a point of a surface finds its
# ``cap`` neighbours there almost always, and the search stops at ``cap``.
_OFFSETS = np.array([(0, 0, 0)] + [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1)
                                    for c in (-1, 0, 1) if (a, b, c) != (0, 0, 0)],
                    dtype=np.int64)


@njit(cache=True)
def neighbour_counts(points: Array, radius: float, cap: int) -> NDArray[np.int64]:
    """Per point (N, 3, any frame, m), how many *other* points lie within
    ``radius`` (m), counted up to ``cap`` (a grid of cells of side ``radius``,
    the point's own cell searched first, each point's search stopped at ``cap``;
    exact, the brute-force count clipped at ``cap``)."""
    n = points.shape[0]
    out = np.zeros(n, dtype=np.int64)
    if n == 0 or cap <= 0:
        return out
    cell = np.empty((n, 3), dtype=np.int64)
    for i in range(n):
        for a in range(3):
            cell[i, a] = np.int64(math.floor(points[i, a] / radius))
    lo = np.empty(3, dtype=np.int64)
    span = np.empty(3, dtype=np.int64)
    for a in range(3):
        lo[a] = cell[:, a].min()
        span[a] = cell[:, a].max() - lo[a] + 3  # a border cell on each side
    key = np.empty(n, dtype=np.int64)
    for i in range(n):
        key[i] = ((cell[i, 0] - lo[0] + 1) * span[1] + (cell[i, 1] - lo[1] + 1)) * span[2] \
            + (cell[i, 2] - lo[2] + 1)
    order = np.argsort(key, kind="mergesort")
    skey = key[order]
    sp = np.empty((n, 3))  # the points in cell order: a cell's points are contiguous
    for s in range(n):
        for a in range(3):
            sp[s, a] = points[order[s], a]
    r2 = radius * radius
    start = 0  # where the current point's own cell begins in the sorted order
    for s in range(n):
        if s > 0 and skey[s] != skey[s - 1]:
            start = s
        c = 0
        for m in range(_OFFSETS.shape[0]):
            if c >= cap:
                break
            k = skey[s] + (_OFFSETS[m, 0] * span[1] + _OFFSETS[m, 1]) * span[2] + _OFFSETS[m, 2]
            j = start if m == 0 else np.searchsorted(skey, k)
            while j < n and skey[j] == k and c < cap:
                if j != s:
                    ex = sp[j, 0] - sp[s, 0]
                    ey = sp[j, 1] - sp[s, 1]
                    ez = sp[j, 2] - sp[s, 2]
                    if ex * ex + ey * ey + ez * ez <= r2:
                        c += 1
                j += 1
        out[order[s]] = c
    return out


def isolated(points: ArrayLike, radius: float = NEIGHBOUR_RADIUS,
             min_neighbours: int = MIN_NEIGHBOURS) -> NDArray[np.bool_]:
    """Per obstacle point (N, 3, m), whether it has fewer than ``min_neighbours``
    other points within ``radius`` (m): not an obstacle (module constants).
    ``min_neighbours = 0`` keeps every point."""
    P = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    if not radius > 0:
        raise ValueError(f"neighbour radius {radius!r} m must be > 0")
    if min_neighbours <= 0 or len(P) == 0:
        return np.zeros(len(P), dtype=np.bool_)
    return neighbour_counts(P, float(radius), int(min_neighbours)) < min_neighbours


class Sparse(NamedTuple):
    """Obstacle points (N, 3) without the isolated ones, and how many were dropped."""

    points: Array
    rejected: int


def drop_isolated(points: ArrayLike, radius: float = NEIGHBOUR_RADIUS,
                  min_neighbours: int = MIN_NEIGHBOURS) -> Sparse:
    """The points that are obstacles (:func:`isolated` is false), in their order."""
    P = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    bad = isolated(P, radius, min_neighbours)
    n = int(bad.sum())
    return Sparse(P[~bad] if n else P, n)


def drop_isolated_labels(labels: NDArray[np.uint16], cloud_points: Array,
                         radius: float = NEIGHBOUR_RADIUS,
                         min_neighbours: int = MIN_NEIGHBOURS) -> int:
    """Relabel, in place, the isolated ``KEPT`` pixels of a label image (H, W) as
    ``OUT_OF_REACH`` (background: not an obstacle); ``cloud_points`` is the
    organised cloud (H, W, 3) the labels came from. Returns how many."""
    flat = labels.reshape(-1)
    idx = np.flatnonzero(flat == lab.KEPT)
    bad = isolated(np.asarray(cloud_points).reshape(-1, 3)[idx], radius, min_neighbours)
    flat[idx[bad]] = lab.OUT_OF_REACH
    return int(bad.sum())
