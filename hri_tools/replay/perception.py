"""What the controller sees of a depth frame: the obstacle cloud in the base frame.

Depth → cloud (4.12) → robot removal (§4.3, the chosen method) → out-of-reach
crop (§4.3.3, the floor below ``filter.min_height`` included) → voxel
downsampling (open3d). The same function serves the
offline replay and the closed-loop recording, so that a replay of a closed-loop
log with the same configuration sees exactly the same points.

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
    removed_points: Array | None = None  # the robot's points, downsampled (on request)


def voxel_downsample(points: Array, voxel: float) -> Array:
    """Voxel-grid downsampling with open3d (centroid per occupied voxel); the rows
    are sorted lexicographically so that the output does not depend on hash order."""
    if voxel <= 0 or len(points) == 0:
        return np.ascontiguousarray(points, dtype=float)
    import open3d as o3d

    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, dtype=float)))
    return _sorted_rows(np.asarray(pc.voxel_down_sample(voxel).points))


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
        if self.voxel > 0:
            import numba

            numba.get_num_threads()  # start numba's threads before open3d loads its own
            import open3d  # noqa: F401  (loaded here, in the set-up, not at the first frame)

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
        gone = voxel_downsample(robot, self.voxel) if robot is not None else None
        return FrameCloud(voxel_downsample(keep, self.voxel), len(keep), n_robot, gone)
