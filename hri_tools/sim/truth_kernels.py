"""The ground truth's compiled pass over every robot primitive × obstacle primitive
(:mod:`hri_tools.sim.truth_distance` builds the primitives and documents the model)."""

from __future__ import annotations

import numpy as np
from numba import njit

from hri_tools.geometry import convex_distance as cd
from hri_tools.robot.kernels import mul_rigid


@njit(cache=True)
def _quat_pose(pose: np.ndarray, out: np.ndarray) -> None:
    """out (4×4) from pose (7: position, then pybullet's (x, y, z, w) quaternion)."""
    x, y, z, w = pose[3], pose[4], pose[5], pose[6]
    out[0, 0] = 1 - 2 * (y * y + z * z)
    out[0, 1] = 2 * (x * y - z * w)
    out[0, 2] = 2 * (x * z + y * w)
    out[1, 0] = 2 * (x * y + z * w)
    out[1, 1] = 1 - 2 * (x * x + z * z)
    out[1, 2] = 2 * (y * z - x * w)
    out[2, 0] = 2 * (x * z - y * w)
    out[2, 1] = 2 * (y * z + x * w)
    out[2, 2] = 1 - 2 * (x * x + y * y)
    out[0, 3] = pose[0]
    out[1, 3] = pose[1]
    out[2, 3] = pose[2]
    out[3, :3] = 0.0
    out[3, 3] = 1.0


@njit(cache=True)
def _extent(kind: int, params: np.ndarray, radius: float, bound: float, R: np.ndarray,
            out: np.ndarray) -> None:
    """Half extents (m, 3) of the axis-aligned box about a primitive's origin that holds
    it, once rotated by ``R`` (3×3); a hull gets its bounding ball's."""
    for c in range(3):
        if kind == cd.POINT:
            e = 0.0
        elif kind == cd.SEGMENT:
            e = params[0] * abs(R[c, 2])
        elif kind == cd.BOX:
            e = params[0] * abs(R[c, 0]) + params[1] * abs(R[c, 1]) + params[2] * abs(R[c, 2])
        elif kind == cd.CYLINDER:
            e = params[0] * np.sqrt(max(0.0, 1.0 - R[c, 2] * R[c, 2])) + \
                params[1] * abs(R[c, 2])
        else:
            e = bound - radius
        out[c] = e + radius


@njit(cache=True)
def link_obstacle_distances(link_poses: np.ndarray, body_poses: np.ndarray,
                            r_kind: np.ndarray, r_params: np.ndarray, r_radius: np.ndarray,
                            r_local: np.ndarray, r_owner: np.ndarray, r_frame: np.ndarray,
                            r_verts: np.ndarray, r_start: np.ndarray, r_count: np.ndarray,
                            r_bound: np.ndarray, o_kind: np.ndarray, o_params: np.ndarray,
                            o_radius: np.ndarray, o_local: np.ndarray, o_owner: np.ndarray,
                            o_frame: np.ndarray, o_bound: np.ndarray, max_distance: float,
                            d: np.ndarray, on_robot: np.ndarray, on_obstacle: np.ndarray,
                            overlap: np.ndarray) -> None:
    """The least signed distance (m) from each link to each obstacle over their
    primitives, into ``d`` (rows, K; ``inf`` beyond ``max_distance`` m), with the
    closest points into ``on_robot``/``on_obstacle`` (rows, K, 3, base frame; NaN
    when none) and ``overlap`` (rows, K) where two cores overlap (d then not a depth).

    ``link_poses`` (L, 4, 4): the model's link frames (base frame); ``body_poses``
    (B, 7): each obstacle body's position (m) and (x, y, z, w) quaternion, base frame;
    ``r_*``/``o_*``: the robot's and the obstacles'
    :class:`~hri_tools.sim.truth_distance.Primitives` fields (the obstacles have no
    hulls). A pair whose bounding boxes are apart by more than ``max_distance`` or
    than the best distance found so far is skipped."""
    rows, K = d.shape
    for i in range(rows):
        for k in range(K):
            d[i, k] = np.inf
            overlap[i, k] = False
            for c in range(3):
                on_robot[i, k, c] = np.nan
                on_obstacle[i, k, c] = np.nan
    nr = r_kind.shape[0]
    no = o_kind.shape[0]
    Ta = np.empty((4, 4))
    To = np.empty((no, 4, 4))
    Tb = np.empty((4, 4))
    for j in range(no):
        _quat_pose(body_poses[o_frame[j]], Tb)
        mul_rigid(Tb, o_local[j], To[j])
    # pairs nearest first by |t_a − t_b| − bound_a − bound_b, a lower bound of their
    # distance; once a pair's bound (or GJK's own lower bound) passes the best
    # distance of its link × obstacle so far, it cannot be that pair's least
    Ra = np.empty((nr, 3, 3))
    ta = np.empty((nr, 3))
    for i in range(nr):
        mul_rigid(link_poses[r_frame[i]], r_local[i], Ta)
        Ra[i] = Ta[:3, :3]
        ta[i] = Ta[:3, 3]
    ea = np.empty((nr, 3))
    for i in range(nr):
        _extent(r_kind[i], r_params[i], r_radius[i], r_bound[i], Ra[i], ea[i])
    eb = np.empty((no, 3))
    for j in range(no):
        _extent(o_kind[j], o_params[j], o_radius[j], o_bound[j], To[j, :3, :3], eb[j])
    gap = np.empty(nr * no)
    for i in range(nr):
        for j in range(no):
            ball = np.sqrt((ta[i, 0] - To[j, 0, 3]) ** 2 + (ta[i, 1] - To[j, 1, 3]) ** 2
                           + (ta[i, 2] - To[j, 2, 3]) ** 2) - r_bound[i] - o_bound[j]
            box = 0.0
            for c in range(3):
                e = abs(ta[i, c] - To[j, c, 3]) - ea[i, c] - eb[j, c]
                if e > 0.0:
                    box += e * e
            gap[i * no + j] = max(ball, np.sqrt(box))
    pa = np.empty(3)
    pb = np.empty(3)
    work = np.zeros((15, 4))  # convex_distance.workspace()
    Rb = np.empty((3, 3))
    tb = np.empty(3)
    for ij in np.argsort(gap):
        i = ij // no
        j = ij % no
        row = r_owner[i]
        k = o_owner[j]
        stop = min(d[row, k], max_distance)
        # (bounding boxes that touch are always looked at: a pair overlapping deeper
        # than the best so far must be flagged)
        if gap[ij] > stop and gap[ij] > 0.0:
            continue
        Rb[:, :] = To[j, :3, :3]
        tb[:] = To[j, :3, 3]
        dist, over = cd.primitive_distance(
            r_kind[i], r_params[i], r_radius[i], Ra[i], ta[i], o_kind[j], o_params[j],
            o_radius[j], Rb, tb, r_verts, r_start[i], r_count[i], 0, 0, stop, pa, pb, work)
        if over:
            overlap[row, k] = True
        if dist < d[row, k] and dist <= max_distance:
            d[row, k] = dist
            on_robot[row, k] = pa
            on_obstacle[row, k] = pb
