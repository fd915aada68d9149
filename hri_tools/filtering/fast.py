"""The fast path: robot removal and reach crop on an organised cloud, testing only
the pixels and segments that can matter (compiled kernels :func:`kernels.tiles` and,
for the removal alone, :func:`kernels.remove_rows`).

Gives exactly the label image of :func:`reference.label_reference` followed by
:func:`reach.crop_floor` (the windows, boxes and capsules are conservative and the
inside tests are the same arithmetic).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hri_tools.filtering import kernels as kern
from hri_tools.filtering import labels as lab
from hri_tools.filtering.cylinders import Cylinders
from hri_tools.filtering.ellipsoids import Ellipsoids
from hri_tools.filtering.reach import Workspace
from hri_tools.filtering.shapes import ShapeSet
from hri_tools.filtering.spheres import Spheres
from hri_tools.filtering.windows import EPS, pixel_windows, ray_bounds, window
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.geometry.transforms import invert
from hri_tools.sensing.cloud import NO_RAYS, Cloud
from hri_tools.sensing.noise import MAX_RANGE, MIN_RANGE
from hri_tools.sensing.parallel import kernel_threads

Array = NDArray[np.float64]
TILE = 16  # px, side of the square tiles of the kernel
#: points farther than R + this (m) from the workspace centre are dropped before the
#: removal: every shape lies inside the ball of radius R, and 1 µm is far beyond any
#: rounding, so none of them can be inside a shape (points just outside R still go
#: through the removal first, as in the reference)
BALL_SLACK = 1e-6
#: placeholders for the kernel inputs and outputs a call does not use
NO_DEPTH = np.zeros((0, 0), dtype=np.uint16)
NO_F64 = np.zeros(0)
NO_3 = np.zeros(3)
EYE3 = np.eye(3)
NO_PTS = np.zeros((0, 3))
NO_IDX = np.zeros(0, dtype=np.int64)
NO_COUNTS = np.zeros((0, 2), dtype=np.int64)
NO_LABELS = np.zeros((0, 0), dtype=np.uint16)
NO_STATUS = np.zeros((0, 0), dtype=np.uint8)
NO_CLOUD = np.zeros((0, 0, 3))


def shape_windows(shapes: ShapeSet, camera: PinholeCamera, T_bd: Array,
                  zmin: float = MIN_RANGE, zmax: float = MAX_RANGE) -> NDArray[np.int64]:
    """Pixel window [u0, u1, v0, v1) of every shape (S, 4)."""
    lo, hi = shapes.aabb(invert(T_bd))
    return pixel_windows(lo, hi, camera, zmin, zmax)


def initial_labels(cloud: Cloud, out: lab.Labels | None = None,
                   threads: int | None = None) -> lab.Labels:
    """Labels from the cloud status: valid pixels start as ``KEPT`` candidates."""
    if out is None or out.shape != cloud.shape:
        out = np.empty(cloud.shape, dtype=np.uint16)
    with kernel_threads(threads):
        kern.init_labels(cloud.status, out, lab.KEPT, lab.NO_READING, lab.OUT_OF_RANGE)
    return out


@dataclass(frozen=True)
class Packed:
    """A shape set as the kernel takes it: one row per shape, the nearest-shape
    indexing along a segment, and per segment its window, box and axis terms."""

    method: int
    scale: float
    offset: float
    per: int
    rows: Array  # (S, P)
    windows: NDArray[np.int64]  # (K, 4)
    boxes: Array  # (K, 2, 3)
    axis: Array  # (K, 10): p1, d = p2 − p1, e = d/‖d‖², capsule radius²
    reach: float  # how far from the given centre any shape reaches


def _rows(shapes: ShapeSet) -> tuple[int, float, float, int, Array]:
    if isinstance(shapes, Spheres):
        rows = np.column_stack((shapes.centres, shapes.r2))
        return kern.SPHERES, float(shapes.lam), 0.0, shapes.lam + 1, rows
    if isinstance(shapes, Cylinders):
        rows = np.column_stack((shapes.p1, shapes.p2, shapes.dd, shapes.r2dd))
        return kern.CYLINDERS, 1.0, 0.0, 1, rows
    if isinstance(shapes, Ellipsoids):
        rows = np.column_stack((shapes.centres, shapes.frames.reshape(-1, 9), shapes.ia2,
                                shapes.ib2))
        return kern.ELLIPSOIDS, float(shapes.lam), 0.5, shapes.lam, rows
    raise TypeError(type(shapes).__name__)  # pragma: no cover - the three methods


@njit(cache=True)
def _bounds(ends, extent, T_db, fx, fy, cx, cy, width, height, zmin, zmax, eps, rb, centre,
            win, box, axis):
    """Per segment, from the capsule (the segment's ends widened by its extent, which
    holds all its shapes): base-frame box, image window (z-clipped, as
    :func:`windows.pixel_windows`; ``rb``: the camera's :func:`windows.ray_bounds`)
    and axis terms. Returns how far from ``centre``
    any shape reaches (end distance + extent)."""
    cam_lo = np.empty(3)
    cam_hi = np.empty(3)
    reach = 0.0
    for k in range(ends.shape[0]):
        for e in range(2):
            dx = ends[k, e, 0] - centre[0]
            dy = ends[k, e, 1] - centre[1]
            dz = ends[k, e, 2] - centre[2]
            reach = max(reach, np.sqrt(dx * dx + dy * dy + dz * dz) + extent[k])
        r = extent[k] + eps
        for i in range(3):
            a = ends[k, 0, i]
            b = ends[k, 1, i]
            box[k, 0, i] = min(a, b) - r
            box[k, 1, i] = max(a, b) + r
            axis[k, i] = a
            axis[k, 3 + i] = b - a
        dd = axis[k, 3] * axis[k, 3] + axis[k, 4] * axis[k, 4] + axis[k, 5] * axis[k, 5]
        for i in range(3):
            axis[k, 6 + i] = axis[k, 3 + i] / dd if dd > 0.0 else 0.0
        axis[k, 9] = r * r
        for i in range(3):
            cam_lo[i] = np.inf
            cam_hi[i] = -np.inf
        for e in range(2):
            for i in range(3):
                x = T_db[i, 3] + T_db[i, 0] * ends[k, e, 0] + T_db[i, 1] * ends[k, e, 1] \
                    + T_db[i, 2] * ends[k, e, 2]
                cam_lo[i] = min(cam_lo[i], x - r)
                cam_hi[i] = max(cam_hi[i], x + r)
        window(cam_lo, cam_hi, fx, fy, cx, cy, width, height, zmin, zmax, eps, rb, win[k])
    return reach


def packed(shapes: ShapeSet, camera: PinholeCamera, T_bd: Array, zmin: float = MIN_RANGE,
           zmax: float = MAX_RANGE, centre: Array | None = None,
           T_db: Array | None = None) -> Packed:
    """``shapes`` packed for :func:`kernels.tiles` as seen by ``camera`` at ``T_bd``;
    a segment's window and box are those of its capsule (segment widened by the
    shapes' extent, :meth:`ShapeSet.extent`), which holds all its shapes.
    ``reach``: how far from ``centre`` (default the origin) the shapes reach;
    ``T_db``: ``T_bd`` inverted, when the caller has it."""
    method, scale, offset, per, rows = _rows(shapes)
    ends = np.ascontiguousarray(shapes.seg_ends, dtype=float)
    k = ends.shape[0]
    win = np.empty((k, 4), dtype=np.int64)
    box = np.empty((k, 2, 3))
    axis = np.empty((k, 10))
    c = np.zeros(3) if centre is None else np.asarray(centre, dtype=float)
    T_db = invert(T_bd) if T_db is None else T_db
    reach = _bounds(ends, np.ascontiguousarray(shapes.extent(), dtype=float), T_db,
                    float(camera.fx), float(camera.fy), float(camera.cx), float(camera.cy),
                    int(camera.width), int(camera.height), float(zmin), float(zmax), EPS,
                    ray_bounds(camera), c, win, box, axis)
    return Packed(method, scale, offset, per, np.ascontiguousarray(rows), win, box, axis,
                  float(reach))


@dataclass(frozen=True)
class TileJob:
    """What :func:`kernels.tiles` needs besides its source and sink: the robot's and
    the enlarged shapes packed (``c`` is ``r`` when there is no crop), the workspace
    ball, the far-outside cull and the floor height."""

    r: Packed
    c: Packed
    crop: bool
    wc: Array
    wr2: float
    ball_first: bool
    cull2: float
    floor: float
    codes: NDArray[np.uint16]


def tile_job(shapes: ShapeSet, enlarged: ShapeSet | None, workspace: Workspace | None,
             camera: PinholeCamera, T_bd: Array, zmin: float = MIN_RANGE,
             zmax: float = MAX_RANGE, min_height: float = 0.0,
             T_db: Array | None = None) -> TileJob:
    """Removal by ``shapes``, then the §4.3.3 crop by the workspace and ``enlarged``
    (None: no crop), then the floor crop below ``min_height`` (≤ 0: none);
    ``T_db``: ``T_bd`` inverted, when the caller has it.

    Points farther than R + :data:`BALL_SLACK` from the workspace centre are dropped
    first, when the shapes stay inside the ball (they do for the filter's own
    workspace): none of them can be inside a shape."""
    if enlarged is not None and type(shapes) is not type(enlarged):
        raise TypeError("shapes and enlarged shapes must be of one method")
    crop = enlarged is not None
    ws = workspace if crop else None
    wc = np.zeros(3) if ws is None else np.asarray(ws.centre, dtype=float)
    wr2 = np.inf if ws is None else ws.radius * ws.radius
    T_db = invert(T_bd) if T_db is None else T_db
    r = packed(shapes, camera, T_bd, zmin, zmax, wc, T_db)
    c = packed(enlarged, camera, T_bd, zmin, zmax, wc, T_db) if enlarged is not None else r
    radius = float(np.sqrt(wr2))
    ball_first = crop and r.reach <= radius + 1e-9
    cull2 = (radius + BALL_SLACK) ** 2 if ball_first else np.inf
    floor = float(min_height) if min_height > 0.0 else -np.inf
    return TileJob(r, c, crop, wc, wr2, ball_first, cull2, floor,
                   np.ascontiguousarray(shapes.codes, dtype=np.uint16))


def classify(cloud: Cloud, labels: lab.Labels, shapes: ShapeSet, enlarged: ShapeSet | None,
             workspace: Workspace | None, camera: PinholeCamera, T_bd: Array,
             zmin: float = MIN_RANGE, zmax: float = MAX_RANGE, min_height: float = 0.0,
             threads: int | None = None) -> None:
    """:func:`tile_job`'s stages in place on the ``KEPT`` pixels of an organised cloud."""
    j = tile_job(shapes, enlarged, workspace, camera, T_bd, zmin, zmax, min_height)
    use = cloud.roi is not None and j.crop and workspace is not None and \
        cloud.roi[1] == workspace.radius and np.array_equal(cloud.roi[0], j.wc)
    r, c = j.r, j.c
    with kernel_threads(threads):
        kern.tiles(False, NO_DEPTH, 1.0, NO_F64, 1.0, 0.0, NO_RAYS, EYE3, NO_3, 0.0, 0.0,
                   cloud.points, labels, cloud.status, use, lab.KEPT, lab.OUT_OF_REACH,
                   j.codes, r.method, r.scale, r.offset, r.per, r.windows, r.boxes, r.axis,
                   r.rows, j.crop, c.windows, c.boxes, c.axis, c.rows, j.wc, j.wr2,
                   j.ball_first, j.cull2, j.floor, TILE, False, NO_PTS, NO_IDX, NO_PTS,
                   NO_IDX, NO_COUNTS)


def remove_robot(cloud: Cloud, labels: lab.Labels, shapes: ShapeSet, camera: PinholeCamera,
                 T_bd: Array, zmin: float = MIN_RANGE, zmax: float = MAX_RANGE,
                 threads: int | None = None) -> None:
    """Relabel, in place, the ``KEPT`` pixels inside a shape with the segment's code
    (:func:`kernels.remove_rows`: each shape tests only the pixels of its window)."""
    method, _, _, _, rows = _rows(shapes)
    win = shape_windows(shapes, camera, T_bd, zmin, zmax)
    codes = np.ascontiguousarray(shapes.codes[shapes.segment], dtype=np.uint16)
    with kernel_threads(threads):
        kern.remove_rows(cloud.points, labels, win, method, np.ascontiguousarray(rows), codes,
                         lab.KEPT)


def robot_points(points: Array, shapes: ShapeSet, camera: PinholeCamera, T_bd: Array,
                 zmin: float = MIN_RANGE, zmax: float = MAX_RANGE) -> NDArray[np.bool_]:
    """Per point (N, 3, base frame), whether a shape contains it: the same inside tests
    as the label image, for a list of points."""
    p = packed(shapes, camera, T_bd, zmin, zmax)
    pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    out = np.empty(len(pts), dtype=np.bool_)
    kern.robot_points(pts, p.method, p.scale, p.offset, p.per, p.boxes, p.axis, p.rows, out)
    return out
