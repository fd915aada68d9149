"""What the controller sees of a depth frame: the obstacle cloud in the base frame.

Depth → cloud (4.12) → robot removal (§4.3, the chosen method) → out-of-reach
crop (§4.3.3, the floor below ``filter.min_height`` included) → isolated
pixels dropped (``filter.min_neighbours`` within ``filter.neighbour_radius``:
:func:`~hri_tools.filtering.obstacles.isolated`) → voxel downsampling (open3d's
voxel grid, compiled: the same points, without loading open3d).
The same function serves the offline replay and the closed-loop recording, so
that a replay of a closed-loop log with the same configuration sees exactly the
same points.

Which robot is removed (``remove_at``):

- ``"logged"``: the robot as the log recorded it (joint state interpolated to the
  frame stamp): the robot that is really in the image;
- ``"replayed"``: the replayed robot's own joint angles (the issue's wording);
- ``"both"`` (default): a pixel is an obstacle only if neither removes it: the
  replayed robot's filter runs on the frame (the reach crop is taken around the
  replayed robot, the one being controlled), then the logged robot is removed from
  the obstacle pixels it left. With the configuration of the recording both robots
  coincide.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hri_tools.config import Config
from hri_tools.errors import InputError
from hri_tools.filtering import RobotFilter
from hri_tools.filtering.obstacles import drop_isolated
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.robot import RobotModel

Array = NDArray[np.float64]
REMOVE_AT = ("logged", "replayed", "both")


class PerceptionError(InputError):
    """A perception option is invalid."""


@dataclass(frozen=True)
class FrameCloud:
    """One frame's obstacle cloud and what became of its pixels."""

    points: Array  # (N, 3) after voxel downsampling, sorted (deterministic)
    kept: int  # obstacle pixels before downsampling
    removed: int  # pixels removed as robot
    removed_points: Array | None = None  # the robot's points, downsampled, unsorted (on request)
    isolated: int = 0  # kept pixels dropped as isolated (not obstacles)


#: The voxel key (an int64 over the cloud's grid) holds at most this many voxels.
MAX_GRID_VOXELS = 2**63 - 1


def voxel_downsample(points: Array, voxel: float, *, ordered: bool = True) -> Array:
    """Voxel-grid downsampling (centroid per occupied voxel), bit for bit open3d's
    ``PointCloud.voxel_down_sample`` (tests/replay/test_replay_perception.py); the rows
    are sorted lexicographically so that the output does not depend on hash order
    (``ordered`` False: the same rows in an order that depends only on the input,
    for a cloud that is only written out: the robot's points in ``replay.mcap``).

    ``points`` (N, 3) in any frame (m), ``voxel`` the edge (m; ≤ 0: no downsampling).
    Raises :class:`PerceptionError` for a non-finite point or voxel (open3d would give
    a different, meaningless cloud) and for a grid too fine to key in int64 (the
    cloud's span over ``voxel``, multiplied over the axes, ≥ 2^63)."""
    pts = np.ascontiguousarray(points, dtype=float)
    if not np.isfinite(voxel):
        raise PerceptionError(f"voxel downsampling: the voxel size is {voxel} (not finite)")
    if voxel <= 0 or len(pts) == 0:
        return pts
    lo_pts, hi_pts, bad = _bounds(pts)  # one pass (numpy's axis-0 min of (N, 3) is slow)
    if bad:
        raise PerceptionError(f"voxel downsampling: {bad} of {len(pts)} points have a "
                              "non-finite coordinate (NaN or inf)")
    lo = lo_pts - voxel * 0.5
    with np.errstate(over="ignore"):  # an overflow to inf is refused just below
        top = np.floor((hi_pts - lo) / voxel)  # the last cell per axis, as the kernel
    voxels = 1
    for c in top:
        voxels = voxels * (int(c) + 1) if np.isfinite(c) else MAX_GRID_VOXELS + 1
    if voxels > MAX_GRID_VOXELS:
        span = pts.max(axis=0) - pts.min(axis=0)
        raise PerceptionError(f"voxel downsampling: a {voxel:g} m voxel over a cloud of "
                              f"{span[0]:.3g} x {span[1]:.3g} x {span[2]:.3g} m makes a grid "
                              f"of {voxels:.3g} voxels, more than an int64 key holds "
                              f"(2^63): use a larger voxel")
    if voxels <= max(DENSE_GRID_VOXELS, DENSE_VOXELS_PER_POINT * len(pts)):
        out = _dense_centroids(pts, float(voxel), lo, top.astype(np.int64))
    else:
        out = _voxel_centroids(pts, float(voxel))
    return _sorted_rows(out) if ordered else out


#: A grid of at most this many voxels (or this many per point) is indexed directly
#: (:func:`_dense_centroids`, one slot per voxel) instead of sorting the keys.
DENSE_GRID_VOXELS = 2**18
DENSE_VOXELS_PER_POINT = 32


@njit(cache=True)
def _bounds(points: Array) -> tuple[Array, Array, int]:
    """(per-axis minimum, per-axis maximum, rows with a non-finite coordinate) of
    ``points`` (N, 3; the extremes over the finite coordinates)."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    bad = 0
    for i in range(points.shape[0]):
        ok = True
        for c in range(3):
            x = points[i, c]
            if not np.isfinite(x):
                ok = False
            else:
                lo[c] = min(lo[c], x)
                hi[c] = max(hi[c], x)
        if not ok:
            bad += 1
    return lo, hi, bad


@njit(cache=True)
def _dense_centroids(points: Array, voxel: float, lo: Array, top: NDArray[np.int64]
                     ) -> Array:
    """:func:`_voxel_centroids` on a small grid: the same voxels (``lo``: the cloud's
    minimum less half a voxel, m; ``top``: the last cell per axis) and the same sums
    in index order, a voxel found by its slot in a table over the whole grid instead
    of by sorting (the voxels come out in first-point order, sorted afterwards)."""
    n = points.shape[0]
    s1 = top[1] + 1
    s2 = top[2] + 1
    slot = np.full((top[0] + 1) * s1 * s2, -1, np.int32)  # fewer than 2^31 points
    sums = np.zeros((n, 3))
    count = np.zeros(n, np.int64)
    m = 0
    for i in range(n):
        a = np.int64(np.floor((points[i, 0] - lo[0]) / voxel))
        b = np.int64(np.floor((points[i, 1] - lo[1]) / voxel))
        c = np.int64(np.floor((points[i, 2] - lo[2]) / voxel))
        k = (a * s1 + b) * s2 + c
        s = slot[k]
        if s < 0:
            s = m
            slot[k] = np.int32(m)
            m += 1
        sums[s, 0] += points[i, 0]
        sums[s, 1] += points[i, 1]
        sums[s, 2] += points[i, 2]
        count[s] += 1
    out = np.empty((m, 3))
    for s in range(m):
        f = float(count[s])
        out[s, 0] = sums[s, 0] / f
        out[s, 1] = sums[s, 1] / f
        out[s, 2] = sums[s, 2] / f
    return out


@njit(cache=True)
def _voxel_centroids(points: Array, voxel: float) -> Array:
    """open3d's voxel grid: the voxel of a point is ``floor((p - lo) / voxel)`` per
    axis with ``lo`` the cloud's minimum less half a voxel; a voxel's point is the sum
    of its points in index order divided by their count (as open3d accumulates)."""
    n = points.shape[0]
    lo = np.empty(3)
    span = np.empty(3, np.int64)
    for c in range(3):
        lo[c] = points[:, c].min() - voxel * 0.5
    cells = np.empty((n, 3), np.int64)
    for i in range(n):
        for c in range(3):
            cells[i, c] = np.int64(np.floor((points[i, c] - lo[c]) / voxel))
    for c in range(3):
        span[c] = cells[:, c].max() + 1
    key = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
    order = np.argsort(key, kind="mergesort")  # stable: index order within a voxel
    out = np.empty((n, 3))
    m = 0
    i = 0
    while i < n:
        j = i
        sx = sy = sz = 0.0
        while j < n and key[order[j]] == key[order[i]]:
            r = order[j]
            sx += points[r, 0]
            sy += points[r, 1]
            sz += points[r, 2]
            j += 1
        count = float(j - i)
        out[m, 0] = sx / count
        out[m, 1] = sy / count
        out[m, 2] = sz / count
        m += 1
        i = j
    return out[:m]


@njit(cache=True)
def _sorted_rows(a: Array) -> Array:
    """The rows of ``a`` (N, 3, finite) in lexicographic order (x, then y, then z),
    the rows of ``a[np.lexsort((z, y, x))]``: sorted by x, then each run of equal x
    by (y, z) (equal rows are interchangeable)."""
    n = a.shape[0]
    idx = np.argsort(a[:, 0])
    i = 0
    while i < n:
        j = i + 1
        while j < n and a[idx[j], 0] == a[idx[i], 0]:
            j += 1
        for k in range(i + 1, j):  # insertion sort of the run [i, j) by (y, z)
            r = idx[k]
            m = k
            while m > i and (a[r, 1] < a[idx[m - 1], 1] or (
                    a[r, 1] == a[idx[m - 1], 1] and a[r, 2] < a[idx[m - 1], 2])):
                idx[m] = idx[m - 1]
                m -= 1
            idx[m] = r
        i = j
    out = np.empty((n, 3))
    for r in range(n):
        out[r, 0] = a[idx[r], 0]
        out[r, 1] = a[idx[r], 1]
        out[r, 2] = a[idx[r], 2]
    return out


class Perception:
    """Robot removal and downsampling of depth frames for the controller."""

    def __init__(self, model: RobotModel, config: Config, method: str | None = None,
                 remove_at: str = "both", voxel: float | None = None) -> None:
        if remove_at not in REMOVE_AT:
            raise PerceptionError(f"--remove-at: {remove_at!r} is not one of "
                                  f"{', '.join(REMOVE_AT)}")
        self.filter = RobotFilter.from_config(model, config, method)
        self.method = self.filter.method
        self.remove_at = remove_at
        self.voxel = config.filter.voxel if voxel is None else float(voxel)
        self.neighbour_radius = config.filter.neighbour_radius
        self.min_neighbours = config.filter.min_neighbours

    def __call__(self, depth_mm: NDArray[np.uint16], camera: PinholeCamera, T_bd: Array,
                 q_logged: Array | None, q_replayed: Array,
                 with_removed: bool = False) -> FrameCloud:
        """The obstacle cloud of one frame (robot configurations: all joints, model
        order); ``with_removed`` also returns the removed robot points."""
        if self.remove_at == "logged":
            if q_logged is None:
                raise PerceptionError("remove_at='logged' needs the logged joint state")
            obs = self.filter.obstacles(depth_mm, camera, T_bd, q_logged, with_removed)
        else:
            obs = self.filter.obstacles(depth_mm, camera, T_bd, q_replayed, with_removed)
        keep, n_robot = obs.points, obs.n_robot
        robot = obs.robot_points
        same = q_logged is not None and np.array_equal(q_logged, q_replayed)
        if self.remove_at == "both" and q_logged is not None and not same and len(keep):
            # the logged robot removed from the obstacle points the replayed one left
            hit = self.filter.robot_points(keep, camera, T_bd, q_logged)
            if hit.any():
                n_robot += int(hit.sum())
                if robot is not None and obs.robot_index is not None:
                    index = np.concatenate((obs.robot_index, obs.index[hit]))
                    robot = np.concatenate((robot, keep[hit]))[np.argsort(index, kind="stable")]
                keep = keep[~hit]
        keep, n_isolated = drop_isolated(keep, self.neighbour_radius, self.min_neighbours)
        gone = (voxel_downsample(robot, self.voxel, ordered=False) if robot is not None
                else None)
        return FrameCloud(voxel_downsample(keep, self.voxel), len(keep), n_robot, gone,
                          n_isolated)
