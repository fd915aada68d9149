"""The ground truth's compiled pass over every robot primitive × obstacle primitive
(:mod:`hri_tools.sim.truth_distance` builds the primitives and documents the model)."""

from __future__ import annotations

import numpy as np
from numba import njit

from hri_tools.geometry import convex_distance as cd
from hri_tools.robot.kernels import mul_rigid


@njit(cache=True)
def _stored_quaternion(x: float, y: float, z: float, w: float, out: np.ndarray) -> None:
    """The (x, y, z, w) quaternion that pybullet (double precision) stores and returns
    for a base orientation set to (x, y, z, w): Bullet's ``btMatrix3x3::setRotation``
    then ``getRotation``, in its operation order, into ``out`` (4). Bit for bit
    (tested against ``getBasePositionAndOrientation``)."""
    s = 2.0 / (x * x + y * y + z * z + w * w)
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    m = np.empty((3, 3))
    m[0, 0], m[0, 1], m[0, 2] = 1.0 - (yy + zz), xy - wz, xz + wy
    m[1, 0], m[1, 1], m[1, 2] = xy + wz, 1.0 - (xx + zz), yz - wx
    m[2, 0], m[2, 1], m[2, 2] = xz - wy, yz + wx, 1.0 - (xx + yy)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        r = np.sqrt(trace + 1.0)
        out[3] = r * 0.5
        r = 0.5 / r
        out[0] = (m[2, 1] - m[1, 2]) * r
        out[1] = (m[0, 2] - m[2, 0]) * r
        out[2] = (m[1, 0] - m[0, 1]) * r
    else:
        i = (2 if m[1, 1] < m[2, 2] else 1) if m[0, 0] < m[1, 1] else \
            (2 if m[0, 0] < m[2, 2] else 0)
        j = (i + 1) % 3
        k = (i + 2) % 3
        r = np.sqrt(m[i, i] - m[j, j] - m[k, k] + 1.0)
        out[i] = r * 0.5
        r = 0.5 / r
        out[3] = (m[k, j] - m[j, k]) * r
        out[j] = (m[j, i] + m[i, j]) * r
        out[k] = (m[k, i] + m[i, k]) * r


def stored_poses(poses: np.ndarray) -> np.ndarray:
    """Body poses (B, 7: position, (x, y, z, w) quaternion) as pybullet returns them
    after ``resetBasePositionAndOrientation`` to ``poses``: the position unchanged,
    the quaternion through Bullet's rotation matrix (:func:`_stored_quaternion`)."""
    out = np.array(poses, dtype=float).reshape(-1, 7)
    _stored_poses(out)
    return out


@njit(cache=True)
def _stored_poses(poses: np.ndarray) -> None:
    """:func:`stored_poses` in place."""
    q = np.empty(4)
    for b in range(poses.shape[0]):
        _stored_quaternion(poses[b, 3], poses[b, 4], poses[b, 5], poses[b, 6], q)
        poses[b, 3:] = q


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
def _placed(link_poses: np.ndarray, body_poses: np.ndarray, as_set: bool,
            r_kind: np.ndarray, r_params: np.ndarray, r_radius: np.ndarray,
            r_local: np.ndarray, r_frame: np.ndarray, r_bound: np.ndarray,
            o_kind: np.ndarray, o_params: np.ndarray, o_radius: np.ndarray,
            o_local: np.ndarray, o_frame: np.ndarray, o_bound: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every primitive placed in the base frame, and a lower bound of every pair's
    distance: (Ra (nr, 3, 3), ta (nr, 3), To (no, 4, 4), gap (nr · no)). Arguments as
    :func:`link_obstacle_distances`'s."""
    nr = r_kind.shape[0]
    no = o_kind.shape[0]
    Ta = np.empty((4, 4))
    To = np.empty((no, 4, 4))
    Tb = np.empty((4, 4))
    pose = np.empty(7)
    for j in range(no):
        pose[:] = body_poses[o_frame[j]]
        if as_set:
            _stored_quaternion(pose[3], pose[4], pose[5], pose[6], pose[3:])
        _quat_pose(pose, Tb)
        mul_rigid(Tb, o_local[j], To[j])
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
    # |t_a − t_b| − bound_a − bound_b and the bounding boxes' gap: lower bounds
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
    return Ra, ta, To, gap


@njit(cache=True)
def _scratch() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The closest points (3 each), the GJK's scratch (:func:`convex_distance.workspace`)
    and an obstacle's rotation and translation (3×3, 3), reused over a query's pairs."""
    return np.empty(3), np.empty(3), cd.workspace(), np.empty((3, 3)), np.empty(3)


@njit(cache=True)
def link_obstacle_distances(link_poses: np.ndarray, body_poses: np.ndarray, as_set: bool,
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
    (B, 7): each obstacle body's position (m) and (x, y, z, w) quaternion, base frame,
    as pybullet returns them or, with ``as_set``, as they were set in pybullet
    (:func:`stored_poses` then applies); ``r_*``/``o_*``: the robot's and the obstacles'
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
    no = o_kind.shape[0]
    Ra, ta, To, gap = _placed(link_poses, body_poses, as_set, r_kind, r_params, r_radius,
                              r_local, r_frame, r_bound, o_kind, o_params, o_radius, o_local,
                              o_frame, o_bound)
    # pairs nearest first by their lower bound; once a pair's bound (or GJK's own lower
    # bound) passes the best distance of its link × obstacle so far, it cannot be that
    # pair's least
    pa, pb, work, Rb, tb = _scratch()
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


@njit(cache=True)
def least_link_obstacle_distances(link_poses: np.ndarray, body_poses: np.ndarray,
                                  as_set: bool, r_kind: np.ndarray, r_params: np.ndarray,
                                  r_radius: np.ndarray, r_local: np.ndarray,
                                  r_owner: np.ndarray, r_frame: np.ndarray,
                                  r_verts: np.ndarray, r_start: np.ndarray,
                                  r_count: np.ndarray, r_bound: np.ndarray,
                                  o_kind: np.ndarray, o_params: np.ndarray,
                                  o_radius: np.ndarray, o_local: np.ndarray,
                                  o_owner: np.ndarray, o_frame: np.ndarray,
                                  o_bound: np.ndarray, group: np.ndarray,
                                  max_distance: float, least: np.ndarray,
                                  overlap: np.ndarray) -> bool:
    """Per group of links, the least of :func:`link_obstacle_distances`'s ``d`` over its
    links (``group`` (rows,): each link's group, −1 for none) and every obstacle, into
    ``least`` (G, m; ``inf`` when none is within ``max_distance``), leaving out the
    link × obstacle pairs flagged in ``overlap`` (rows, K), whose cores overlap: the
    same values, bit for bit, as the least of ``d`` over those pairs, for fewer pairs
    looked at (a pair is skipped once its lower bound passes its group's best, not
    only its link × obstacle's). Returns whether any pair's cores overlap. Other
    arguments as :func:`link_obstacle_distances`'s."""
    rows, K = overlap.shape
    no = o_kind.shape[0]
    for g in range(least.shape[0]):
        least[g] = np.inf
    near = np.empty((rows, K))
    for i in range(rows):
        for k in range(K):
            near[i, k] = np.inf
            overlap[i, k] = False
    Ra, ta, To, gap = _placed(link_poses, body_poses, as_set, r_kind, r_params, r_radius,
                              r_local, r_frame, r_bound, o_kind, o_params, o_radius, o_local,
                              o_frame, o_bound)
    pa, pb, work, Rb, tb = _scratch()
    n = gap.shape[0]
    overlapping = False
    # first every pair whose bounding boxes touch: a core overlap must be found before
    # its link × obstacle's distance can be left out
    for ij in range(n):
        if gap[ij] > 0.0:
            continue
        i = ij // no
        j = ij % no
        row = r_owner[i]
        k = o_owner[j]
        if group[row] < 0:
            continue
        Rb[:, :] = To[j, :3, :3]
        tb[:] = To[j, :3, 3]
        dist, over = cd.primitive_distance(
            r_kind[i], r_params[i], r_radius[i], Ra[i], ta[i], o_kind[j], o_params[j],
            o_radius[j], Rb, tb, r_verts, r_start[i], r_count[i], 0, 0,
            min(near[row, k], max_distance), pa, pb, work)
        if over:
            overlap[row, k] = True
            overlapping = True
        elif dist < near[row, k] and dist <= max_distance:
            near[row, k] = dist
    for i in range(rows):
        g = group[i]
        for k in range(K):
            if g >= 0 and not overlap[i, k] and near[i, k] < least[g]:
                least[g] = near[i, k]
    # then, per group, the others nearest first, each against the group's best so far:
    # the nearest (by its bound) first, then only those whose bound is below the best
    # it gives, sorted (what a sort of every pair would run, without sorting them all)
    cand = np.empty(n, dtype=np.int64)
    for g in range(least.shape[0]):
        seed = -1
        for phase in range(2):
            count = 0
            stop = min(least[g], max_distance)
            for ij in range(n):
                if gap[ij] <= 0.0 or gap[ij] > stop:
                    continue
                row = r_owner[ij // no]
                if group[row] != g or overlap[row, o_owner[ij % no]] or ij == seed:
                    continue
                if phase == 0:  # the nearest by its bound
                    if count == 0 or gap[ij] < gap[cand[0]]:
                        cand[0] = ij
                    count = 1
                else:
                    cand[count] = ij
                    count += 1
            if count == 0:
                break
            order = np.argsort(gap[cand[:count]]) if phase == 1 else np.zeros(1, np.int64)
            seed = cand[0]
            for c in order:
                ij = cand[c]
                stop = min(least[g], max_distance)
                if gap[ij] > stop:
                    break
                i = ij // no
                j = ij % no
                Rb[:, :] = To[j, :3, :3]
                tb[:] = To[j, :3, 3]
                dist, _ = cd.primitive_distance(
                    r_kind[i], r_params[i], r_radius[i], Ra[i], ta[i], o_kind[j],
                    o_params[j], o_radius[j], Rb, tb, r_verts, r_start[i], r_count[i], 0, 0,
                    stop, pa, pb, work)
                if dist < least[g] and dist <= max_distance:
                    least[g] = dist
    return overlapping
