"""The closed loop shared by the offline replay and the closed-loop recording.

Each camera frame becomes the obstacle cloud (:mod:`perception`), held until the
next frame; every plant period the controller (3.28) turns the chain's joint
angles and the held cloud into u, which the plant integrates (θ̇ = u, (3.1),
through the inner velocity loop of Fig. 3.1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hri_tools.control import Controller
from hri_tools.control.record import RecordLog
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.replay.perception import FrameCloud, Perception

Array = NDArray[np.float64]


@dataclass
class FrameLog:
    """Per processed frame: stamp, obstacle points used, pixels kept and removed."""

    t: list[float] = field(default_factory=list)
    n_points: list[int] = field(default_factory=list)
    kept: list[int] = field(default_factory=list)
    removed: list[int] = field(default_factory=list)
    seconds: list[float] = field(default_factory=list)
    nearest: list[Array] = field(default_factory=list)  # obstacle point nearest the EE


class ClosedLoop:
    """Controller + perception for one chain of the robot."""

    def __init__(self, controller: Controller, perception: Perception,
                 chain_indices: NDArray[np.intp], dt: float) -> None:
        self.controller = controller
        self.perception = perception
        self.idx = chain_indices
        self.dt = dt
        self.chain = controller.chain.name
        self.obstacles: Array = np.zeros((0, 3))
        self.last_cloud: FrameCloud | None = None
        self.records = RecordLog(controller.layout)
        self.frames = FrameLog()

    def see(self, t: float, depth_mm: NDArray[np.uint16], camera: PinholeCamera, T_bd: Array,
            q_logged: Array | None, q_now: Array, with_removed: bool = False) -> FrameCloud:
        """A new camera frame: replace the held obstacle cloud."""
        import time

        t0 = time.perf_counter()
        cloud = self.perception(depth_mm, camera, T_bd, q_logged, q_now, with_removed)
        self.frames.seconds.append(time.perf_counter() - t0)
        self.obstacles = cloud.points
        self.last_cloud = cloud
        self.frames.t.append(t)
        self.frames.n_points.append(len(cloud.points))
        self.frames.kept.append(cloud.kept)
        self.frames.removed.append(cloud.removed)
        p = self.controller.chain.link_pose(q_now[self.idx])[:3, 3]
        if len(cloud.points):
            k = int(np.argmin(np.einsum("ij,ij->i", cloud.points - p, cloud.points - p)))
            self.frames.nearest.append(cloud.points[k].copy())
        else:
            self.frames.nearest.append(np.full(3, np.nan))
        return cloud

    def command(self, t: float, q: Array) -> tuple[str, Array]:
        """One control cycle at time ``t`` and configuration ``q`` (all joints)."""
        u, rec = self.controller.step(q[self.idx], self.obstacles, t, self.dt)
        self.records.append(rec)
        return self.chain, u
