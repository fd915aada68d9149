"""Link repulsion in the null space (method spec §3.1; dissertation 3.2.1-3.2.2).

Per link segment (from one joint origin to the next, rigid with its link) and
obstacle point p_o: the closest point p_l and distance η (3.44)-(3.46), the
potential U = (k_LO/2)(1/η − 1/η_lim)² for η ≤ η_lim (Khatib 1986), and

    σ = −Σ ∇U = Σ (k_LO/η²)(1/η − 1/η_lim) J_lᵀ (p_l − p_o)/η      [resolved sign]

with J_l the 3×n position Jacobian of p_l. η_lim = eta_lim + the link's
radius (η is measured to the link axis). By default each link feels only its
nearest obstacle point; ``mode="sum"`` sums over every point, as (3.42) does.

J_lᵀ f is evaluated as J_0ᵀ [f; p_l × f], J_0 the 6×n Jacobian (2.27) of the
base origin rigid with the link (virtual work: a force f at p_l is the wrench
(f, p_l × f) at the origin). So one Jacobian serves every link and point.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hri_tools.config import Segment
from hri_tools.control.errors import ControlInputError
from hri_tools.geometry.segment import closest_point_on_segment
from hri_tools.robot.chain import Chain
from hri_tools.robot.model import RobotModel

Array = NDArray[np.float64]

MODES = ("nearest", "sum")


@njit(cache=True)
def repulsion_gain(eta: float, eta_lim: float, k_lo: float) -> float:
    """g(η) = (k_LO/η²)(1/η − 1/η_lim) for 0 < η ≤ η_lim, else 0: the gradient of
    the potential is ∇U = −g ∇η, so −∇U = g J_lᵀ (p_l − p_o)/η."""
    if eta <= 0.0 or eta > eta_lim:
        return 0.0
    return k_lo / (eta * eta) * (1.0 / eta - 1.0 / eta_lim)


def link_potential(eta: ArrayLike, eta_lim: ArrayLike, k_lo: float) -> Array:
    """U = (k_LO/2)(1/η − 1/η_lim)² for η ≤ η_lim, else 0 (Khatib 1986)."""
    eta = np.asarray(eta, dtype=float)
    lim = np.asarray(eta_lim, dtype=float)
    with np.errstate(divide="ignore"):
        u = 0.5 * k_lo * (1.0 / eta - 1.0 / lim) ** 2
    return np.where(eta <= lim, u, 0.0)


@njit(cache=True)
def _segment_ends(frames: np.ndarray, anchors: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Endpoints (K, 2, 3): frames[anchor] applied to each endpoint's offset."""
    K = anchors.shape[0]
    ends = np.empty((K, 2, 3))
    for k in range(K):
        for e in range(2):
            F = frames[anchors[k, e]]
            for r in range(3):
                ends[k, e, r] = (F[r, 0] * offsets[k, e, 0] + F[r, 1] * offsets[k, e, 1]
                                 + F[r, 2] * offsets[k, e, 2] + F[r, 3])
    return ends


@njit(cache=True)
def _add_force(wrench: np.ndarray, k: int, g: float, lx: float, ly: float, lz: float,
               ex: float, ey: float, ez: float) -> None:
    """wrench[k] += [f; p_l × f] with f = g (ex, ey, ez)."""
    fx, fy, fz = g * ex, g * ey, g * ez
    wrench[k, 0] += fx
    wrench[k, 1] += fy
    wrench[k, 2] += fz
    wrench[k, 3] += ly * fz - lz * fy
    wrench[k, 4] += lz * fx - lx * fz
    wrench[k, 5] += lx * fy - ly * fx


@njit(cache=True)
def _link_field(ends: np.ndarray, pts: np.ndarray, eta_lim: np.ndarray, k_lo: float,
                nearest_only: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per segment: closest points by (3.44)-(3.45) with λ clamped to [0, 1],
    η (3.46), the nearest point's index, η and closest point, and the wrench
    Σ g(η) [d̂; p_l × d̂] at the base origin, d̂ = (p_l − p_o)/η, over the
    nearest point (or every point within η_lim). ``pts`` is (3, N)."""
    K = ends.shape[0]
    N = pts.shape[1]
    wrench = np.zeros((K, 6))
    eta_min = np.full(K, np.inf)
    idx = np.full(K, -1, dtype=np.int64)
    closest = np.zeros((K, 3))
    e2 = np.empty(N)
    lam_all = np.empty(N)
    X, Y, Z = pts[0], pts[1], pts[2]
    for k in range(K):
        x1, y1, z1 = ends[k, 0, 0], ends[k, 0, 1], ends[k, 0, 2]
        dx = ends[k, 1, 0] - x1
        dy = ends[k, 1, 1] - y1
        dz = ends[k, 1, 2] - z1
        dd = dx * dx + dy * dy + dz * dz
        inv = 1.0 / dd if dd > 0.0 else 0.0
        for j in range(N):
            ox = X[j] - x1
            oy = Y[j] - y1
            oz = Z[j] - z1
            lam = min(1.0, max(0.0, (ox * dx + oy * dy + oz * dz) * inv))  # (3.45)
            ex = ox - lam * dx  # p_o − p_l, p_l from (3.44)
            ey = oy - lam * dy
            ez = oz - lam * dz
            e2[j] = ex * ex + ey * ey + ez * ez
            lam_all[j] = lam
        if N == 0:
            continue
        best = 0
        for j in range(1, N):
            if e2[j] < e2[best]:
                best = j
        idx[k] = best
        eta_min[k] = math.sqrt(e2[best])  # (3.46)
        closest[k, 0] = x1 + lam_all[best] * dx
        closest[k, 1] = y1 + lam_all[best] * dy
        closest[k, 2] = z1 + lam_all[best] * dz
        lo, hi = (best, best + 1) if nearest_only else (0, N)
        for j in range(lo, hi):
            eta = math.sqrt(e2[j])
            g = repulsion_gain(eta, eta_lim[k], k_lo)
            if g == 0.0:
                continue
            lx = x1 + lam_all[j] * dx
            ly = y1 + lam_all[j] * dy
            lz = z1 + lam_all[j] * dz
            g /= eta
            _add_force(wrench, k, g, lx, ly, lz, lx - X[j], ly - Y[j], lz - Z[j])
    return wrench, eta_min, idx, closest


@njit(cache=True)
def _sigma(J0: np.ndarray, wrench: np.ndarray, n_active: np.ndarray) -> np.ndarray:
    """σ_i = J_0[:, i] · Σ_{k moved by joint i} wrench_k."""
    n = J0.shape[1]
    sigma = np.zeros(n)
    for k in range(wrench.shape[0]):
        for i in range(n_active[k]):
            s = 0.0
            for r in range(6):
                s += J0[r, i] * wrench[k, r]
            sigma[i] += s
    return sigma


@dataclass(frozen=True)
class LinkRepulsion:
    """Result of :meth:`LinkSegments.repulsion`: σ (n,), per segment the minimum
    distance η (inf without points), the nearest point's index (−1) and the
    closest point on the segment (K, 3), and whether any link is within η_lim."""

    sigma: Array
    eta: Array
    nearest: NDArray[np.int64]
    closest: Array
    active: bool


def _carrier(model: RobotModel, chain: Chain, link: str, commanded: set[str]) -> str | None:
    """The chain link that carries ``link`` through joints no chain commands, or None."""
    by_child = {j.child: j for j in model.description.joints}
    at = link
    while at not in chain.link_names:
        j = by_child.get(at)
        if j is None or (j.movable and j.name in commanded):
            return None
        at = j.parent
    return at


def held_segments(model: RobotModel, chain: Chain, table: Mapping[str, Segment],
                  q: ArrayLike) -> dict[str, Segment]:
    """``table`` with each segment on a link that ``chain`` carries through joints no
    configured chain commands (a gripper's fingers, held where they are) re-expressed,
    at ``q`` (every movable joint of ``model``, rad or m), in the frame of the chain
    link that carries it, so that the link repulsion acts on it too; the other
    segments (on the chain, or moved by another chain's joints) as they are."""
    commanded = {n for c in model.chain_names for n in model.chain(c).joint_names}
    poses: dict[str, Array] | None = None
    out: dict[str, Segment] = {}
    for name, seg in table.items():
        if seg.link in chain.link_names and seg.end in chain.link_names:
            out[name] = seg
            continue
        a, b = (_carrier(model, chain, ln, commanded) for ln in (seg.link, seg.end))
        if a is None or b is None:
            out[name] = seg
            continue
        poses = poses if poses is not None else model.link_poses(model.check_q(q))
        ends = []
        for carrier, link, point in ((a, seg.link, seg.offset), (b, seg.end, seg.end_offset)):
            T = np.linalg.solve(poses[carrier], poses[link])  # link in carrier's frame
            ends.append((T[:3, :3] @ np.asarray(point, dtype=float) + T[:3, 3]).tolist())
        out[name] = Segment(a, b, seg.radius, ends[0], ends[1])
    return out


class LinkSegments:
    """The bounding segments of a chain's links, their η_lim, and σ (method spec §3.1).

    Segments are taken from the robot's segments table; those whose link is not
    part of the chain, or is moved by no chain joint (the pedestal), are left
    out, since σ cannot move them.
    """

    def __init__(self, chain: Chain, table: Mapping[str, Segment], eta_lim: float,
                 k_lo: float, mode: str = "nearest") -> None:
        if mode not in MODES:
            raise ControlInputError(f"link repulsion: mode {mode!r} is not one of "
                                    f"{', '.join(MODES)}")
        self.chain = chain
        self.k_lo = float(k_lo)
        self.mode = mode
        names, anchors, offsets, radii = [], [], [], []
        for name, seg in table.items():
            if seg.link not in chain.link_names or seg.end not in chain.link_names:
                continue
            a, b = chain.link(seg.link), chain.link(seg.end)
            if a.anchor < 0:
                continue
            names.append(name)
            anchors.append((a.anchor, b.anchor))
            offsets.append((a.offset[:3, :3] @ np.asarray(seg.offset, dtype=float)
                            + a.offset[:3, 3],
                            b.offset[:3, :3] @ np.asarray(seg.end_offset, dtype=float)
                            + b.offset[:3, 3]))
            radii.append(seg.radius)
        if not names:
            raise ControlInputError(f"link repulsion: no segment of the table lies on chain "
                                    f"{chain.name}")
        self.names: tuple[str, ...] = tuple(names)
        self.links: tuple[str, ...] = tuple(table[n].link for n in names)
        self.anchors = np.array(anchors, dtype=np.int64)  # (K, 2)
        self.offsets = np.ascontiguousarray(offsets, dtype=float)  # (K, 2, 3)
        self.radii = np.array(radii)
        self.eta_lim = float(eta_lim) + self.radii
        self.n_active = np.array([chain.n_active(ln) for ln in self.links], dtype=np.int64)

    def ends(self, frames: Array) -> Array:
        """Segment endpoints (K, 2, 3) in the base frame from the chain's joint frames."""
        return _segment_ends(frames, self.anchors, self.offsets)

    def repulsion_t(self, q: Array, points_t: Array, frames: Array) -> LinkRepulsion:
        """:meth:`repulsion` for points as a C-contiguous (3, N) array and known frames."""
        ends = _segment_ends(frames, self.anchors, self.offsets)
        wrench, eta, idx, closest = _link_field(ends, points_t, self.eta_lim, self.k_lo,
                                                self.mode == "nearest")
        active = bool(np.any(eta <= self.eta_lim))
        if not active:
            return LinkRepulsion(np.zeros(self.chain.n), eta, idx, closest, False)
        J0 = self.chain.jacobian_at(q, self.chain.tip, np.zeros(3), frames)
        return LinkRepulsion(_sigma(J0, wrench, self.n_active), eta, idx, closest, True)

    def repulsion(self, q: ArrayLike, points: ArrayLike,
                  frames: Array | None = None) -> LinkRepulsion:
        """σ = −Σ ∇U over the links at joint angles ``q``, obstacle points (N, 3)."""
        q = self.chain.check_q(q)
        if frames is None:
            frames = self.chain.frames(q)
        P = np.asarray(points, dtype=float).reshape(-1, 3)
        return self.repulsion_t(q, np.ascontiguousarray(P.T), frames)

    def potential(self, q: ArrayLike, points: ArrayLike) -> float:
        """Total potential Σ U over the links (nearest point or every point, as
        ``mode``), by :func:`hri_tools.geometry.segment.closest_point_on_segment`:
        σ = −∂/∂θ of this, for finite-difference checks."""
        ends = self.ends(self.chain.frames(q))
        P = np.asarray(points, dtype=float).reshape(-1, 3)
        total = 0.0
        for k in range(len(self.names)):
            _, eta = closest_point_on_segment(ends[k, 0], ends[k, 1], P)
            if self.mode == "nearest" and len(eta):
                eta = eta[np.argmin(eta)][None]
            total += float(np.sum(link_potential(eta, self.eta_lim[k], self.k_lo)))
        return total
