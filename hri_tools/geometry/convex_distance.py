"""Exact distance between two convex primitives: GJK on their support functions.

A primitive is a *core* swept by a sphere of ``radius`` (m): the core is a point
(a sphere), a segment (a capsule), a box, a solid cylinder or the convex hull of a
vertex set (a mesh), placed by a rotation ``R`` (3×3) and a translation ``t`` (3,)
from its own frame to a common frame (the robot's base frame, say). In its own frame

- ``POINT``: the origin; ``params`` unused;
- ``SEGMENT``: from (0, 0, −h) to (0, 0, h), ``h = params[0]`` (m);
- ``BOX``: |x| ≤ params[0], |y| ≤ params[1], |z| ≤ params[2] (half extents, m);
- ``CYLINDER``: x² + y² ≤ params[0]², |z| ≤ params[1] (radius, half height, m);
- ``HULL``: the convex hull of ``verts[start:start + count]`` (m, own frame).

The distance of two cores comes from the Gilbert-Johnson-Keerthi iteration (GJK,
with Johnson's sub-algorithm as Ericson's *Real-Time Collision Detection* §5.1 and
§9.5 write it), stopped when the gap between its upper bound ‖v‖ and its lower bound
v·w/‖v‖ is below ``TOL`` (1e-9 m): exact in finitely many steps for polytopes
(point, segment, box, hull), to ``TOL`` for the cylinder's curved side. The swept
spheres then subtract exactly: d = d_core − r_a − r_b along the cores' closest-point
direction, so a sphere or capsule is as exact as its core, penetrating too, while
its core stays outside the other shape. When the cores themselves overlap (d_core ≤
``TOL``), GJK gives no depth: :func:`primitive_distance` says so (``overlap``) and
the caller decides (the plant asks pybullet for that pair).
"""

from __future__ import annotations

import numpy as np
from numba import njit

POINT = 0
SEGMENT = 1
BOX = 2
CYLINDER = 3
HULL = 4
KINDS = {"point": POINT, "segment": SEGMENT, "box": BOX, "cylinder": CYLINDER, "hull": HULL}

#: The GJK stopping gap (m): upper bound − lower bound of the core distance.
TOL = 1e-9
#: GJK iterations at most (a polytope pair needs a few; a cylinder's side ~10-40).
MAX_ITER = 200


@njit(cache=True)
def workspace() -> np.ndarray:
    """Scratch for :func:`core_distance` and :func:`primitive_distance` (reused across
    calls)."""
    return np.zeros((15, 4))


@njit(cache=True)
def support(kind: int, params: np.ndarray, verts: np.ndarray, start: int, count: int,
            R: np.ndarray, t: np.ndarray, dx: float, dy: float, dz: float,
            out: np.ndarray) -> None:
    """The point of a core farthest along direction (dx, dy, dz) (common frame), into
    ``out`` (3, common frame): argmax_{x ∈ core} d·x, the core's support mapping.

    ``kind``, ``params``, ``verts[start:start + count]`` describe the core in its own
    frame (module docstring); ``R`` (3×3) and ``t`` (3, m) place it."""
    # the direction in the core's frame: Rᵀ d
    lx = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz
    ly = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz
    lz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz
    sx = 0.0
    sy = 0.0
    sz = 0.0
    if kind == SEGMENT:
        sz = params[0] if lz >= 0.0 else -params[0]
    elif kind == BOX:
        sx = params[0] if lx >= 0.0 else -params[0]
        sy = params[1] if ly >= 0.0 else -params[1]
        sz = params[2] if lz >= 0.0 else -params[2]
    elif kind == CYLINDER:
        rho = np.sqrt(lx * lx + ly * ly)
        if rho > 0.0:
            sx = params[0] * lx / rho
            sy = params[0] * ly / rho
        sz = params[1] if lz >= 0.0 else -params[1]
    elif kind == HULL:
        best = -np.inf
        for i in range(start, start + count):
            s = verts[i, 0] * lx + verts[i, 1] * ly + verts[i, 2] * lz
            if s > best:
                best = s
                sx = verts[i, 0]
                sy = verts[i, 1]
                sz = verts[i, 2]
    for k in range(3):
        out[k] = R[k, 0] * sx + R[k, 1] * sy + R[k, 2] * sz + t[k]


@njit(cache=True)
def _closest_segment(W: np.ndarray, lam: np.ndarray, i: int, j: int) -> float:
    """Closest point to the origin on segment W[i]–W[j]: its barycentric weights into
    ``lam`` (4; 0 for the other vertices); returns its squared norm."""
    abx = W[j, 0] - W[i, 0]
    aby = W[j, 1] - W[i, 1]
    abz = W[j, 2] - W[i, 2]
    den = abx * abx + aby * aby + abz * abz
    s = 0.0
    if den > 0.0:
        s = -(W[i, 0] * abx + W[i, 1] * aby + W[i, 2] * abz) / den
    s = min(max(s, 0.0), 1.0)
    for k in range(4):
        lam[k] = 0.0
    lam[i] = 1.0 - s
    lam[j] = s
    px = W[i, 0] + s * abx
    py = W[i, 1] + s * aby
    pz = W[i, 2] + s * abz
    return px * px + py * py + pz * pz


@njit(cache=True)
def _closest_triangle(W: np.ndarray, lam: np.ndarray, i: int, j: int, m: int) -> float:
    """Closest point to the origin on triangle W[i], W[j], W[m] (Ericson's
    ClosestPtPointTriangle, §5.1.5, with p = 0): its barycentric weights into ``lam``
    (4; 0 off the feature it lies on); returns its squared norm."""
    ax, ay, az = W[i, 0], W[i, 1], W[i, 2]
    abx, aby, abz = W[j, 0] - ax, W[j, 1] - ay, W[j, 2] - az
    acx, acy, acz = W[m, 0] - ax, W[m, 1] - ay, W[m, 2] - az
    d1 = -(abx * ax + aby * ay + abz * az)
    d2 = -(acx * ax + acy * ay + acz * az)
    for k in range(4):
        lam[k] = 0.0
    if d1 <= 0.0 and d2 <= 0.0:  # vertex a
        lam[i] = 1.0
        return ax * ax + ay * ay + az * az
    bx, by, bz = W[j, 0], W[j, 1], W[j, 2]
    d3 = -(abx * bx + aby * by + abz * bz)
    d4 = -(acx * bx + acy * by + acz * bz)
    if d3 >= 0.0 and d4 <= d3:  # vertex b
        lam[j] = 1.0
        return bx * bx + by * by + bz * bz
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:  # edge ab
        return _closest_segment(W, lam, i, j)
    cx, cy, cz = W[m, 0], W[m, 1], W[m, 2]
    d5 = -(abx * cx + aby * cy + abz * cz)
    d6 = -(acx * cx + acy * cy + acz * cz)
    if d6 >= 0.0 and d5 <= d6:  # vertex c
        lam[m] = 1.0
        return cx * cx + cy * cy + cz * cz
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:  # edge ac
        return _closest_segment(W, lam, i, m)
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:  # edge bc
        return _closest_segment(W, lam, j, m)
    den = va + vb + vc
    if not den > 0.0:  # a flat triangle: its best edge
        best = _closest_segment(W, lam, i, j)
        li, lj = lam[i], lam[j]
        e = _closest_segment(W, lam, i, m)
        if e < best:
            return e
        e = _closest_segment(W, lam, j, m)
        if e < best:
            return e
        for k in range(4):
            lam[k] = 0.0
        lam[i] = li
        lam[j] = lj
        return best
    v = vb / den
    w = vc / den
    lam[i] = 1.0 - v - w
    lam[j] = v
    lam[m] = w
    px = ax + v * abx + w * acx
    py = ay + v * aby + w * acy
    pz = az + v * abz + w * acz
    return px * px + py * py + pz * pz


@njit(cache=True)
def _closest_tetrahedron(W: np.ndarray, lam: np.ndarray, tmp: np.ndarray) -> float:
    """Closest point to the origin in tetrahedron W[0..3] (Ericson's
    ClosestPtPointTetrahedron, §5.1.6): −1 when the origin is inside, else the best
    face's squared norm, its weights into ``lam`` (``tmp``: 4 floats of scratch)."""
    best = np.inf
    inside = True
    for f in range(4):
        # faces (0 1 2 | 3), (0 2 3 | 1), (0 3 1 | 2), (1 3 2 | 0)
        if f == 0:
            a, b, c, o = 0, 1, 2, 3
        elif f == 1:
            a, b, c, o = 0, 2, 3, 1
        elif f == 2:
            a, b, c, o = 0, 3, 1, 2
        else:
            a, b, c, o = 1, 3, 2, 0
        ux, uy, uz = W[b, 0] - W[a, 0], W[b, 1] - W[a, 1], W[b, 2] - W[a, 2]
        vx, vy, vz = W[c, 0] - W[a, 0], W[c, 1] - W[a, 1], W[c, 2] - W[a, 2]
        nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        ex, ey, ez = W[o, 0] - W[a, 0], W[o, 1] - W[a, 1], W[o, 2] - W[a, 2]
        s_origin = -(nx * W[a, 0] + ny * W[a, 1] + nz * W[a, 2])
        s_other = nx * ex + ny * ey + nz * ez
        # outside the face's plane (or a flat tetrahedron: test every face)
        if s_origin * s_other < 0.0 or abs(s_other) <= 1e-12 * np.sqrt(
                (nx * nx + ny * ny + nz * nz) * (ex * ex + ey * ey + ez * ez)):
            inside = False
            e = _closest_triangle(W, tmp, a, b, c)
            if e < best:
                best = e
                lam[:] = tmp
    if inside:
        return -1.0
    return best


@njit(cache=True)
def core_distance(kind_a: int, params_a: np.ndarray, R_a: np.ndarray, t_a: np.ndarray,
                  kind_b: int, params_b: np.ndarray, R_b: np.ndarray, t_b: np.ndarray,
                  verts: np.ndarray, start_a: int, count_a: int, start_b: int, count_b: int,
                  stop_above: float, on_a: np.ndarray, on_b: np.ndarray,
                  work: np.ndarray) -> float:
    """Distance (m) between two cores (radius 0) by GJK, to ``TOL``; their closest
    points into ``on_a``, ``on_b`` (3 each, common frame). 0 when they overlap (the
    points are then a common point, or near one). Once the distance is known to
    exceed ``stop_above`` (m; ``inf`` never), GJK stops and returns a lower bound of
    it, above ``stop_above`` (the points are then not the closest). ``work``: scratch,
    (15, 4) floats (:func:`workspace`). Other arguments as :func:`support`'s."""
    W = work[:12, :3]  # rows 0-3: w = a − b; 4-7: a; 8-11: b
    lam = work[12]
    keep = work[13]
    tmp = work[14]
    pa = work[:3, 3]
    pb = work[3:6, 3]
    lam[:] = 0.0
    # first search direction: between the frames' origins
    dx, dy, dz = t_b[0] - t_a[0], t_b[1] - t_a[1], t_b[2] - t_a[2]
    if dx == 0.0 and dy == 0.0 and dz == 0.0:
        dx = 1.0
    support(kind_a, params_a, verts, start_a, count_a, R_a, t_a, dx, dy, dz, pa)
    support(kind_b, params_b, verts, start_b, count_b, R_b, t_b, -dx, -dy, -dz, pb)
    for c in range(3):
        W[4, c] = pa[c]
        W[8, c] = pb[c]
        W[0, c] = pa[c] - pb[c]
    n = 1
    lam[0] = 1.0
    vx, vy, vz = W[0, 0], W[0, 1], W[0, 2]
    vv = vx * vx + vy * vy + vz * vz
    lower = 0.0
    for _ in range(MAX_ITER):
        if vv <= TOL * TOL:
            vv = 0.0
            break
        # support of A − B in direction −v
        support(kind_a, params_a, verts, start_a, count_a, R_a, t_a, -vx, -vy, -vz, pa)
        support(kind_b, params_b, verts, start_b, count_b, R_b, t_b, vx, vy, vz, pb)
        wx, wy, wz = pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]
        vw = vx * wx + vy * wy + vz * wz
        # ‖v‖ − v·w/‖v‖: upper minus lower bound of the distance
        if vv - vw <= TOL * np.sqrt(vv):
            break
        if vw > 0.0:
            lower = max(lower, vw / np.sqrt(vv))
            if lower > stop_above:
                return lower
        W[n, 0], W[n, 1], W[n, 2] = wx, wy, wz
        for c in range(3):
            W[4 + n, c] = pa[c]
            W[8 + n, c] = pb[c]
        n += 1
        keep[:] = lam
        if n == 2:
            e = _closest_segment(W, lam, 0, 1)
        elif n == 3:
            e = _closest_triangle(W, lam, 0, 1, 2)
        else:
            e = _closest_tetrahedron(W, lam, tmp)
            if e < 0.0:  # the origin is inside: the cores overlap
                vv = 0.0
                break
        if e >= vv:  # no progress (rounding): the previous simplex stands
            n -= 1
            lam[:] = keep
            break
        # v: the new closest point; drop the vertices it does not need
        m = 0
        for k in range(n):
            if lam[k] > 0.0:
                for c in range(3):
                    W[m, c] = W[k, c]
                    W[4 + m, c] = W[4 + k, c]
                    W[8 + m, c] = W[8 + k, c]
                lam[m] = lam[k]
                m += 1
        for k in range(m, 4):
            lam[k] = 0.0
        n = m
        vx, vy, vz = 0.0, 0.0, 0.0
        for k in range(n):
            vx += lam[k] * W[k, 0]
            vy += lam[k] * W[k, 1]
            vz += lam[k] * W[k, 2]
        vv = e
    # the closest points from the barycentric weights of the final simplex
    total = 0.0
    for k in range(n):
        total += lam[k]
    for c in range(3):
        on_a[c] = 0.0
        on_b[c] = 0.0
        for k in range(n):
            on_a[c] += (lam[k] / total) * W[4 + k, c]
            on_b[c] += (lam[k] / total) * W[8 + k, c]
    if vv == 0.0:
        return 0.0
    return np.sqrt(vv)


@njit(cache=True)
def primitive_distance(kind_a: int, params_a: np.ndarray, radius_a: float, R_a: np.ndarray,
                       t_a: np.ndarray, kind_b: int, params_b: np.ndarray, radius_b: float,
                       R_b: np.ndarray, t_b: np.ndarray, verts: np.ndarray, start_a: int,
                       count_a: int, start_b: int, count_b: int, stop_above: float,
                       on_a: np.ndarray, on_b: np.ndarray, work: np.ndarray
                       ) -> tuple[float, bool]:
    """Signed distance (m) between two primitives, cores swept by spheres of
    ``radius_a``, ``radius_b`` (m): d = d_core − r_a − r_b (negative when they
    penetrate), and their closest (deepest, when penetrating) surface points into
    ``on_a``, ``on_b`` (3, common frame). Returns (d, overlap): ``overlap`` True when
    the cores themselves overlap (d_core ≤ ``TOL``): d is then −r_a − r_b, not the
    penetration depth. A pair found farther apart than ``stop_above`` (m) returns a
    lower bound above it, without its points. ``work``: scratch (:func:`workspace`).
    Other arguments as :func:`support`'s."""
    dc = core_distance(kind_a, params_a, R_a, t_a, kind_b, params_b, R_b, t_b, verts,
                       start_a, count_a, start_b, count_b, stop_above + radius_a + radius_b,
                       on_a, on_b, work)
    if dc <= TOL:
        return -radius_a - radius_b, True
    d = dc - radius_a - radius_b
    if d > stop_above:
        return d, False
    if radius_a != 0.0 or radius_b != 0.0:
        for c in range(3):
            u = (on_b[c] - on_a[c]) / dc
            on_a[c] += radius_a * u
            on_b[c] -= radius_b * u
    return d, False
