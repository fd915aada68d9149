"""The closed loop shared by the offline replay and the closed-loop recording.

Each camera frame becomes the obstacle cloud (:mod:`perception`), held until the
next frame with its stamp (ḟ_r of Algorithm I measures the obstacle's motion
between frames from it); every plant period the controller (3.28) turns the chain's joint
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
    """Per processed frame: stamp (s), obstacle points used, pixels kept, removed as
    robot and dropped as isolated (:func:`~hri_tools.filtering.obstacles.isolated`)."""

    t: list[float] = field(default_factory=list)
    n_points: list[int] = field(default_factory=list)
    kept: list[int] = field(default_factory=list)
    removed: list[int] = field(default_factory=list)
    isolated: list[int] = field(default_factory=list)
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
        self.frame_t = float("nan")  # the held cloud's stamp (s); NaN before the first frame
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
        self.frame_t = float(t)
        self.last_cloud = cloud
        self.frames.t.append(t)
        self.frames.n_points.append(len(cloud.points))
        self.frames.kept.append(cloud.kept)
        self.frames.removed.append(cloud.removed)
        self.frames.isolated.append(cloud.isolated)
        p = self.controller.chain.link_pose(q_now[self.idx])[:3, 3]
        if len(cloud.points):
            k = int(np.argmin(np.einsum("ij,ij->i", cloud.points - p, cloud.points - p)))
            self.frames.nearest.append(cloud.points[k].copy())
        else:
            self.frames.nearest.append(np.full(3, np.nan))
        return cloud

    @property
    def cloud_t(self) -> float:
        """The stamp (s) of the cloud the next cycle sees: the held frame's (NaN
        before the first frame: no cloud, no obstacle motion)."""
        return self.frame_t

    def command(self, t: float, q: Array) -> tuple[str, Array]:
        """One control cycle at time ``t`` and configuration ``q`` (all joints); ḟ_r
        takes the obstacle's motion between frames from the held cloud's stamp."""
        u, rec = self.controller.step(q[self.idx], self.obstacles, t, self.dt,
                                      self.cloud_t)
        self.records.append(rec)
        return self.chain, u
