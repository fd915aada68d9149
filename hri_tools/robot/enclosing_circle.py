"""The smallest circle holding a set of 2-D points (Welzl's algorithm), for the
cross-sections of the cylinders ``hri robot shapes`` fits."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

Array = NDArray[np.float64]


@njit(cache=True)
def _welzl(P: Array) -> tuple[float, float, float]:
    """Welzl's incremental smallest enclosing circle of P (N, 2): (cx, cy, r)."""
    n = P.shape[0]
    cx, cy, r2 = P[0, 0], P[0, 1], 0.0
    for i in range(1, n):
        if (P[i, 0] - cx) ** 2 + (P[i, 1] - cy) ** 2 <= r2 * (1 + 1e-12) + 1e-24:
            continue
        cx, cy, r2 = P[i, 0], P[i, 1], 0.0
        for j in range(i):
            if (P[j, 0] - cx) ** 2 + (P[j, 1] - cy) ** 2 <= r2 * (1 + 1e-12) + 1e-24:
                continue
            cx, cy = (P[i, 0] + P[j, 0]) / 2, (P[i, 1] + P[j, 1]) / 2
            r2 = (P[i, 0] - cx) ** 2 + (P[i, 1] - cy) ** 2
            for k in range(j):
                if (P[k, 0] - cx) ** 2 + (P[k, 1] - cy) ** 2 <= r2 * (1 + 1e-12) + 1e-24:
                    continue
                bx, by = P[j, 0] - P[i, 0], P[j, 1] - P[i, 1]
                qx, qy = P[k, 0] - P[i, 0], P[k, 1] - P[i, 1]
                d = 2 * (bx * qy - by * qx)
                if abs(d) < 1e-18:  # collinear: the farthest pair of the three
                    best = -1.0
                    for u, v in ((i, j), (i, k), (j, k)):
                        mx, my = (P[u, 0] + P[v, 0]) / 2, (P[u, 1] + P[v, 1]) / 2
                        rr = (P[u, 0] - mx) ** 2 + (P[u, 1] - my) ** 2
                        if rr > best:
                            best, cx, cy = rr, mx, my
                    r2 = best
                else:
                    bb, qq = bx * bx + by * by, qx * qx + qy * qy
                    ux = (qy * bb - by * qq) / d
                    uy = (bx * qq - qx * bb) / d
                    cx, cy, r2 = P[i, 0] + ux, P[i, 1] + uy, ux * ux + uy * uy
    return cx, cy, np.sqrt(r2)


def enclosing_circle(P: Array) -> tuple[Array, float]:
    """Smallest circle holding the 2-D points ``P`` (N, 2): centre and radius (Welzl's
    algorithm over a fixed shuffle; the radius is the exact farthest distance)."""
    order = np.random.default_rng(0).permutation(len(P))
    cx, cy, _ = _welzl(np.ascontiguousarray(P[order], dtype=float))
    c = np.array([cx, cy])
    return c, _max_dist(P, c)


def _max_dist(P: Array, c: Array) -> float:
    d = P - c
    return float(np.sqrt(np.max(np.einsum("ij,ij->i", d, d))))
