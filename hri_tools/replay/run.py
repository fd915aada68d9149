"""Replay a log: re-run the controller against the logged scene (the main job).

For each depth frame (30 Hz) the obstacle cloud (robot removed, out-of-reach
points dropped, voxel-downsampled; :mod:`perception`) replaces the held one;
between frames the controller runs at the plant rate (500 Hz) on the pybullet
stand-in (the cycles between two events in one compiled loop, :mod:`cycles`). The
replay starts at the logged configuration at ``start`` and runs
to the last joint state (or ``end``). A frame is processed at the first plant
period at or after its stamp; a frame whose joint state is missing within the
tolerance is skipped and counted, never matched to a far sample.
"""

from __future__ import annotations

import contextlib
import dataclasses
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hri_tools.config import Config, RobotConfig
from hri_tools.control import Controller, Terms
from hri_tools.control.link_repulsion import held_segments
from hri_tools.control.record import CycleRecord
from hri_tools.errors import InputError
from hri_tools.frames import (
    Extrinsics,
    FrameSource,
    Topics,
    file_extrinsics,
    joint_span,
    state_at,
    topics_from_config,
)
from hri_tools.geometry.distortion import lens_note
from hri_tools.logs import DEFAULT_TOLERANCE_NS, LogReader
from hri_tools.logs.errors import LogFormatError
from hri_tools.replay import tasks
from hri_tools.replay.cycles import CompiledCycles
from hri_tools.replay.loop import ClosedLoop, FrameLog
from hri_tools.replay.perception import REMOVE_AT, Perception
from hri_tools.robot import RobotModel, load_robot
from hri_tools.sensing.parallel import kernel_threads

Array = NDArray[np.float64]
TRUTH_EVERY = 25  # ground-truth distances every 25 plant periods (20 Hz at 500 Hz)
Progress = Callable[[float, float], None]


@dataclass(frozen=True)
class FrameEvent:
    """One processed depth frame of a running replay (``replay_log``'s ``on_frame``).

    ``t``: the frame's stamp (s, log time); ``q``: the replayed configuration (rad, all
    joints in the model's order) when the frame was processed; ``obstacles``: the cloud
    the controller holds from now on, (N, 3) in the model's root link (m); ``removed``:
    the robot's points (M, 3), root link; ``T_bd``: the depth camera's pose in the root
    link; ``record``: the last control cycle before the frame (None before the first);
    ``truth_min_robot``: the latest ground-truth robot-obstacle distance (m; NaN
    without ground truth). The rest is the run's constants: the controlled ``chain``,
    its link segments (``segment_names``, ``segment_radii`` in m), ρ and η_lim (m), and
    ``camera_fixed`` (the extrinsics give one T_bd for the whole log; False: the camera
    pose is looked up per frame, e.g. eye-in-hand)."""

    t: float
    q: Array
    obstacles: Array
    removed: Array | None
    T_bd: Array
    record: CycleRecord | None
    truth_min_robot: float
    chain: str
    segment_names: tuple[str, ...]
    segment_radii: Array
    rho: float
    eta_lim: float
    camera_fixed: bool = True


FrameCallback = Callable[[FrameEvent], None]


class ReplayError(InputError):
    """A log cannot be replayed as asked (missing topics, extrinsics, options)."""


@dataclass(frozen=True)
class ReplayOptions:
    """What to replay and how (CLI: ``hri replay``)."""

    method: str | None = None  # default: config filter.method
    task: str = "auto"
    avoidance: bool = True
    start: float | None = None  # s from the log's first joint state
    end: float | None = None
    remove_at: str = "both"
    extrinsics: str | None = None  # a file from `hri calibrate`
    plant_mode: str | None = None  # default: the log's, else inner_loop (closed form)
    tolerance_ms: float = DEFAULT_TOLERANCE_NS / 1e6
    ground_truth: bool = True
    topics: Topics | None = None  # default: the configuration's topics section


@dataclass
class ReplayRun:
    """Everything a replay produced (metrics and figures are computed from it)."""

    log: str
    label: str
    options: ReplayOptions
    task: dict[str, Any]
    terms: Terms
    chain: str
    extrinsics: str
    dt: float
    t0: float
    records: dict[str, np.ndarray]
    q: Array  # (T, n) replayed configuration at each cycle (before the command)
    frames: FrameLog
    skipped: list[tuple[float, str]]
    truth_t: Array
    truth_min_robot: Array
    truth_min_chain: Array
    segment_names: tuple[str, ...]
    segment_radii: Array
    k_p: float  # the controller's position gain K_p (1/s)
    v_max: float  # the controller's EE repulsion peak speed (m/s)
    rho: float  # the controller's EE influence distance ρ (m)
    eta_lim: float  # the link influence clearance η_lim − link radius (m)
    switches: list[dict[str, float | bool]] = field(default_factory=list)
    waypoints: list[dict[str, float]] = field(default_factory=list)
    n_waypoints: int = 0
    stop: str = ""
    truncated: str = ""
    joint_names: tuple[str, ...] = ()
    metadata: dict[str, str] = field(default_factory=dict)
    obstacle_clouds: list[Array] = field(default_factory=list)  # per processed frame
    removed_clouds: list[Array] = field(default_factory=list)
    T_bd: Array | None = None  # a constant T_bd, when the extrinsics give one
    #: (F,) stamps (s, log time) of the processed frames and (F, 4, 4) the depth
    #: camera's pose in the root link at each (T_bd; constant unless eye-in-hand)
    T_bd_t: Array = field(default_factory=lambda: np.zeros(0))
    T_bd_frames: Array = field(default_factory=lambda: np.zeros((0, 4, 4)))
    timing: dict[str, float] = field(default_factory=dict)  # wall s per stage (not in outputs)
    task_source: str = ""  # where the task came from: tasks.TASK_SOURCES
    notes: list[str] = field(default_factory=list)  # warnings for the user (one line each)
    robot: RobotConfig = field(default_factory=RobotConfig)  # the replayed robot's section


def _open(path: Path, stack_: contextlib.ExitStack) -> tuple[LogReader, str]:
    """Open a log; a truncated one is first recovered into a temporary file."""
    try:
        return LogReader(path), ""
    except LogFormatError as exc:
        from hri_tools.logs.recover import recover

        tmp = Path(stack_.enter_context(tempfile.TemporaryDirectory())) / "recovered.mcap"
        try:
            res = recover(path, tmp)
        except InputError:
            raise exc from None
        if res.saved == 0:  # nothing readable: the reader's error says why
            raise exc from None
        return LogReader(tmp), (f"{path}: {exc}; replayed the {res.saved} readable messages "
                                f"({res.lost} lost)")


def _extrinsics(options: ReplayOptions) -> Extrinsics | None:
    """The extrinsics file's T_bd, when given (else the log's: :class:`FrameSource`)."""
    if options.extrinsics is None:
        return None
    from hri_tools.calibration.extrinsics import load_extrinsics

    return file_extrinsics(load_extrinsics(options.extrinsics).T_bd, str(options.extrinsics))


def _plant(reader: LogReader, model: RobotModel, mode: str, dynamics: str, with_truth: bool):
    """A Scene rebuilt from the log's scenario or, for a log of
    :mod:`hri_tools.sim.urdf_log`, its spheres (for ground-truth distances), else a
    plant."""
    from hri_tools.sim.plant import Plant
    from hri_tools.sim.scene import Scene

    meta = reader.hri_metadata
    if with_truth and meta.get("source") == "sim" and meta.get("scenario"):
        from hri_tools.sim.errors import SimError
        from hri_tools.sim.scenarios import load_scenario

        try:
            sc = load_scenario(meta["scenario"])
        except SimError:
            sc = None
        if sc is not None and [o.name for o in sc.build_obstacles()] == \
                _json_list(meta.get("obstacles", "[]")):
            scene = Scene(sc.build_obstacles(), world=sc.world, mode=mode, model=model,
                          noise=False, rgb=False, dynamics=dynamics)
            return scene, scene.plant
    if with_truth:  # a log of hri_tools.sim.urdf_log: its spheres, from the metadata
        from hri_tools.sim.obstacles import WorldSpec
        from hri_tools.sim.urdf_log import UrdfLogError, point_obstacles, spheres_from_metadata

        try:
            spheres = spheres_from_metadata(meta)
        except UrdfLogError as exc:
            raise ReplayError(f"{reader.path}: {exc}") from None
        if spheres:
            scene = Scene(point_obstacles(spheres), world=WorldSpec(floor=False), mode=mode,
                          model=model, noise=False, rgb=False, dynamics=dynamics)
            return scene, scene.plant
    plant = Plant(mode, model=model, dynamics=dynamics)
    return None, plant


def _json_list(text: str) -> list[str]:
    import json

    try:
        v = json.loads(text)
    except json.JSONDecodeError:
        return []
    return v if isinstance(v, list) else []


def replay_log(path: str | Path, config: Config | None = None,
               options: ReplayOptions | None = None, progress: Progress | None = None,
               keep_clouds: bool = False, compiled: bool = True, *,
               on_frame: FrameCallback | None = None,
               keep_removed: bool | None = None) -> ReplayRun:
    """Replay the log at ``path`` (see the module docstring).

    The control cycles between events run compiled (:mod:`cycles`), to the same
    bits as in Python; ``compiled`` False runs every cycle in Python. ``on_frame``
    is called after each processed frame (:class:`FrameEvent`; the live view).
    ``keep_clouds``: keep each processed frame's obstacle cloud
    (``ReplayRun.obstacle_clouds``, no extra work); ``keep_removed``: also the robot's
    points, downsampled (``ReplayRun.removed_clouds``, 0.1-0.5 ms a frame; default:
    as ``keep_clouds``)."""
    cfg = config if config is not None else Config()
    opt = options if options is not None else ReplayOptions()
    path = Path(path)
    if opt.remove_at not in REMOVE_AT:
        raise ReplayError(f"--remove-at: {opt.remove_at!r} is not one of {', '.join(REMOVE_AT)}")
    if opt.task not in tasks.TASKS:
        raise ReplayError(f"--task: {opt.task!r} is not one of {', '.join(tasks.TASKS)}")
    tol_ns = round(opt.tolerance_ms * 1e6)
    with_removed = keep_clouds if keep_removed is None else keep_removed
    t_setup = time.perf_counter()
    with contextlib.ExitStack() as es:
        reader, truncated = _open(path, es)
        model = load_robot(cfg.robot)
        meta = reader.hri_metadata
        chain_name = meta.get("chain") or cfg.robot.controlled_chain
        chain = model.chain(chain_name)
        idx = model.chain_indices(chain_name)
        topics = opt.topics or topics_from_config(cfg.topics)
        first_ns, last_ns = joint_span(reader, model, topics.joints)
        start_ns = first_ns + (round(opt.start * 1e9) if opt.start else 0)
        end_ns = min(last_ns, first_ns + round(opt.end * 1e9)) if opt.end else last_ns
        if end_ns <= start_ns:
            raise ReplayError(f"{path}: empty time range [{start_ns / 1e9:g}, "
                              f"{end_ns / 1e9:g}] s")
        source = FrameSource(reader, model, topics, extrinsics=_extrinsics(opt),
                             tolerance_ns=tol_ns, start_ns=start_ns, end_ns=end_ns + 1)
        ext, camera = source.extrinsics, source.camera
        notes = [*source.notes, *filter(None, [lens_note(camera, topics.depth)])]
        js = state_at(reader, model, start_ns, tol_ns, topics.joints, when="at the start")
        if js is None:
            raise ReplayError(f"{path}: no joint state at the start ({start_ns / 1e9:g} s)")
        q0, qd0 = js
        p0 = chain.link_pose(q0[idx])[:3, 3]
        task, task_source = tasks.resolve_task(opt.task, meta, str(path), p0, cfg.task)
        terms = tasks.terms(task, opt.avoidance)
        cc = dataclasses.replace(cfg.controller, task=task.get("control", cfg.controller.task))
        # a gripper's fingers (joints no chain commands) are held: repelled with the hand
        segments = held_segments(model, chain, cfg.robot.segments, q0)
        ctl = Controller(chain, segments, tasks.reference(task, p0), cc, terms)
        perception = Perception(model, cfg, opt.method, opt.remove_at)
        mode = opt.plant_mode or meta.get("plant_mode") or "inner_loop"
        dynamics = meta.get("plant_dynamics", "analytic")
        scene, plant = _plant(reader, model, mode, dynamics, opt.ground_truth)
        es.callback(plant.close)
        plant.reset(q0, qd0, start_ns / 1e9)
        loop = ClosedLoop(ctl, perception, idx, plant.dt)
        frames = source.frames(start_ns=start_ns, end_ns=end_ns + 1)
        pending = next(frames, None)
        skipped: list[tuple[float, str]] = []
        qs: list[Array] = []
        clouds: list[Array] = []
        removed: list[Array] = []
        T_bd_t: list[float] = []  # per processed frame: its stamp (s) and T_bd
        T_bd_frames: list[Array] = []
        truth_t: list[float] = []
        truth_robot: list[float] = []
        truth_chain: list[float] = []
        chain_links = set(chain.link_names)
        steps = int((end_ns - start_ns) // plant.dt_ns)
        # pybullet's dynamics cannot be stepped in compiled code: every cycle in Python
        fast = CompiledCycles(loop, plant) if compiled and plant.closed_form() else None
        # the filter's thread count for the whole loop (not set and reset every frame)
        es.enter_context(kernel_threads(perception.filter.threads))
        clock = time.perf_counter
        # wall s per stage; "control" is the controller and the plant's step (one
        # compiled loop between events)
        wall = {"setup": clock() - t_setup, "log": 0.0, "perception": 0.0, "control": 0.0,
                "ground_truth": 0.0}
        k = 0
        python_next = True  # the first cycle (and any cycle the compiled loop leaves)
        while k < steps:
            t_ns = plant.t_ns
            while pending is not None and pending.stamp_ns <= t_ns:
                c0 = clock()
                if pending.skipped:
                    skipped.append((pending.stamp_ns / 1e9, pending.skipped))
                else:
                    assert pending.T_bd is not None
                    c1 = clock()
                    cloud = loop.see(pending.stamp_ns / 1e9, pending.depth, camera,
                                     pending.T_bd, pending.q, plant.q(),
                                     with_removed or on_frame is not None)
                    wall["perception"] += clock() - c1
                    T_bd_t.append(pending.stamp_ns / 1e9)
                    T_bd_frames.append(pending.T_bd)
                    c0 += clock() - c1
                    if keep_clouds:
                        clouds.append(cloud.points)
                    if with_removed:
                        removed.append(cloud.removed_points)
                    if on_frame is not None:
                        on_frame(FrameEvent(
                            pending.stamp_ns / 1e9, plant.q(), cloud.points,
                            cloud.removed_points, pending.T_bd, loop.records.last(),
                            truth_robot[-1] if truth_robot else np.nan, chain_name,
                            ctl.links.names, ctl.links.radii, cc.rho, cc.eta_lim,
                            camera_fixed=ext.T_bd is not None))
                if progress is not None:
                    progress((t_ns - start_ns) / 1e9, (end_ns - start_ns) / 1e9)
                pending = next(frames, None)
                wall["log"] += clock() - c0
            if scene is not None and k % TRUTH_EVERY == 0 and scene.obstacles:
                c0 = clock()
                least = scene.least_distances(chain_links)  # = the least of closest_distances
                truth_t.append(plant.t)
                truth_robot.append(least.robot)
                truth_chain.append(least.links)
                wall["ground_truth"] += clock() - c0
            if fast is not None and not python_next:
                # the cycles up to the next frame, truth sample or the end, compiled
                n = steps - k
                if pending is not None:
                    n = min(n, -(-(pending.stamp_ns - t_ns) // plant.dt_ns))
                if scene is not None and scene.obstacles:
                    n = min(n, TRUTH_EVERY - k % TRUTH_EVERY)
                c0 = clock()
                block = fast.run(n)
                wall["control"] += clock() - c0
                if len(block):
                    qs.append(block)
                    k += len(block)
                    python_next = len(block) < n
                    continue
                # none ran: this cycle runs in Python, below
            q = plant.q()
            qs.append(q[None])  # plant.q() is a copy
            c0 = clock()
            command = loop.command(plant.t, q)
            k += 1
            python_next = False
            if ctl.stopped:
                wall["control"] += clock() - c0
                break
            plant.step(command)
            wall["control"] += clock() - c0
        ref = ctl.reference
        return ReplayRun(
            log=str(path), label="with avoidance" if opt.avoidance else "without avoidance",
            options=opt, task=task, task_source=task_source, notes=notes, terms=terms,
            chain=chain_name,
            extrinsics=f"{ext.source}: {ext.detail}", dt=plant.dt, t0=start_ns / 1e9,
            records=loop.records.stacked(),
            q=np.concatenate(qs) if qs else np.zeros((0, model.n)), frames=loop.frames,
            skipped=skipped, truth_t=np.array(truth_t), truth_min_robot=np.array(truth_robot),
            truth_min_chain=np.array(truth_chain), segment_names=ctl.links.names,
            segment_radii=ctl.links.radii.copy(), k_p=cc.k_p, v_max=cc.v_max,
            rho=cc.rho, eta_lim=cc.eta_lim,
            switches=[{"t": s.t, "tau": s.tau, "regulating": s.regulating,
                       "distance": s.distance} for s in ctl.switches],
            waypoints=[{"index": e.index, "t": e.t, "error": e.error}
                       for e in getattr(ref, "reached", [])],
            n_waypoints=len(getattr(ref, "points", [])), stop=ctl.stop_message,
            truncated=truncated, joint_names=model.joint_names, metadata=dict(meta),
            obstacle_clouds=clouds, removed_clouds=removed, T_bd=ext.T_bd,
            T_bd_t=np.array(T_bd_t, dtype=float),
            T_bd_frames=np.array(T_bd_frames, dtype=float).reshape(-1, 4, 4), timing=wall,
            robot=cfg.robot)
