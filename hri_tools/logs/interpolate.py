"""Joint states at an image's stamp: linear interpolation in joint space, with a tolerance.

A frame at stamp t is *matched* when there is a joint sample at or before t no
more than ``tolerance`` earlier **and** one at or after t no more than
``tolerance`` later; then q(t) = q₀ + (t − t₀)/(t₁ − t₀) (q₁ − q₀) (a sample
exactly at t is used as is). Otherwise it is reported unmatched with the
reason: never extrapolated, never matched to a far sample.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hri_tools.logs.errors import LogTopicError

DEFAULT_TOLERANCE_NS = 20_000_000
PRUNE_MARGIN_NS = 5_000_000_000


@dataclass(frozen=True)
class JointMatch:
    """The joint state at one stamp: ``position`` (and ``velocity``) when ``matched``."""

    stamp_ns: int
    matched: bool
    position: np.ndarray | None
    velocity: np.ndarray | None
    before_ns: int | None
    after_ns: int | None
    reason: str = ""


def lerp(t: int, t0: int, t1: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Linear interpolation a + (t − t0)/(t1 − t0) (b − a) (a when t1 = t0)."""
    if t1 == t0:
        return a.copy()
    w = (t - t0) / (t1 - t0)
    return a + w * (b - a)


def match(stamps: Sequence[int], positions: Sequence[np.ndarray],
          velocities: Sequence[np.ndarray] | None, t: int,
          tolerance_ns: int = DEFAULT_TOLERANCE_NS) -> JointMatch:
    """The joint state at stamp ``t`` from samples sorted by stamp (see module doc)."""
    i = bisect.bisect_right(stamps, t) - 1  # last sample with stamp <= t
    before = stamps[i] if i >= 0 else None
    if before is not None and before == t:
        v = None if velocities is None else velocities[i].copy()
        return JointMatch(t, True, positions[i].copy(), v, before, before)
    after = stamps[i + 1] if i + 1 < len(stamps) else None
    tol_ms = tolerance_ns / 1e6
    if before is None or t - before > tolerance_ns:
        gap = "none" if before is None else f"{(t - before) / 1e6:.1f} ms"
        return JointMatch(t, False, None, None, before, after,
                          f"no joint state within {tol_ms:g} ms before (nearest: {gap})")
    if after is None or after - t > tolerance_ns:
        gap = "none" if after is None else f"{(after - t) / 1e6:.1f} ms"
        return JointMatch(t, False, None, None, before, after,
                          f"no joint state within {tol_ms:g} ms after (nearest: {gap})")
    q = lerp(t, before, after, positions[i], positions[i + 1])
    v = None if velocities is None else lerp(t, before, after, velocities[i], velocities[i + 1])
    return JointMatch(t, True, q, v, before, after)


@dataclass
class JointTrajectory:
    """Every joint state of a topic: stamps (N,) ns, positions (N, n), velocities or None."""

    topic: str
    names: tuple[str, ...]
    stamps_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray | None

    def __len__(self) -> int:
        return len(self.stamps_ns)

    def at(self, t_ns: int, tolerance_ns: int = DEFAULT_TOLERANCE_NS) -> JointMatch:
        """The joint state at ``t_ns`` (module doc); only the samples around ``t_ns``
        (the last at or before it and the next) take part in the match."""
        t = int(t_ns)
        i = int(np.searchsorted(self.stamps_ns, t, side="right")) - 1
        lo, hi = max(i, 0), min(i + 2, len(self.stamps_ns))
        return match(self.stamps_ns[lo:hi].tolist(), self.position[lo:hi],
                     None if self.velocity is None else self.velocity[lo:hi], t,
                     tolerance_ns)

    def at_many(self, t_ns: np.ndarray, tolerance_ns: int = DEFAULT_TOLERANCE_NS
                ) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`at`: (M, n) positions (NaN rows when unmatched), matched (M,)."""
        t = np.asarray(t_ns, dtype=np.int64)
        s = self.stamps_ns
        n = self.position.shape[1] if self.position.ndim == 2 else 0
        out = np.full((len(t), n), np.nan)
        if len(s) == 0:
            return out, np.zeros(len(t), bool)
        i = np.searchsorted(s, t, side="right") - 1
        exact = (i >= 0) & (s[np.clip(i, 0, None)] == t)
        j = i + 1
        ok_before = (i >= 0) & (t - s[np.clip(i, 0, None)] <= tolerance_ns)
        ok_after = (j < len(s)) & (s[np.clip(j, None, len(s) - 1)] - t <= tolerance_ns)
        ok = exact | (ok_before & ok_after)
        ie = i[exact]
        out[exact] = self.position[ie]
        sel = ok & ~exact
        i0, i1 = i[sel], j[sel]
        w = ((t[sel] - s[i0]) / (s[i1] - s[i0]))[:, None]
        out[sel] = self.position[i0] + w * (self.position[i1] - self.position[i0])
        return out, ok


class JointStream:
    """Joint samples arriving in log-time order, for matching frames in one pass.

    A frame at stamp t can be matched once a sample stamped at or after t has
    arrived (:meth:`ready`), because stamps are checked to never go backwards.
    Samples more than ``tolerance`` older than every frame still to come are dropped.
    """

    def __init__(self, topic: str, tolerance_ns: int = DEFAULT_TOLERANCE_NS) -> None:
        self.topic = topic
        self.tolerance_ns = int(tolerance_ns)
        self.names: tuple[str, ...] | None = None
        self._order: dict[tuple[str, ...], np.ndarray | None] = {}
        self.stamps: list[int] = []
        self.positions: list[np.ndarray] = []
        self.velocities: list[np.ndarray] | None = []
        self.finished = False

    def add(self, stamp_ns: int, names: tuple[str, ...], position: np.ndarray,
            velocity: np.ndarray) -> None:
        """Append one sample; raise :class:`LogTopicError` on bad names or stamps."""
        if self.names is None:
            self.names = names
            self._order[names] = None
        perm = self._order.get(names, False)
        if perm is False:
            if sorted(names) != sorted(self.names) or len(set(names)) != len(names):
                raise LogTopicError(f"{self.topic}: joint names change at stamp {stamp_ns} "
                                    f"ns ({len(names)} names, first message had "
                                    f"{len(self.names)})")
            perm = np.array([names.index(n) for n in self.names])
            self._order[names] = perm
        n = len(self.names)
        if position.shape != (n,):
            raise LogTopicError(f"{self.topic}: {position.size} positions for {n} names at "
                                f"stamp {stamp_ns} ns")
        if perm is not None:
            position = position[perm]
            velocity = velocity[perm] if velocity.size == n else velocity
        if self.stamps and stamp_ns < self.stamps[-1]:
            raise LogTopicError(f"{self.topic}: joint state stamps go backwards at {stamp_ns} "
                                f"ns (after {self.stamps[-1]} ns); `hri doctor` lists them")
        self.stamps.append(stamp_ns)
        self.positions.append(position)
        if self.velocities is not None:
            if velocity.shape == (n,):
                self.velocities.append(velocity)
            else:
                self.velocities = None  # some sample has no velocity: report none

    def add_block(self, stamps_ns: np.ndarray, names: tuple[str, ...], position: np.ndarray,
                  velocity: np.ndarray | None) -> None:
        """Append many samples of one name list at once (:func:`joint_block.decode_block`);
        the same checks as :meth:`add`."""
        if len(stamps_ns) == 0:
            return
        if self.names is None:
            self.names = names
            self._order[names] = None
        perm = self._order.get(names, False)
        if perm is False:
            self.add(int(stamps_ns[0]), names, position[0],
                     velocity[0] if velocity is not None else np.zeros(0))
            self.add_block(stamps_ns[1:], names, position[1:],
                           None if velocity is None else velocity[1:])
            return
        if perm is not None:
            position = position[:, perm]
            velocity = None if velocity is None else velocity[:, perm]
        stamps = stamps_ns.tolist()
        prev = self.stamps[-1] if self.stamps else stamps[0]
        back = np.flatnonzero(np.diff(np.r_[prev, stamps_ns]) < 0)
        if len(back):
            i = int(back[0])
            before = prev if i == 0 else stamps[i - 1]
            raise LogTopicError(f"{self.topic}: joint state stamps go backwards at {stamps[i]} "
                                f"ns (after {before} ns); `hri doctor` lists them")
        self.stamps.extend(stamps)
        self.positions.extend(position)
        if self.velocities is not None:
            if velocity is None:
                self.velocities = None
            else:
                self.velocities.extend(velocity)

    def ready(self, t_ns: int) -> bool:
        """True once the match at ``t_ns`` can no longer change."""
        return self.finished or (bool(self.stamps) and self.stamps[-1] >= t_ns)

    def match(self, t_ns: int) -> JointMatch:
        """The joint state at ``t_ns`` from the samples so far."""
        return match(self.stamps, self.positions, self.velocities, t_ns, self.tolerance_ns)

    def prune(self, t_ns: int) -> None:
        """Forget samples older than ``t_ns`` − tolerance − 5 s (a frame stamped that far
        back after a later one would be a broken log; it would then be unmatched)."""
        i = bisect.bisect_right(self.stamps, t_ns - self.tolerance_ns - PRUNE_MARGIN_NS) - 2
        if i > 64:
            del self.stamps[:i]
            del self.positions[:i]
            if self.velocities is not None:
                del self.velocities[:i]
