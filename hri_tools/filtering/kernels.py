"""Compiled inner loop of the fast path (numba, ``cache=True``, parallel over bands of
tile rows).

One kernel, :func:`tiles`, does robot removal, the reach crop (§4.3.3) and the floor
crop for every method, by square tiles of the image, on an organised cloud (the
label image of ``hri filter``) or straight from a depth image (the obstacle points
of the replay, :mod:`obstacles`). For each tile: the tile's candidate points and
their box; the segments whose image window meets the tile and whose base-frame box
meets that point box are listed, for the robot's shapes and for the enlarged ones.
Each candidate is then

1. tested against the listed robot segments from the last to the first; the first
   that contains it labels it with its code (so the highest-index segment
   containing the point owns it, as in :func:`reference.owner_segment`). From a
   depth image no label is written, so any segment that contains it will do: the
   one that held the last robot point is tried first;
2. otherwise dropped (``outside``) when it is outside the workspace ball, outside
   every listed enlarged segment, or lower than the floor height.

The removal alone (:func:`remove_rows`: ``fast.remove_robot``, which ``hri filter
--compare`` times) goes by image rows instead: each row tests, shapes from the last to
the first, the candidate pixels inside each shape's own window.

Within a segment, after a capsule cull (every shape of the segment lies in the
capsule), only the shapes nearest the point's position along the segment are tested
(the nearest centre and its two neighbours: equal shapes spaced along one axis
contain a point only if the nearest one does).

Shapes come packed one row per shape (:func:`fast.packed`); the inside tests are
written with the same operations in the same order as the numpy predicates of
:mod:`spheres`, :mod:`cylinders` and :mod:`ellipsoids`, so the fast path reproduces
the reference bit for bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

SPHERES, CYLINDERS, ELLIPSOIDS = 0, 1, 2


@njit(inline="always")
def in_sphere(px, py, pz, P, i):
    """‖p − c‖² < r², Algorithm I; row ``i`` of ``P`` = (c, r²)."""
    dx = px - P[i, 0]
    dy = py - P[i, 1]
    dz = pz - P[i, 2]
    return dx * dx + dy * dy + dz * dz < P[i, 3]


@njit(inline="always")
def in_cylinder(px, py, pz, P, i):
    """0 < λ < 1 (4.16) and ‖(p − p1) × (p − p2)‖² < r² ‖p2 − p1‖² (4.18); row ``i`` of ``P`` =
    (p1, p2, ‖p2 − p1‖², r² ‖p2 − p1‖²)."""
    dd = P[i, 6]
    if not dd > 0.0:
        return False
    x1 = P[i, 0]
    y1 = P[i, 1]
    z1 = P[i, 2]
    x2 = P[i, 3]
    y2 = P[i, 4]
    z2 = P[i, 5]
    dx = x2 - x1
    dy = y2 - y1
    dz = z2 - z1
    ax = px - x1
    ay = py - y1
    az = pz - z1
    lam = (ax * dx + ay * dy + az * dz) / dd
    if not (lam > 0.0 and lam < 1.0):
        return False
    bx = px - x2
    by = py - y2
    bz = pz - z2
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    return cx * cx + cy * cy + cz * cz < P[i, 7]


@njit(inline="always")
def in_ellipsoid(px, py, pz, P, i):
    """(4.24) then x²/a² + (y² + z²)/b² < 1 (4.19); row ``i`` of ``P`` = (c, R row-major, 1/a²,
    1/b²). x²/a² ≥ 1 already decides (adding a non-negative term cannot bring a
    rounded sum back below 1)."""
    dx = px - P[i, 0]
    dy = py - P[i, 1]
    dz = pz - P[i, 2]
    x = dx * P[i, 3] + dy * P[i, 6] + dz * P[i, 9]
    xx = x * x * P[i, 12]
    if xx >= 1.0:
        return False
    y = dx * P[i, 4] + dy * P[i, 7] + dz * P[i, 10]
    z = dx * P[i, 5] + dy * P[i, 8] + dz * P[i, 11]
    return xx + (y * y + z * z) * P[i, 13] < 1.0


@njit(inline="always")
def _inside(method, px, py, pz, P, i):
    if method == SPHERES:
        return in_sphere(px, py, pz, P, i)
    if method == CYLINDERS:
        return in_cylinder(px, py, pz, P, i)
    return in_ellipsoid(px, py, pz, P, i)


@njit(inline="always")
def _in_segment(method, px, py, pz, k, A, P, scale, offset, per):
    """Whether a shape of segment k contains p: a capsule cull (every shape of the
    segment lies inside it), then the shapes nearest p along the segment.
    ``A[k]`` = (p1, d = p2 − p1, e = d/‖d‖², capsule radius²)."""
    ax = px - A[k, 0]
    ay = py - A[k, 1]
    az = pz - A[k, 2]
    t = ax * A[k, 6] + ay * A[k, 7] + az * A[k, 8]
    tc = min(max(t, 0.0), 1.0)
    qx = ax - tc * A[k, 3]
    qy = ay - tc * A[k, 4]
    qz = az - tc * A[k, 5]
    if qx * qx + qy * qy + qz * qz > A[k, 9]:
        return False
    # index (0..per−1) of the shape centre nearest p along the segment
    t = t * scale - offset
    if t <= 0.0:
        j = 0
    elif t >= per - 1.0:
        j = per - 1
    else:
        j = int(np.floor(t + 0.5))
    for jj in range(max(j - 1, 0), min(j + 2, per)):
        if _inside(method, px, py, pz, P, k * per + jj):
            return True
    return False


@njit(inline="always")
def _tile_segments(segwin, box, v0, v1, u0, u1, bb, lst):
    """Segments whose window meets the tile and whose box meets the tile's point box,
    in segment order; returns how many were written to ``lst``."""
    m = 0
    for k in range(segwin.shape[0]):
        if segwin[k, 0] >= u1 or segwin[k, 1] <= u0 or segwin[k, 2] >= v1 \
                or segwin[k, 3] <= v0:
            continue
        if box[k, 0, 0] > bb[1, 0] or box[k, 1, 0] < bb[0, 0] or box[k, 0, 1] > bb[1, 1] \
                or box[k, 1, 1] < bb[0, 1] or box[k, 0, 2] > bb[1, 2] or box[k, 1, 2] < bb[0, 2]:
            continue
        lst[m] = k
        m += 1
    return m


@njit(inline="always")
def _dist2(x, y, z, cx, cy, cz):
    dx = x - cx
    dy = y - cy
    dz = z - cz
    return dx * dx + dy * dy + dz * dz


@njit(inline="always")
def _push(buf, pix, out_ball, n, x, y, z, p, ob):
    """Append a candidate point (its flat pixel index ``p``) to the tile's buffers."""
    buf[n, 0] = x
    buf[n, 1] = y
    buf[n, 2] = z
    pix[n] = p
    out_ball[n] = ob
    return n + 1


@njit(parallel=True, cache=True)
def tiles(from_depth, depth, depth_scale, xcol, fy, cy, rays, R, t, zmin, zmax,
          points, labels, status, use_status, candidate, outside, codes,
          method, scale, offset, per, r_win, r_box, r_axis, r_prm,
          crop, c_win, c_box, c_axis, c_prm, wc, wr2, ball_first, cull2, floor, tile,
          want_robot, kept_pts, kept_idx, rob_pts, rob_idx, counts):
    """Removal, reach crop and floor crop, tile by tile (module doc).

    Source: with ``from_depth`` the valid pixels of ``depth`` back-projected ((4.5),
    (4.12), the arithmetic of :func:`sensing.cloud.depth_to_cloud`; ``xcol[u] =
    (u − c_x)/f_x``, or the ray table ``rays[v, u]`` = (x/z, y/z) of a distorted
    camera when it is not empty, NaN: no reading), else the ``candidate`` pixels of
    the organised cloud ``points`` (``use_status``: its status 3 marks the points
    outside the workspace ball).
    Sink: with ``from_depth`` the kept points (and, with ``want_robot``, the robot
    points) with their flat pixel indices, written per band of ``tile`` rows at
    band × tile × width, ``counts[band] = (kept, robot)``; else ``labels`` in place
    (the segment's code, or ``outside``). ``crop`` switches the reach crop on;
    ``ball_first``: the points farther than √cull2 from the workspace centre are
    dropped first (when no robot shape reaches that far: see :func:`fast.classify`);
    ``floor`` = −inf for no floor crop."""
    if from_depth:
        h, w = depth.shape
    else:
        h, w = labels.shape
    nseg = r_win.shape[0]
    nty = (h + tile - 1) // tile
    use_rays = rays.shape[0] > 0
    r00, r01, r02 = R[0, 0], R[0, 1], R[0, 2]
    r10, r11, r12 = R[1, 0], R[1, 1], R[1, 2]
    r20, r21, r22 = R[2, 0], R[2, 1], R[2, 2]
    t0, t1, t2 = t[0], t[1], t[2]
    wc0, wc1, wc2 = wc[0], wc[1], wc[2]
    for ty in prange(nty):
        r_lst = np.empty(nseg, dtype=np.int64)
        c_lst = np.empty(nseg, dtype=np.int64)
        buf = np.empty((tile * tile, 3))
        pix = np.empty(tile * tile, dtype=np.int64)
        out_ball = np.empty(tile * tile, dtype=np.bool_)
        bb = np.empty((2, 3))
        base = ty * tile * w
        nk = 0
        nr = 0
        v0 = ty * tile
        v1 = min(v0 + tile, h)
        for u0 in range(0, w, tile):
            u1 = min(u0 + tile, w)
            # 1. the tile's candidate points (one loop per source: the depth
            # image's has no per-pixel switch), then their box
            n = 0
            if from_depth:
                for v in range(v0, v1):
                    yv = (v - cy) / fy
                    for u in range(u0, u1):
                        z = depth[v, u] * depth_scale
                        if not (z >= zmin and z <= zmax):
                            continue
                        if use_rays:
                            xd = rays[v, u, 0] * z
                            yd = rays[v, u, 1] * z
                            if xd != xd:  # no ray (NaN): no reading
                                continue
                        else:
                            xd = xcol[u] * z
                            yd = yv * z
                        x = r00 * xd + r01 * yd + r02 * z + t0
                        y = r10 * xd + r11 * yd + r12 * z + t1
                        zz = r20 * xd + r21 * yd + r22 * z + t2
                        ob = False
                        if crop:
                            d2 = _dist2(x, y, zz, wc0, wc1, wc2)
                            ob = not d2 < wr2
                            if ob and ball_first and d2 >= cull2:
                                continue
                        n = _push(buf, pix, out_ball, n, x, y, zz, v * w + u, ob)
            else:
                for v in range(v0, v1):
                    for u in range(u0, u1):
                        if labels[v, u] != candidate:
                            continue
                        x = points[v, u, 0]
                        y = points[v, u, 1]
                        zz = points[v, u, 2]
                        ob = False
                        if crop:
                            d2 = _dist2(x, y, zz, wc0, wc1, wc2)
                            ob = status[v, u] == 3 if use_status else not d2 < wr2
                            if ob and ball_first and d2 >= cull2:
                                labels[v, u] = outside
                                continue
                        n = _push(buf, pix, out_ball, n, x, y, zz, v * w + u, ob)
            if n == 0:
                continue
            for i in range(3):
                lo = np.inf
                hi = -np.inf
                for m in range(n):
                    lo = min(lo, buf[m, i])
                    hi = max(hi, buf[m, i])
                bb[0, i] = lo
                bb[1, i] = hi
            # 2. the segments that can hold them
            mr = _tile_segments(r_win, r_box, v0, v1, u0, u1, bb, r_lst)
            mc = _tile_segments(c_win, c_box, v0, v1, u0, u1, bb, c_lst) if crop else 0
            # 3. each point: robot (highest segment), else outside, else kept. The
            # enlarged segment that holds a point moves to the front of c_lst (tried
            # first for the next point). Written out here, not in a helper: numba
            # would count references of the arrays passed to it at every point.
            for i in range(n):
                px = buf[i, 0]
                py = buf[i, 1]
                pz = buf[i, 2]
                res = -1  # kept
                if from_depth:
                    # any segment will do (no label to write): the one that held the
                    # last robot point is tried first
                    for j in range(mr):
                        k = r_lst[j]
                        if _in_segment(method, px, py, pz, k, r_axis, r_prm, scale, offset,
                                       per):
                            res = k
                            if j > 0:
                                r_lst[j] = r_lst[0]
                                r_lst[0] = k
                            break
                else:
                    for j in range(mr - 1, -1, -1):
                        k = r_lst[j]
                        if _in_segment(method, px, py, pz, k, r_axis, r_prm, scale, offset,
                                       per):
                            res = k
                            break
                if res == -1 and crop:
                    if out_ball[i]:
                        res = -2
                    else:
                        inside = False
                        for j in range(mc):
                            k = c_lst[j]
                            if _in_segment(method, px, py, pz, k, c_axis, c_prm, scale,
                                           offset, per):
                                inside = True
                                if j > 0:
                                    c_lst[j] = c_lst[0]
                                    c_lst[0] = k
                                break
                        if not inside:
                            res = -2
                if res == -1 and pz < floor:
                    res = -2
                if from_depth:
                    if res == -1:
                        kept_pts[base + nk, 0] = px
                        kept_pts[base + nk, 1] = py
                        kept_pts[base + nk, 2] = pz
                        kept_idx[base + nk] = pix[i]
                        nk += 1
                    elif res >= 0:
                        if want_robot:
                            rob_pts[base + nr, 0] = px
                            rob_pts[base + nr, 1] = py
                            rob_pts[base + nr, 2] = pz
                            rob_idx[base + nr] = pix[i]
                        nr += 1
                elif res != -1:
                    q = pix[i]
                    labels[q // w, q % w] = codes[res] if res >= 0 else outside
        if from_depth:
            counts[ty, 0] = nk
            counts[ty, 1] = nr


@njit(parallel=True, cache=True)
def remove_rows(points, labels, win, method, prm, codes, candidate):
    """Robot removal alone, by image rows: each row tests, shapes from the last to the
    first, the candidate pixels inside each shape's window (``win`` per shape, rows
    of ``prm``); the first shape that contains a point labels it with ``codes[s]``."""
    h = labels.shape[0]
    n = prm.shape[0]
    for v in prange(h):
        for s in range(n - 1, -1, -1):
            if v < win[s, 2] or v >= win[s, 3]:
                continue
            code = codes[s]
            for u in range(win[s, 0], win[s, 1]):
                if labels[v, u] == candidate and _inside(
                        method, points[v, u, 0], points[v, u, 1], points[v, u, 2], prm, s):
                    labels[v, u] = code


@njit(cache=True)
def robot_points(points, method, scale, offset, per, box, axis, prm, out):
    """``out[i]`` = whether point i (N, 3) is inside a shape of any segment (the
    box, capsule and nearest-shape culls of :func:`tiles`)."""
    for i in range(points.shape[0]):
        px = points[i, 0]
        py = points[i, 1]
        pz = points[i, 2]
        out[i] = False
        for k in range(box.shape[0] - 1, -1, -1):
            if px < box[k, 0, 0] or px > box[k, 1, 0] or py < box[k, 0, 1] \
                    or py > box[k, 1, 1] or pz < box[k, 0, 2] or pz > box[k, 1, 2]:
                continue
            if _in_segment(method, px, py, pz, k, axis, prm, scale, offset, per):
                out[i] = True
                break


@njit(parallel=True, cache=True)
def init_labels(status, labels, candidate, no_reading, out_of_range):
    """Label image from the cloud status: valid → candidate, else the reason."""
    h, w = status.shape
    for v in prange(h):
        for u in range(w):
            s = status[v, u]
            if s == 0 or s == 3:  # valid (inside or outside a region of interest)
                labels[v, u] = candidate
            elif s == 1:
                labels[v, u] = no_reading
            else:
                labels[v, u] = out_of_range
