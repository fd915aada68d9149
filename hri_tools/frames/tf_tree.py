"""The TF tree of a log, and the chain from a robot link to a camera frame through it.

``/tf_static`` is latched: every message counts, the latest transform of an edge
wins. ``/tf`` is a time series per edge (parent, child); at a frame's stamp
between two samples the edge is interpolated (translation linearly, rotation by
slerp) when the two are at most :meth:`EdgeSeries.max_gap_ns` apart (the larger of
the tolerance and twice the edge's median sample period: a 10 Hz edge works with a
20 ms tolerance, a dropout does not); a stamp within the tolerance before the first
or after the last sample takes that end sample as it is. Otherwise no pose, with the
reason: never extrapolated, never the nearest silently. An edge on both
``/tf_static`` and ``/tf`` (in either direction) is refused.

Edges between two links of the robot model are ignored: the robot's links are
placed by its FK at the frame's joint state (a robot_state_publisher ``/tf``
says the same, later and coarser). A chain therefore runs from one robot link
(the root, or the link a camera is mounted on) through non-robot frames to the
camera frame; frames above the root (``world``) take part like any other.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from hri_tools.frames.errors import FramesError
from hri_tools.geometry import quaternion
from hri_tools.geometry.transforms import invert

Array = NDArray[np.float64]


def slerp(q0: Array, q1: Array, w: float) -> Array:
    """Spherical linear interpolation of unit quaternions (w, x, y, z) at w ∈ [0, 1],
    along the shorter arc: q0 sin((1−w)Ω)/sin Ω + q1 sin(wΩ)/sin Ω, cos Ω = |q0·q1|."""
    d = float(np.dot(q0, q1))
    if d < 0.0:
        q1, d = -q1, -d
    if d > 1.0 - 1e-12:
        q = q0 + w * (q1 - q0)
        return q / np.linalg.norm(q)
    om = np.arccos(min(d, 1.0))
    s = np.sin(om)
    return (np.sin((1.0 - w) * om) * q0 + np.sin(w * om) * q1) / s


class PoseAt(NamedTuple):
    """A pose at a stamp (4×4), or None with the reason."""

    T: Array | None
    reason: str


@dataclass(frozen=True)
class EdgeSeries:
    """The samples of one ``/tf`` edge: pose of ``child`` in ``parent`` at each stamp
    (ns, sorted): translations (N, 3) m and unit quaternions (N, 4) (w, x, y, z)."""

    parent: str
    child: str
    stamps_ns: NDArray[np.int64]
    p: Array
    q: Array

    def _pose(self, i: int) -> Array:
        T = np.eye(4)
        T[:3, :3] = quaternion.to_matrix(self.q[i])
        T[:3, 3] = self.p[i]
        return T

    @cached_property
    def median_period_ns(self) -> int:
        """The median interval between consecutive samples (ns; 0 with one sample)."""
        if len(self.stamps_ns) < 2:
            return 0
        return int(np.median(np.diff(self.stamps_ns)))

    def max_gap_ns(self, tolerance_ns: int) -> int:
        """The widest interval (ns) between two samples that a stamp is interpolated
        across: max(``tolerance_ns``, 2 × :attr:`median_period_ns`)."""
        return max(tolerance_ns, 2 * self.median_period_ns)

    def at(self, t_ns: int, tolerance_ns: int) -> PoseAt:
        """The pose at ``t_ns``: interpolated between the two samples around it when they
        are at most :meth:`max_gap_ns` apart; before the first or after the last
        sample by at most ``tolerance_ns``, that sample (module doc)."""
        s = self.stamps_ns
        edge = f"/tf {self.parent} → {self.child}"
        tol_ms = tolerance_ns / 1e6
        i = int(np.searchsorted(s, t_ns, side="right")) - 1
        if i >= 0 and int(s[i]) == t_ns:
            return PoseAt(self._pose(i), "")
        if i < 0:
            gap = int(s[0]) - t_ns
            if gap <= tolerance_ns:
                return PoseAt(self._pose(0), "")
            return PoseAt(None, f"{edge}: stamp {gap / 1e6:.1f} ms before its first sample "
                                f"(tolerance {tol_ms:g} ms)")
        if i == len(s) - 1:
            gap = t_ns - int(s[i])
            if gap <= tolerance_ns:
                return PoseAt(self._pose(i), "")
            return PoseAt(None, f"{edge}: stamp {gap / 1e6:.1f} ms after its last sample "
                                f"(tolerance {tol_ms:g} ms)")
        t0, t1 = int(s[i]), int(s[i + 1])
        widest = self.max_gap_ns(tolerance_ns)
        if t1 - t0 > widest:
            return PoseAt(None, f"{edge}: stamp in a gap of {(t1 - t0) / 1e6:.1f} ms between "
                                f"samples (at most {widest / 1e6:g} ms is interpolated: "
                                f"the tolerance or twice the median period)")
        w = (t_ns - t0) / (t1 - t0)
        T = np.eye(4)
        T[:3, :3] = quaternion.to_matrix(slerp(self.q[i], self.q[i + 1], w))
        T[:3, 3] = self.p[i] + w * (self.p[i + 1] - self.p[i])
        return PoseAt(T, "")


def edge_series(parent: str, child: str, samples: Iterable[tuple[int, Array]]) -> EdgeSeries:
    """An :class:`EdgeSeries` from (stamp ns, 4×4 pose) samples in any order (sorted by
    stamp, stable; quaternions made sign-continuous)."""
    items = sorted(samples, key=lambda s: s[0])
    stamps = np.array([t for t, _ in items], dtype=np.int64)
    Ts = np.array([T for _, T in items], dtype=float).reshape(-1, 4, 4)
    q = quaternion.from_matrices(Ts[:, :3, :3]).reshape(-1, 4)
    for k in range(1, len(q)):
        if np.dot(q[k - 1], q[k]) < 0:
            q[k] = -q[k]
    return EdgeSeries(parent, child, stamps, Ts[:, :3, 3].copy(), q)


class _Step(NamedTuple):
    T: Array | None  # a constant pose (consecutive static edges composed)
    series: EdgeSeries | None
    inverse: bool  # the series is traversed child → parent


@dataclass(frozen=True)
class Chain:
    """Pose of ``frame`` in the robot link ``link``: the product of ``steps`` (constant
    poses and ``/tf`` edges); ``path`` names every frame from ``link`` to ``frame``."""

    link: str
    frame: str
    path: tuple[str, ...]
    steps: tuple[_Step, ...]

    @cached_property
    def constant(self) -> Array | None:
        """The pose when no step changes in time (computed once), else None."""
        if all(s.series is None for s in self.steps):
            T = np.eye(4)
            for s in self.steps:
                assert s.T is not None
                T = T @ s.T
            return T
        return None

    @property
    def dynamic(self) -> tuple[str, ...]:
        """The ``/tf`` edges of the chain, as "parent → child"."""
        return tuple(f"{s.series.parent} → {s.series.child}" for s in self.steps
                     if s.series is not None)

    def at(self, t_ns: int, tolerance_ns: int) -> PoseAt:
        """The pose of ``frame`` in ``link`` at ``t_ns`` (each ``/tf`` edge interpolated)."""
        T = np.eye(4)
        for s in self.steps:
            if s.series is None:
                assert s.T is not None
                T = T @ s.T
                continue
            e = s.series.at(t_ns, tolerance_ns)
            if e.T is None:
                return e
            T = T @ (invert(e.T) if s.inverse else e.T)
        return PoseAt(T, "")


def shared_edge(static: Iterable[tuple[str, str]],
                dynamic: Iterable[tuple[str, str]]) -> tuple[str, str] | None:
    """The first (sorted) ``/tf`` edge (parent, child) whose pair of frames is also on
    ``/tf_static``, in either direction; None when there is none."""
    pairs = {frozenset(e) for e in static}
    return next((e for e in sorted(dynamic) if frozenset(e) in pairs), None)


class TfTree:
    """Static poses and ``/tf`` series per (parent, child) edge."""

    def __init__(self, static: Mapping[tuple[str, str], Array],
                 dynamic: Mapping[tuple[str, str], EdgeSeries] | None = None) -> None:
        self.static = dict(static)
        self.dynamic = dict(dynamic or {})
        both = shared_edge(self.static, self.dynamic)
        if both is not None:
            raise FramesError(f"TF edge {both[0]} → {both[1]} is on both /tf_static and /tf: "
                              "which one holds is ambiguous", topic="/tf", frame=both[1])

    @property
    def frames(self) -> tuple[str, ...]:
        """Every frame named by an edge, sorted."""
        names = {f for e in (*self.static, *self.dynamic) for f in e}
        return tuple(sorted(names))

    def chain(self, frame: str, robot_links: Iterable[str]) -> Chain | None:
        """The shortest chain from a robot link to ``frame``, over edges that are not
        between two robot links (module doc); None when ``frame`` is not linked to the
        robot. ``frame`` itself a robot link: an empty chain."""
        links = set(robot_links)
        if frame in links:
            return Chain(frame, frame, (frame,), ())
        adj: dict[str, list[tuple[str, Array | None, EdgeSeries | None, bool]]] = {}
        for (p, c), T in self.static.items():
            if p in links and c in links:
                continue
            adj.setdefault(p, []).append((c, T, None, False))
            adj.setdefault(c, []).append((p, invert(T), None, True))
        for (p, c), ser in self.dynamic.items():
            if p in links and c in links:
                continue
            adj.setdefault(p, []).append((c, None, ser, False))
            adj.setdefault(c, []).append((p, None, ser, True))
        # breadth-first from the camera frame; each edge stored as the pose of the node
        # nearer the camera in the node farther from it (we walk towards the robot)
        back: dict[str, tuple[str, Array | None, EdgeSeries | None, bool]] = {}
        seen = {frame}
        queue = deque([frame])
        hit = None
        while queue and hit is None:
            f = queue.popleft()
            for g, T, ser, inv in adj.get(f, []):
                if g in seen:
                    continue
                seen.add(g)
                # the edge f → g as stored gives pose of g in f (or its inverse); we need
                # the pose of f in g: invert it
                back[g] = (f, None if T is None else invert(T), ser, not inv)
                if g in links:
                    hit = g
                    break
                queue.append(g)
        if hit is None:
            return None
        path = [hit]
        raw: list[_Step] = []
        node = hit
        while node != frame:
            prev, T, ser, inv = back[node]
            raw.append(_Step(T, ser, inv))
            path.append(prev)
            node = prev
        steps: list[_Step] = []
        for s in raw:  # compose consecutive constant poses once
            if s.series is None and steps and steps[-1].series is None:
                assert s.T is not None and steps[-1].T is not None
                steps[-1] = _Step(steps[-1].T @ s.T, None, False)
            else:
                steps.append(s)
        return Chain(hit, frame, tuple(path), tuple(steps))
