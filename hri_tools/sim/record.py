"""Record a scenario into a log: scripted robot motion on the 500 Hz plant, the
Kinect at 30 Hz, joint states at 100 Hz, and every ground truth.

Per 100 Hz tick (stamp = simulation time): ``/joint_states`` (15 joints),
``/tf`` (every robot link in ``base_link``) and ``/ground_truth/obstacles``.
Per camera frame (the first plant step at or after k / rate): depth, both
``camera_info``, RGB (unless disabled), ``/ground_truth/labels`` and the true
camera poses. Once at t = 0: ``/tf_static`` (``base_link`` → RGB optical frame,
T_bc; RGB → depth optical frame, T_cd). Log time = stamp = simulation time,
so the same scenario, options and seed give the same bytes.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from hri_tools import __version__
from hri_tools.config import Config, SensorConfig
from hri_tools.logs import LogWriter, schemas
from hri_tools.robot import load_robot
from hri_tools.sim.errors import ScenarioError
from hri_tools.sim.kinect import KinectFrame
from hri_tools.sim.scenarios import Scenario, load_scenario
from hri_tools.sim.scene import Scene

Progress = Callable[[float, float], None]


class Commander(Protocol):
    """Who drives the robot during a recording: the scenario's scripted motion, or
    a closed loop (``hri_tools.replay.closed_loop``) that also sees every frame."""

    def command(self, t: float, q: np.ndarray) -> Any:
        """The plant command at time ``t`` for configuration ``q`` (15)."""

    def on_frame(self, t_ns: int, frame: KinectFrame, scene: Scene,
                 q_logged: np.ndarray) -> None:
        """A camera frame has been captured (and logged) at ``t_ns``."""


class _Scripted:
    def __init__(self, motion: Any) -> None:
        self.motion = motion

    def command(self, t: float, q: np.ndarray) -> Any:
        return self.motion.command(t, q)

    def on_frame(self, t_ns: int, frame: KinectFrame, scene: Scene,
                 q_logged: np.ndarray) -> None:
        return None
JOINT_RATE_HZ = 100
RESOLUTIONS = ((320, 240), (640, 480))
COMPRESSION_LEVEL = 3


@dataclass(frozen=True)
class RecordResult:
    """What :func:`record` wrote."""

    path: Path
    scenario: str
    duration: float
    seed: int
    resolution: tuple[int, int]
    frames: int
    joint_states: int
    bytes: int


def parse_resolution(text: str) -> tuple[int, int]:
    """``"320x240"`` → (320, 240); only the Kinect's two depth modes are accepted."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ScenarioError(f"resolution {text!r}: expected WIDTHxHEIGHT, e.g. 320x240") from None
    if (w, h) not in RESOLUTIONS:
        raise ScenarioError(f"resolution {text!r}: the Kinect offers 320x240 or 640x480")
    return w, h


def metadata(scenario: Scenario, scene: Scene, config: Config, seed: int, duration: float,
             resolution: tuple[int, int], rgb: bool) -> dict[str, str]:
    """The ``hri`` metadata record (string map, see CONVENTIONS)."""
    labels = {str(k): v for k, v in scene.labels().items()}
    return {
        "source": "sim",
        "scenario": scenario.name,
        "description": scenario.description,
        "task": json.dumps(scenario.task, sort_keys=True),
        "seed": str(seed),
        "config_digest": config.digest(),
        "labels": json.dumps(labels),
        "obstacles": json.dumps(scene.obstacle_names),
        "duration": repr(float(duration)),
        "resolution": f"{resolution[0]}x{resolution[1]}",
        "rgb": "true" if rgb else "false",
        "plant_mode": scene.plant.mode,
        "plant_rate_hz": repr(1.0 / scene.plant.dt),
        "camera_rate_hz": repr(float(config.sensor.rate_hz)),
        "chain": scenario.chain,
        "simulator": f"pybullet (hri {__version__})",
    }


def record(scenario: Scenario | str, out: str | Path, *, duration: float | None = None,
           resolution: tuple[int, int] = (320, 240), seed: int = 0, rgb: bool = True,
           config: Config | None = None, progress: Progress | None = None,
           compression_level: int = COMPRESSION_LEVEL,
           handle_signals: bool = False,
           commander: Callable[[Scenario, Scene, Config], Commander] | None = None,
           joint_rate_hz: float = JOINT_RATE_HZ,
           extra_metadata: dict[str, str] | None = None,
           labels: bool = True, noise: bool = True,
           dynamics: str = "pybullet") -> RecordResult:
    """Run ``scenario`` with its scripted motion and write the log ``out``.

    ``duration`` defaults to the scenario's; ``config`` supplies the robot model
    and the sensor (the scenario's camera placement overrides the sensor's).
    ``progress(t, duration)`` is called after each camera frame.
    ``compression_level`` is zstd's (the default's window spans several frames,
    so that consecutive images compress against each other). With
    ``handle_signals`` (main thread only) SIGINT/SIGTERM finish the log with what
    was recorded, then raise ``RecordingInterrupted``.
    """
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    base = config if config is not None else Config()
    sensor: SensorConfig = sc.sensor_config(base.sensor)
    cfg = replace(base, sensor=sensor)
    T = float(sc.duration if duration is None else duration)
    if not T > 0:
        raise ScenarioError(f"duration must be positive, got {T}")
    model = load_robot(cfg.robot)
    scene = Scene(sc.build_obstacles(), world=sc.world, sensor=sensor, resolution=resolution,
                  mode=sc.plant_mode, seed=seed, rgb=rgb, model=model, noise=noise,
                  dynamics=dynamics)
    try:
        driver = (commander(sc, scene, cfg) if commander is not None
                  else _Scripted(sc.build_motion(model)))
        return _run(sc, scene, cfg, Path(out), T, resolution, seed, rgb, progress,
                    compression_level, handle_signals, driver, joint_rate_hz,
                    extra_metadata or {}, labels)
    finally:
        scene.close()


def _run(sc: Scenario, scene: Scene, cfg: Config, out: Path, T: float,
         resolution: tuple[int, int], seed: int, rgb: bool, progress: Progress | None,
         compression_level: int, handle_signals: bool, driver: Commander,
         joint_rate_hz: float, extra: dict[str, str], labels: bool) -> RecordResult:
    plant, kinect = scene.plant, scene.kinect
    model = plant.model
    scene.reset(sc.q0_vector(model))
    names = list(model.joint_names)
    links = [n for n in model.links if n != model.root]
    dt_ns = plant.dt_ns
    steps = round(T * 1e9 / dt_ns)
    js_every = round(1e9 / joint_rate_hz / dt_ns)
    tf_every = round(1e9 / JOINT_RATE_HZ / dt_ns)
    if js_every < 1 or abs(js_every * dt_ns * joint_rate_hz - 1e9) > 1:
        raise ScenarioError(f"joint state rate {joint_rate_hz:g} Hz does not divide the "
                            f"plant rate {1e9 / dt_ns:g} Hz")
    rate = cfg.sensor.rate_hz
    frames = joint_states = 0
    next_frame = 0
    meta = {**metadata(sc, scene, cfg, seed, T, resolution, rgb), **extra}
    if scene.plant.dynamics != "pybullet":
        meta["plant_dynamics"] = scene.plant.dynamics
    if joint_rate_hz != JOINT_RATE_HZ:
        meta["joint_rate_hz"] = repr(float(joint_rate_hz))
    with LogWriter(out, meta,
                   compression_level=compression_level, handle_signals=handle_signals) as w:
        w.write_tf(0, [(schemas.BASE_FRAME, schemas.RGB_FRAME, kinect.T_bc),
                       (schemas.RGB_FRAME, schemas.DEPTH_FRAME, kinect.T_cd)], static=True)
        q_logged = plant.measure()[0]
        for i in range(steps + 1):
            t_ns = i * dt_ns
            if i % js_every == 0:
                q, qdot = plant.measure()
                q_logged = q
                w.write_joint_state(t_ns, names, q, qdot)
                joint_states += 1
            if i % tf_every == 0:  # link frames and obstacles at 100 Hz whatever the above
                poses = model.link_poses(plant.q())
                w.write_tf(t_ns, [(schemas.BASE_FRAME, n, poses[n]) for n in links])
                if scene.obstacles:
                    w.write_pose_array(schemas.GT_OBSTACLES_TOPIC, t_ns, schemas.BASE_FRAME,
                                       scene.obstacle_poses())
            if t_ns * rate >= next_frame * 1e9:
                frame = _write_frame(w, scene, t_ns, labels)
                driver.on_frame(t_ns, frame, scene, q_logged)
                frames += 1
                next_frame += 1
                if progress is not None:
                    progress(t_ns / 1e9, T)
            if i < steps:
                scene.step(driver.command(plant.t, plant.q()))
    return RecordResult(out, sc.name, T, seed, resolution, frames, joint_states,
                        out.stat().st_size)


def _write_frame(w: LogWriter, scene: Scene, t_ns: int, labels: bool = True) -> KinectFrame:
    kinect = scene.kinect
    frame = scene.capture()
    w.write_depth(t_ns, frame.depth_mm)
    w.write_camera_info(t_ns, kinect.depth_camera, schemas.DEPTH_FRAME, schemas.DEPTH_INFO_TOPIC)
    if frame.rgb is not None:
        w.write_rgb(t_ns, frame.rgb)
        w.write_camera_info(t_ns, kinect.rgb_camera, schemas.RGB_FRAME, schemas.RGB_INFO_TOPIC)
    if labels:
        w.write_labels(t_ns, frame.labels)
    w.write_pose(schemas.GT_CAMERA_POSE_TOPIC, t_ns, schemas.BASE_FRAME, kinect.T_bd)
    w.write_pose(schemas.GT_RGB_CAMERA_POSE_TOPIC, t_ns, schemas.BASE_FRAME, kinect.T_bc)
    return frame
