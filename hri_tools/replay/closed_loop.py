"""Closed-loop recording: the controller in the loop, seeing the world only
through the synthetic Kinect and the robot filter, as in the experiments (§4.4).

The recording logs ``/joint_states`` every plant period, so that a replay with
the same configuration removes the robot at exactly the recorded angles and
reproduces the recorded trajectory.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hri_tools.config import Config
from hri_tools.control import Controller
from hri_tools.geometry import quaternion
from hri_tools.logs.cdr_encode import pose_values
from hri_tools.replay import tasks
from hri_tools.replay.loop import ClosedLoop
from hri_tools.replay.perception import Perception
from hri_tools.robot import load_robot
from hri_tools.sim.kinect import KinectFrame
from hri_tools.sim.record import RecordResult, record
from hri_tools.sim.scenarios import Scenario
from hri_tools.sim.scene import Scene

Array = NDArray[np.float64]


class _Commander:
    def __init__(self, loop: ClosedLoop, T_bd: Array) -> None:
        self.loop = loop
        self.T_bd = T_bd

    def command(self, t: float, q: Array) -> tuple[str, Array]:
        return self.loop.command(t, q)

    def on_frame(self, t_ns: int, frame: KinectFrame, scene: Scene, q_logged: Array) -> None:
        self.loop.see(t_ns / 1e9, frame.depth_mm, scene.kinect.depth_camera, self.T_bd,
                      q_logged, scene.plant.q())


def transform_round_trip(T: Array) -> Array:
    """T as it reads back from a log: translation + unit quaternion (B.3), (B.5)-(B.6)."""
    x, y, z, qx, qy, qz, qw = pose_values(T)
    out = np.eye(4)
    out[:3, :3] = quaternion.to_matrix(quaternion.normalize([qw, qx, qy, qz]))
    out[:3, 3] = (x, y, z)
    return out


def seen_extrinsics(scene: Scene) -> Array:
    """T_bd as a replay will read it back from the log's /tf_static: T_bc T_cd, each
    through the message's translation + quaternion (4.10)-(4.11)."""
    k = scene.kinect
    return transform_round_trip(k.T_bc) @ transform_round_trip(k.T_cd)


def record_closed_loop(scenario: Scenario | str, out: str | Path, *,
                       config: Config | None = None, method: str | None = None,
                       remove_at: str = "both", avoidance: bool = True,
                       **kwargs: object) -> tuple[RecordResult, ClosedLoop]:
    """Record ``scenario`` with the controller in the loop; keyword arguments go to
    :func:`hri_tools.sim.record.record` (duration, resolution, seed, rgb, progress,
    labels, noise, dynamics: the closed-form inner loop by default)."""
    cfg = config if config is not None else Config()
    holder: dict[str, ClosedLoop] = {}

    def build(sc: Scenario, scene: Scene, c: Config) -> _Commander:
        model = scene.plant.model
        chain = model.chain(sc.chain)
        q0 = sc.q0_vector(model)
        p0 = chain.link_pose(q0[model.chain_indices(sc.chain)])[:3, 3]
        task = dict(sc.task)
        cc = dataclasses.replace(c.controller, task=task.get("control", c.controller.task))
        ctl = Controller(chain, c.robot.segments, tasks.reference(task, p0), cc,
                         tasks.terms(task, avoidance))
        perception = Perception(model, c, method, remove_at)
        loop = ClosedLoop(ctl, perception, model.chain_indices(sc.chain), scene.plant.dt)
        holder["loop"] = loop
        return _Commander(loop, seen_extrinsics(scene))

    extra = {"controller": "closed-loop", "avoidance": "true" if avoidance else "false",
             "method": method or cfg.filter.method, "remove_at": remove_at,
             "controller_config": json.dumps(dataclasses.asdict(cfg.controller),
                                             sort_keys=True)}
    load_robot(cfg.robot)  # fail early on a bad robot section
    kwargs.setdefault("dynamics", "analytic")
    result = record(scenario, out, config=cfg, commander=build,
                    joint_rate_hz=cfg.controller.rate_hz, extra_metadata=extra,
                    **kwargs)  # type: ignore[arg-type]
    return result, holder["loop"]


ProgressFn = Callable[[float, float], None]
