"""Compiled inner loops of the fast path (numba, ``cache=True``, parallel over rows).

Removal: for each image row, every shape whose window covers the row tests the
row's pixels inside its window that are still candidates, shapes taken from the
last to the first; the first that contains a point labels it (so the highest-index
segment containing the point owns it, as in :func:`reference.owner_segment`). Reach crop, by
tiles of the image: the tile's candidates outside the workspace ball are dropped;
the segments whose enlarged window meets the tile and whose enlarged base-frame box
meets the box of the tile's remaining points are listed; each point is then tested
against the listed segments only (the one that held the previous point first), and
within a segment (after a capsule cull) only
against the enlarged shapes nearest its position along the segment (the nearest
centre and its two neighbours: equal shapes spaced along one axis contain a point
only if the nearest one does).

The inside tests are written with the same operations in the same order as the
numpy predicates of :mod:`spheres`, :mod:`cylinders` and :mod:`ellipsoids`, so the
fast path reproduces the reference bit for bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(inline="always")
def in_sphere(px, py, pz, c, r2):
    """‖p − c‖² < r², Algorithm I."""
    dx = px - c[0]
    dy = py - c[1]
    dz = pz - c[2]
    return dx * dx + dy * dy + dz * dz < r2


@njit(inline="always")
def in_cylinder(px, py, pz, p1, p2, dd, r2dd):
    """0 < λ < 1 (4.16) and ‖(p − p1) × (p − p2)‖² < r² ‖p2 − p1‖² (4.18)."""
    if not dd > 0.0:
        return False
    x1 = p1[0]
    y1 = p1[1]
    z1 = p1[2]
    x2 = p2[0]
    y2 = p2[1]
    z2 = p2[2]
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
    return cx * cx + cy * cy + cz * cz < r2dd


@njit(inline="always")
def in_ellipsoid(px, py, pz, c, R, ia2, ib2):
    """(4.24) then x²/a² + (y² + z²)/b² < 1 (4.19); x²/a² ≥ 1 already decides (adding
    a non-negative term cannot bring a rounded sum back below 1)."""
    dx = px - c[0]
    dy = py - c[1]
    dz = pz - c[2]
    x = dx * R[0, 0] + dy * R[1, 0] + dz * R[2, 0]
    xx = x * x * ia2
    if xx >= 1.0:
        return False
    y = dx * R[0, 1] + dy * R[1, 1] + dz * R[2, 1]
    z = dx * R[0, 2] + dy * R[1, 2] + dz * R[2, 2]
    return xx + (y * y + z * z) * ib2 < 1.0


@njit(parallel=True, cache=True)
def remove_spheres(points, labels, win, centres, r2, codes, candidate):
    """Label candidate pixels inside a sphere with the sphere's code."""
    h = labels.shape[0]
    n = centres.shape[0]
    for v in prange(h):
        for s in range(n - 1, -1, -1):
            if v < win[s, 2] or v >= win[s, 3]:
                continue
            c = centres[s]
            rr = r2[s]
            code = codes[s]
            for u in range(win[s, 0], win[s, 1]):
                if labels[v, u] == candidate and in_sphere(
                        points[v, u, 0], points[v, u, 1], points[v, u, 2], c, rr):
                    labels[v, u] = code


@njit(parallel=True, cache=True)
def remove_cylinders(points, labels, win, p1, p2, dd, r2dd, codes, candidate):
    """Label candidate pixels inside a cylinder with the cylinder's code."""
    h = labels.shape[0]
    n = p1.shape[0]
    for v in prange(h):
        for s in range(n - 1, -1, -1):
            if v < win[s, 2] or v >= win[s, 3]:
                continue
            a = p1[s]
            b = p2[s]
            q = dd[s]
            rr = r2dd[s]
            code = codes[s]
            for u in range(win[s, 0], win[s, 1]):
                if labels[v, u] == candidate and in_cylinder(
                        points[v, u, 0], points[v, u, 1], points[v, u, 2], a, b, q, rr):
                    labels[v, u] = code


@njit(parallel=True, cache=True)
def remove_ellipsoids(points, labels, win, centres, frames, ia2, ib2, codes, candidate):
    """Label candidate pixels inside an ellipsoid with the ellipsoid's code."""
    h = labels.shape[0]
    n = centres.shape[0]
    for v in prange(h):
        for s in range(n - 1, -1, -1):
            if v < win[s, 2] or v >= win[s, 3]:
                continue
            c = centres[s]
            R = frames[s]
            ia = ia2[s]
            ib = ib2[s]
            code = codes[s]
            for u in range(win[s, 0], win[s, 1]):
                if labels[v, u] == candidate and in_ellipsoid(
                        points[v, u, 0], points[v, u, 1], points[v, u, 2], c, R, ia, ib):
                    labels[v, u] = code


@njit(inline="always")
def _nearest(px, py, pz, p1, e, lam, offset, per_seg):
    """Index (0..per_seg−1) of the shape centre nearest p along a segment."""
    t = ((px - p1[0]) * e[0] + (py - p1[1]) * e[1] + (pz - p1[2]) * e[2]) * lam - offset
    if t <= 0.0:
        return 0
    if t >= per_seg - 1.0:
        return per_seg - 1
    return int(np.floor(t + 0.5))


@njit(inline="always")
def _near_segment(px, py, pz, p1, d, e, cap2):
    """Whether p is within the capsule of squared radius cap2 around segment p1 + t d
    (a cull: every shape of the segment lies inside that capsule)."""
    ax = px - p1[0]
    ay = py - p1[1]
    az = pz - p1[2]
    t = ax * e[0] + ay * e[1] + az * e[2]
    t = min(max(t, 0.0), 1.0)
    qx = ax - t * d[0]
    qy = ay - t * d[1]
    qz = az - t * d[2]
    return qx * qx + qy * qy + qz * qz <= cap2


@njit(inline="always")
def _in_ball(px, py, pz, c, r2):
    dx = px - c[0]
    dy = py - c[1]
    dz = pz - c[2]
    return dx * dx + dy * dy + dz * dz < r2


@njit(inline="always")
def _tile_prepass(points, labels, status, use_status, v0, v1, u0, u1, wc, wr2, candidate,
                  outside, bb):
    """Workspace test of a tile's candidates (outside → ``outside``); box of the rest.
    With ``use_status`` the cloud already flagged the points outside the workspace
    ball (status 3, the same test done when the point was computed)."""
    n = 0
    for i in range(3):
        bb[0, i] = np.inf
        bb[1, i] = -np.inf
    for v in range(v0, v1):
        for u in range(u0, u1):
            if labels[v, u] != candidate:
                continue
            if use_status:
                if status[v, u] == 3:
                    labels[v, u] = outside
                    continue
                px = points[v, u, 0]
                py = points[v, u, 1]
                pz = points[v, u, 2]
            else:
                px = points[v, u, 0]
                py = points[v, u, 1]
                pz = points[v, u, 2]
                if not _in_ball(px, py, pz, wc, wr2):
                    labels[v, u] = outside
                    continue
            n += 1
            bb[0, 0] = min(bb[0, 0], px)
            bb[0, 1] = min(bb[0, 1], py)
            bb[0, 2] = min(bb[0, 2], pz)
            bb[1, 0] = max(bb[1, 0], px)
            bb[1, 1] = max(bb[1, 1], py)
            bb[1, 2] = max(bb[1, 2], pz)
    return n


@njit(inline="always")
def _tile_segments(segwin, box, v0, v1, u0, u1, bb, lst):
    """Segments whose enlarged window meets the tile and whose box meets the tile's
    point box, in segment order; returns how many were written to ``lst``."""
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


@njit(parallel=True, cache=True)
def crop_spheres(points, labels, status, use_status, segwin, box, wc, wr2, seg_p1, seg_d,
                 seg_e, cap2, lam, centres, r2, candidate, outside, tile):
    """Candidates outside the workspace or every enlarged sphere get ``outside``."""
    h, w = labels.shape
    nseg = segwin.shape[0]
    per = lam + 1
    nty = (h + tile - 1) // tile
    ntx = (w + tile - 1) // tile
    for ty in prange(nty):
        lst = np.empty(nseg, dtype=np.int64)
        bb = np.empty((2, 3))
        v0 = ty * tile
        v1 = min(v0 + tile, h)
        for tx in range(ntx):
            u0 = tx * tile
            u1 = min(u0 + tile, w)
            if _tile_prepass(points, labels, status, use_status, v0, v1, u0, u1, wc, wr2,
                             candidate, outside, bb) == 0:
                continue
            m = _tile_segments(segwin, box, v0, v1, u0, u1, bb, lst)
            last = -1  # the segment that held the previous point: tried first
            for v in range(v0, v1):
                for u in range(u0, u1):
                    if labels[v, u] != candidate:
                        continue
                    px = points[v, u, 0]
                    py = points[v, u, 1]
                    pz = points[v, u, 2]
                    inside = False
                    for i in range(-1, m):
                        k = last if i < 0 else lst[i]
                        if k < 0 or (i >= 0 and k == last):
                            continue
                        if not _near_segment(px, py, pz, seg_p1[k], seg_d[k], seg_e[k],
                                             cap2[k]):
                            continue
                        j = _nearest(px, py, pz, seg_p1[k], seg_e[k], lam, 0.0, per)
                        for jj in range(max(j - 1, 0), min(j + 2, per)):
                            s = k * per + jj
                            if in_sphere(px, py, pz, centres[s], r2[s]):
                                inside = True
                                break
                        if inside:
                            last = k
                            break
                    if not inside:
                        labels[v, u] = outside


@njit(parallel=True, cache=True)
def crop_ellipsoids(points, labels, status, use_status, segwin, box, wc, wr2, seg_p1, seg_d,
                    seg_e, cap2, lam, centres, frames, ia2, ib2, candidate, outside, tile):
    """Candidates outside the workspace or every enlarged ellipsoid get ``outside``."""
    h, w = labels.shape
    nseg = segwin.shape[0]
    nty = (h + tile - 1) // tile
    ntx = (w + tile - 1) // tile
    for ty in prange(nty):
        lst = np.empty(nseg, dtype=np.int64)
        bb = np.empty((2, 3))
        v0 = ty * tile
        v1 = min(v0 + tile, h)
        for tx in range(ntx):
            u0 = tx * tile
            u1 = min(u0 + tile, w)
            if _tile_prepass(points, labels, status, use_status, v0, v1, u0, u1, wc, wr2,
                             candidate, outside, bb) == 0:
                continue
            m = _tile_segments(segwin, box, v0, v1, u0, u1, bb, lst)
            last = -1  # the segment that held the previous point: tried first
            for v in range(v0, v1):
                for u in range(u0, u1):
                    if labels[v, u] != candidate:
                        continue
                    px = points[v, u, 0]
                    py = points[v, u, 1]
                    pz = points[v, u, 2]
                    inside = False
                    for i in range(-1, m):
                        k = last if i < 0 else lst[i]
                        if k < 0 or (i >= 0 and k == last):
                            continue
                        if not _near_segment(px, py, pz, seg_p1[k], seg_d[k], seg_e[k],
                                             cap2[k]):
                            continue
                        j = _nearest(px, py, pz, seg_p1[k], seg_e[k], lam, 0.5, lam)
                        for jj in range(max(j - 1, 0), min(j + 2, lam)):
                            s = k * lam + jj
                            if in_ellipsoid(px, py, pz, centres[s], frames[s], ia2[s], ib2[s]):
                                inside = True
                                break
                        if inside:
                            last = k
                            break
                    if not inside:
                        labels[v, u] = outside


@njit(parallel=True, cache=True)
def crop_cylinders(points, labels, status, use_status, segwin, box, wc, wr2, p1, p2, dd, r2dd,
                   candidate, outside, tile):
    """Candidates outside the workspace or every enlarged cylinder get ``outside``."""
    h, w = labels.shape
    nseg = segwin.shape[0]
    nty = (h + tile - 1) // tile
    ntx = (w + tile - 1) // tile
    for ty in prange(nty):
        lst = np.empty(nseg, dtype=np.int64)
        bb = np.empty((2, 3))
        v0 = ty * tile
        v1 = min(v0 + tile, h)
        for tx in range(ntx):
            u0 = tx * tile
            u1 = min(u0 + tile, w)
            if _tile_prepass(points, labels, status, use_status, v0, v1, u0, u1, wc, wr2,
                             candidate, outside, bb) == 0:
                continue
            m = _tile_segments(segwin, box, v0, v1, u0, u1, bb, lst)
            last = -1  # the segment that held the previous point: tried first
            for v in range(v0, v1):
                for u in range(u0, u1):
                    if labels[v, u] != candidate:
                        continue
                    px = points[v, u, 0]
                    py = points[v, u, 1]
                    pz = points[v, u, 2]
                    inside = False
                    for i in range(-1, m):
                        k = last if i < 0 else lst[i]
                        if k < 0 or (i >= 0 and k == last):
                            continue
                        if in_cylinder(px, py, pz, p1[k], p2[k], dd[k], r2dd[k]):
                            inside = True
                            last = k
                            break
                    if not inside:
                        labels[v, u] = outside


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
