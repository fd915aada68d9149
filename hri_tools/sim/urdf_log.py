"""Record a log of any URDF robot: the robot at a configuration (held still or
following a joint trajectory), spheres moving on straight lines, and a depth camera.

For the robot of a configuration whose ``robot.urdf`` is set (a profile written by
``hri robot shapes``; the bundled stand-in without it), rendered by pybullet with
the synthetic Kinect of :mod:`hri_tools.sim.kinect`. Written with
:class:`~hri_tools.logs.LogWriter` in the default topics:

- ``/camera/depth/image_raw`` (16UC1, mm, 0 = no reading) and
  ``/camera/depth/camera_info`` per camera frame, and ``/ground_truth/labels``
  (pybullet's segmentation: 0 background, link index in ``model.links`` + 1,
  1000 + k sphere k; the metadata's ``labels`` names them);
- ``/joint_states`` (every movable joint, URDF order) at ``rate_hz``;
- ``/ground_truth/obstacles`` (the spheres' centres, a ``PoseArray`` in the base
  frame) at ``rate_hz``;
- ``/tf_static`` once: the URDF's root link → ``camera_depth_optical_frame``
  (REP 103); ``/ground_truth/camera_pose`` per frame (the same pose, in the root
  frame).

The base frame is the URDF's root link (``panda_link0`` for the Panda). Stamps are
simulated time from 0 on the plant's 2 ms grid: joint states every
``1/rate_hz`` s, frame k at the first period at or after ``k / camera.rate_hz``
(as :mod:`hri_tools.sim.record`). The same arguments give the same bytes.

For placing a sphere near such a robot (``scripts/own_robot_logs.py``, the tests of
fitted shapes): :func:`random_configuration`, :func:`load_bullet_robot` (the URDF in
its own pybullet client) and :func:`place_sphere` (a given gap from its collision
geometry, by pybullet's closest points).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hri_tools import __version__
from hri_tools.config import Config
from hri_tools.logs import LogWriter, schemas
from hri_tools.robot import URDF_PATH, RobotModel, load_robot
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.kinect import look_at_pose
from hri_tools.sim.obstacles import PointObstacle, WorldSpec
from hri_tools.sim.paths import Path as MotionPath
from hri_tools.sim.scene import Scene

Array = NDArray[np.float64]

#: the ``source`` metadata value of these logs
SOURCE = "urdf_log"
PLANT_DT = 1.0 / 500.0  # s: the stamps' grid (the plant's period)


class UrdfLogError(ScenarioError):
    """A bad argument of :func:`record_urdf_log` (exit 2); ``.field`` names it (``q``,
    ``obstacles[1].radius``, ``camera.rate_hz``, ...)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field


@dataclass(frozen=True)
class SphereObstacle:
    """A sphere whose centre moves on a straight line: ``start + velocity · t``.

    ``start``: centre at t = 0 (m, base frame); ``velocity`` (m/s, base frame);
    ``radius`` (m); ``name`` (default ``sphere_k``, k its index)."""

    start: tuple[float, float, float]
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.05
    name: str = ""

    def position(self, t: float) -> Array:
        """Centre (3,) at time ``t`` (s), base frame (m)."""
        return np.asarray(self.start, dtype=float) + np.asarray(self.velocity, dtype=float) * t


@dataclass(frozen=True)
class CameraSpec:
    """The depth camera: a pinhole at ``position`` looking at ``look_at`` (both m, base
    frame; up = +z), ``resolution`` (width, height) px, frames at ``rate_hz`` (Hz).
    Intrinsics, range and noise model are ``config.sensor``'s (the Kinect v1),
    intrinsics scaled to the resolution; ``noise`` False gives the exact depth
    (rounded to mm), True the Kinect's noise model drawn from the seed."""

    position: tuple[float, float, float] = (1.2, 0.7, 0.9)
    look_at: tuple[float, float, float] = (0.3, 0.0, 0.4)
    resolution: tuple[int, int] = (320, 240)
    rate_hz: float = 30.0
    noise: bool = False

    def pose(self) -> Array:
        """T_bd: the optical frame (4×4) in the base frame."""
        return look_at_pose(self.position, self.look_at)


@dataclass(frozen=True)
class JointTrajectory:
    """Joint positions ``positions`` (T, n; rad or m, every movable joint in URDF
    order) at increasing ``times_s`` (T, s), linear in between, held before the first
    and after the last."""

    times_s: Sequence[float]
    positions: Sequence[Sequence[float]]

    def at(self, t: float) -> tuple[Array, Array]:
        """(θ, θ̇) at ``t`` s: the linear interpolation and its slope (0 outside)."""
        ts = np.asarray(self.times_s, dtype=float)
        qs = np.asarray(self.positions, dtype=float)
        if t <= ts[0] or len(ts) == 1:
            return qs[0].copy(), np.zeros(qs.shape[1])
        if t >= ts[-1]:
            return qs[-1].copy(), np.zeros(qs.shape[1])
        i = int(np.searchsorted(ts, t, side="right")) - 1
        s = (t - ts[i]) / (ts[i + 1] - ts[i])
        return qs[i] + s * (qs[i + 1] - qs[i]), (qs[i + 1] - qs[i]) / (ts[i + 1] - ts[i])


@dataclass(frozen=True)
class UrdfLogResult:
    """What :func:`record_urdf_log` wrote: the file, its size (bytes), the frames and
    joint states written, and the base frame (the URDF's root link)."""

    path: Path
    bytes: int
    frames: int
    joint_states: int
    base_frame: str
    metadata: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class _Line(MotionPath):
    """A :class:`SphereObstacle`'s path."""

    sphere: SphereObstacle
    kind = "line"

    def position(self, t: float) -> Array:
        return self.sphere.position(t)


def _named(obstacles: Sequence[SphereObstacle]) -> list[SphereObstacle]:
    out = [o if o.name else dataclasses.replace(o, name=f"sphere_{k}")
           for k, o in enumerate(obstacles)]
    names = [o.name for o in out]
    if len(set(names)) != len(names):
        raise UrdfLogError("obstacles", f"names must be unique, got {names}")
    for k, o in enumerate(out):
        for label, v in (("start", o.start), ("velocity", o.velocity)):
            a = np.asarray(v, dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise UrdfLogError(f"obstacles[{k}].{label}", "expected 3 finite numbers")
        if not 0 < o.radius <= 2.0:
            raise UrdfLogError(f"obstacles[{k}].radius", f"{o.radius!r} m must be in (0, 2]")
    return out


def point_obstacles(spheres: Sequence[SphereObstacle]) -> list[PointObstacle]:
    """The simulator's obstacles for ``spheres`` (the same bodies the log renders)."""
    return [PointObstacle(s.name, float(s.radius), _Line(s)) for s in _named(spheres)]


def spheres_from_metadata(metadata: dict[str, str]) -> list[SphereObstacle] | None:
    """The spheres a :func:`record_urdf_log` log describes (metadata ``spheres``), or
    None for a log of another source; checked as :func:`record_urdf_log` checks its
    arguments (finite, radius in (0, 2] m, unique names), else :class:`UrdfLogError`
    (``metadata.spheres``): a log that says it is ours but whose spheres cannot be
    read gets no silent replay without them."""
    if metadata.get("source") != SOURCE:
        return None
    text = metadata.get("spheres", "")
    try:
        rows = json.loads(text)
        spheres = [SphereObstacle(tuple(float(v) for v in r["start"]),  # type: ignore[arg-type]
                                  tuple(float(v) for v in r["velocity"]),  # type: ignore[arg-type]
                                  float(r["radius"]), str(r["name"])) for r in rows]
        return _named(spheres)
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise UrdfLogError("metadata.spheres", f"not a list of spheres ({exc})") from None
    except UrdfLogError as exc:
        raise UrdfLogError(f"metadata.spheres: {exc.field}", str(exc).split(": ", 1)[1]
                           ) from None


def _trajectory(q: ArrayLike | JointTrajectory, model: RobotModel) -> JointTrajectory:
    if isinstance(q, JointTrajectory):
        traj = q
        qs = np.asarray(traj.positions, dtype=float)
        ts = np.asarray(traj.times_s, dtype=float)
        if qs.ndim != 2 or qs.shape[1] != model.n or len(ts) != len(qs) or not len(ts):
            raise UrdfLogError("q", f"expected (T, {model.n}) positions and T times, got "
                                    f"{qs.shape} and {ts.shape}")
        if np.any(np.diff(ts) <= 0):
            raise UrdfLogError("q.times_s", "must be strictly increasing")
    else:
        v = np.asarray(q, dtype=float).reshape(-1)
        if v.shape != (model.n,):
            raise UrdfLogError("q", f"expected {model.n} values (every movable joint of "
                                    f"{model.name}, URDF order: "
                                    f"{', '.join(model.joint_names)}), got {v.size}")
        traj = JointTrajectory([0.0], [v.tolist()])
        qs = v[None]
    if not np.all(np.isfinite(qs)):
        raise UrdfLogError("q", "joint values must be finite")
    lo, hi = np.asarray(model.lower), np.asarray(model.upper)
    bad = np.flatnonzero(np.any((qs < lo) | (qs > hi), axis=0))
    if bad.size:
        j = int(bad[0])
        raise UrdfLogError("q", f"joint {model.joint_names[j]} leaves its limits "
                                f"[{lo[j]:g}, {hi[j]:g}]")
    return traj


def record_urdf_log(config: Config, out: str | Path, *, q: ArrayLike | JointTrajectory,
                    obstacles: Sequence[SphereObstacle] = (),
                    camera: CameraSpec | None = None, duration_s: float = 4.0,
                    rate_hz: float = 100.0, seed: int = 0, floor: bool = True,
                    compression_level: int = 3) -> UrdfLogResult:
    """Render the robot of ``config`` and write the log ``out`` (see the module
    docstring).

    ``q``: the configuration held throughout ((n,), every movable joint of the URDF
    in its order, rad or m), or a :class:`JointTrajectory`; ``obstacles``: spheres
    on straight lines; ``camera``: the depth camera (default :class:`CameraSpec`);
    ``duration_s`` (s); ``rate_hz``: joint states and obstacle poses (Hz, must
    divide 500); ``seed``: the depth noise (``camera.noise``); ``floor``: a floor
    at z = 0 (background, label 0); ``compression_level``: zstd's.
    Raises :class:`UrdfLogError` (exit 2) for a bad argument; an existing ``out``
    is replaced.
    """
    cam = camera if camera is not None else CameraSpec()
    if not duration_s > 0:
        raise UrdfLogError("duration_s", f"must be positive, got {duration_s!r}")
    if not cam.rate_hz > 0:
        raise UrdfLogError("camera.rate_hz", f"must be positive, got {cam.rate_hz!r}")
    if len(cam.resolution) != 2 or not all(isinstance(v, int) and 1 <= v <= 4096
                                           for v in cam.resolution):
        raise UrdfLogError("camera.resolution", f"expected (width, height) px in 1 .. 4096, "
                                                f"got {cam.resolution!r}")
    dt_ns = round(PLANT_DT * 1e9)
    js_every = round(1e9 / rate_hz / dt_ns) if rate_hz > 0 else 0
    if js_every < 1 or abs(js_every * dt_ns * rate_hz - 1e9) > 1:
        raise UrdfLogError("rate_hz", f"{rate_hz!r} Hz does not divide the 500 Hz grid")
    model = load_robot(config.robot)
    traj = _trajectory(q, model)
    spheres = _named(obstacles)
    sensor = dataclasses.replace(config.sensor, rate_hz=float(cam.rate_hz),
                                 position=[float(v) for v in cam.position],
                                 look_at=[float(v) for v in cam.look_at])
    T_bd = cam.pose()
    base = model.root
    scene = Scene(point_obstacles(spheres), world=WorldSpec(floor=floor), sensor=sensor,
                  resolution=(int(cam.resolution[0]), int(cam.resolution[1])),
                  mode="kinematic", dt=PLANT_DT, seed=seed, noise=cam.noise, rgb=False,
                  model=model, T_bd=T_bd)
    meta = {
        "source": SOURCE,
        "description": f"{model.name} held or on a joint trajectory, {len(spheres)} "
                       "sphere(s) on straight lines (hri_tools.sim.urdf_log)",
        "robot": model.name,
        "urdf": Path(config.robot.urdf or URDF_PATH).name,
        "base_frame": base,
        "chain": config.robot.controlled_chain,
        "config_digest": config.digest(),
        "seed": str(seed),
        "labels": json.dumps({str(k): v for k, v in scene.labels().items()}),
        "obstacles": json.dumps([s.name for s in spheres]),
        "spheres": json.dumps([{"name": s.name, "radius": float(s.radius),
                                "start": [float(v) for v in s.start],
                                "velocity": [float(v) for v in s.velocity]}
                               for s in spheres]),
        "duration": repr(float(duration_s)),
        "resolution": f"{cam.resolution[0]}x{cam.resolution[1]}",
        "noise": "true" if cam.noise else "false",
        "camera_rate_hz": repr(float(cam.rate_hz)),
        "joint_rate_hz": repr(float(rate_hz)),
        "simulator": f"pybullet (hri {__version__})",
    }
    out = Path(out)
    frames = joint_states = 0
    try:
        with LogWriter(out, meta, compression_level=compression_level) as w:
            w.write_tf(0, [(base, schemas.DEPTH_FRAME, T_bd)], static=True)
            kinect = scene.kinect
            steps = round(duration_s * 1e9 / dt_ns)
            next_frame = 0
            names = list(model.joint_names)
            for i in range(steps + 1):
                t_ns = i * dt_ns
                is_js = i % js_every == 0
                is_frame = t_ns * cam.rate_hz >= next_frame * 1e9
                if not (is_js or is_frame):
                    continue
                qi, qdi = traj.at(t_ns / 1e9)
                scene.plant.reset(qi, qdi, t_ns / 1e9)
                if is_js:
                    w.write_joint_state(t_ns, names, qi, qdi)
                    joint_states += 1
                    if spheres:
                        w.write_pose_array(schemas.GT_OBSTACLES_TOPIC, t_ns, base,
                                           scene.obstacle_poses())
                if is_frame:
                    frame = scene.capture()
                    w.write_depth(t_ns, frame.depth_mm)
                    w.write_camera_info(t_ns, kinect.depth_camera, schemas.DEPTH_FRAME,
                                        schemas.DEPTH_INFO_TOPIC)
                    w.write_labels(t_ns, frame.labels)
                    w.write_pose(schemas.GT_CAMERA_POSE_TOPIC, t_ns, base, T_bd)
                    frames += 1
                    next_frame += 1
    finally:
        scene.close()
    return UrdfLogResult(out, out.stat().st_size, frames, joint_states, base, meta)
