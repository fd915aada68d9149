"""Publish a running replay to Foxglove: ``hri replay --view``.

:class:`LiveReplay` is ``replay_log``'s ``on_frame`` callback: after each processed
depth frame it publishes, with the frame's log time (the server's time set to it),
what ``replay.mcap`` holds for one run, on the same topics, types and frames
(:mod:`hri_tools.replay.output`): ``/robot_description`` (the URDF, std_msgs/String)
and ``/tf_static`` (fixed joints; the depth camera when the extrinsics give one pose
for the whole log), sent first and again to every new subscriber, stamped at the
current frame; ``/tf`` (each movable joint's child under its URDF parent, and a
moving camera, e.g. eye-in-hand, under the root at each frame) and ``/joint_states``
of the replayed robot; the cloud the
controller saw (``/replay/obstacles``) and the robot's removed points
(``/replay/removed``), PointCloud2 in the robot's root frame; and the controller's
last cycle, ``hri_msgs/msg/ControlStatus`` on ``/replay/control_status`` (distances,
flags, commands: one per frame here, one per cycle in the file). With ``--compare``
the run's topics and frames carry its prefix (``/avoidance/obstacles``,
``avoidance/base_link`` under ``world``), as in the file. The encoders are
the project's ROS 2 CDR ones (:mod:`hri_tools.logs.cdr_encode`, ``cdr_tf``,
``cdr_series``). With ``wait`` the first frame waits for a client to subscribe (so
that a log the replay refuses fails before anyone connects, and nothing is published
before Foxglove listens); ``waited_s`` says how long.
"""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np

from hri_tools.control.record import stack
from hri_tools.logs import cdr_encode as cdr
from hri_tools.logs import cdr_series as cs
from hri_tools.logs import cdr_tf
from hri_tools.logs import schemas as sch
from hri_tools.logs.robot_tf import moving_transforms, robot_description, robot_frames
from hri_tools.replay.output import WORLD_FRAME, RunTopics, run_topics, status_columns
from hri_tools.replay.run import FrameEvent
from hri_tools.robot import RobotModel
from hri_tools.view.server import ViewServer


class _Cycle(NamedTuple):
    """One cycle as :func:`~hri_tools.replay.output.status_columns` reads a run."""

    records: dict[str, np.ndarray]
    segment_radii: np.ndarray
    truth_t: np.ndarray
    truth_min_robot: np.ndarray
    rho: float
    eta_lim: float


def _bytes(b: cdr.CdrBuffer) -> bytes:
    return b"".join(bytes(p) for p in b.parts)


class LiveReplay:
    """Publishes each :class:`~hri_tools.replay.run.FrameEvent` of a replay of
    ``model`` on ``server`` (see the module docstring): run ``run`` of a ``--compare``
    (its topics and frames prefixed), or the only run (``single``)."""

    def __init__(self, server: ViewServer, model: RobotModel, *, run: str = "replay",
                 single: bool = True, wait: bool = True) -> None:
        self.server = server
        self.model = model
        self.frames = 0
        self.waited_s = 0.0  # wall s the first frame waited for a client
        self._wait = wait
        self.names: RunTopics = run_topics(run, single)
        tp = self.names
        self.root = tp.frame_prefix + model.root

        def ros(topic: str, type_name: str) -> Any:
            return server.channel(topic, message_encoding=sch.MESSAGE_ENCODING,
                                  schema_name=type_name, schema_encoding=sch.SCHEMA_ENCODING,
                                  schema=sch.SCHEMAS[type_name].encode())

        self._channels = {
            "description": ros(sch.ROBOT_DESCRIPTION_TOPIC, sch.STRING),
            "tf_static": ros(sch.TF_STATIC_TOPIC, sch.TF_MESSAGE),
            "tf": ros(sch.TF_TOPIC, sch.TF_MESSAGE),
            "joints": ros(tp.joint_states, sch.JOINT_STATE),
            "obstacles": ros(tp.obstacles, sch.POINT_CLOUD2),
            "removed": ros(tp.removed, sch.POINT_CLOUD2),
            "status": ros(tp.control_status, sch.CONTROL_STATUS)}
        self._urdf = _bytes(cdr.string_message(robot_description(model)))
        frames = robot_frames(model, tp.frame_prefix)
        self._static = frames.static + \
            ([(WORLD_FRAME, self.root, np.eye(4))] if tp.frame_prefix else [])
        self._moving = frames.moving
        self._joints = cs.joint_state_layout(model.joint_names, velocity=False)
        self._status: cs.SeriesLayout | None = None
        self._camera = tp.frame_prefix + sch.DEPTH_FRAME
        self._latched: list[tuple[Any, bytes]] = []

    @property
    def topics(self) -> tuple[str, ...]:
        """The topics published."""
        tp = self.names
        return (sch.ROBOT_DESCRIPTION_TOPIC, sch.TF_STATIC_TOPIC, sch.TF_TOPIC,
                tp.joint_states, tp.obstacles, tp.removed, tp.control_status)

    def _send_latched(self, t_ns: int, event: FrameEvent) -> None:
        """The URDF and the static TF (fixed joints; the camera at ``event.T_bd`` when
        it is fixed, as replay.mcap has it): at the first frame and to new subscribers
        of either, with log time ``t_ns`` (the current frame)."""
        new = self.server.new_subscriptions()
        first = not self._latched
        if first:
            edges = list(self._static)
            if event.camera_fixed:
                edges.append((self.root, self._camera, np.array(event.T_bd, dtype=float)))
            static = bytes(cdr_tf.tf_message([t_ns] * len(edges), edges))
            self._latched = [(self._channels["description"], self._urdf),
                             (self._channels["tf_static"], static)]
        if first or new & set(sch.LATCHED_TOPICS):
            for channel, data in self._latched:
                channel.log(data, log_time=t_ns)

    def status_message(self, event: FrameEvent) -> tuple[int, bytes] | None:
        """(stamp ns, ``ControlStatus`` bytes) of the event's cycle, as replay.mcap has it."""
        rec = event.record
        if rec is None:
            return None
        if self._status is None:
            self._status = cs.control_status_layout(
                self.root, self.model.chain(event.chain).joint_names,
                event.segment_names)
        truth = np.array([event.truth_min_robot], dtype=float)
        cycle = _Cycle(stack([rec]), np.asarray(event.segment_radii, dtype=float),
                       np.array([rec.t]) if np.isfinite(truth[0]) else np.zeros(0),
                       truth if np.isfinite(truth[0]) else np.zeros(0), event.rho,
                       event.eta_lim)
        t_ns = round(rec.t * 1e9)
        return t_ns, bytes(self._status.encode(np.array([t_ns]), status_columns(cycle))[0])

    def __call__(self, event: FrameEvent) -> None:
        """Publish one frame (log time: the frame's stamp)."""
        if self._wait:
            t0 = time.monotonic()
            self.server.wait_for_subscriber()
            self.waited_s, self._wait = time.monotonic() - t0, False
        t_ns = round(event.t * 1e9)
        ch = self._channels
        self._send_latched(t_ns, event)
        self.server.broadcast_time(t_ns)
        status = self.status_message(event)
        if status is not None:
            ch["status"].log(status[1], log_time=status[0])
        q = np.asarray(event.q, dtype=float)
        edges: list[tuple[str, str, np.ndarray]] = []
        if self._moving:
            T = moving_transforms(self.model, q[None])[0]
            edges = [(p, c, T[i]) for i, (p, c) in enumerate(self._moving)]
        if not event.camera_fixed:  # a moving camera is on /tf, never on /tf_static
            edges.append((self.root, self._camera, np.array(event.T_bd, dtype=float)))
        if edges:
            ch["tf"].log(bytes(cdr_tf.tf_message([t_ns] * len(edges), edges)), log_time=t_ns)
        ch["joints"].log(bytes(self._joints.encode(np.array([t_ns]), {"position": q[None]})[0]),
                         log_time=t_ns)
        for name, points in (("obstacles", event.obstacles), ("removed", event.removed)):
            if points is None:
                continue
            data = np.ascontiguousarray(np.asarray(points).reshape(-1, 3), dtype="<f4")
            ch[name].log(_bytes(cdr.point_cloud2(t_ns, self.root, ("x", "y", "z"), data,
                                                 bool(np.all(np.isfinite(data))))),
                         log_time=t_ns)
        self.frames += 1
