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

from hri_tools.config import Config
from hri_tools.control import Controller, Terms
from hri_tools.errors import InputError
from hri_tools.filtering.logrun import Extrinsics, log_extrinsics, log_frames
from hri_tools.logs import DEFAULT_TOLERANCE_NS, LogReader, schemas
from hri_tools.logs.errors import LogFormatError
from hri_tools.logs.frames import JOINT_MARGIN_NS
from hri_tools.logs.interpolate import JointMatch
from hri_tools.replay import tasks
from hri_tools.replay.cycles import CompiledCycles
from hri_tools.replay.loop import ClosedLoop, FrameLog
from hri_tools.replay.perception import REMOVE_AT, Perception
from hri_tools.robot import RobotModel, load_robot
from hri_tools.robot.limits import insane_joints
from hri_tools.sensing.parallel import kernel_threads

Array = NDArray[np.float64]
TRUTH_EVERY = 25  # ground-truth distances every 25 plant periods (20 Hz at 500 Hz)
Progress = Callable[[float, float], None]


class ReplayError(InputError):
    """A log cannot be replayed as asked (missing topics, extrinsics, options)."""


@dataclass(frozen=True)
class ReplayOptions:
    """What to replay and how (CLI: ``hri replay``)."""

    method: str | None = None  # default: config filter.method
    task: str = "from-log"
    avoidance: bool = True
    start: float | None = None  # s from the log's first joint state
    end: float | None = None
    remove_at: str = "both"
    extrinsics: str | None = None  # a file from `hri calibrate`
    plant_mode: str | None = None  # default: the log's, else inner_loop (closed form)
    tolerance_ms: float = DEFAULT_TOLERANCE_NS / 1e6
    ground_truth: bool = True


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
    q: Array  # (T, 15) replayed configuration at each cycle (before the command)
    frames: FrameLog
    skipped: list[tuple[float, str]]
    truth_t: Array
    truth_min_robot: Array
    truth_min_chain: Array
    segment_names: tuple[str, ...]
    segment_radii: Array
    k_p: float  # the controller's position gain K_p (1/s)
    v_max: float  # the controller's EE repulsion peak speed (m/s)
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
    timing: dict[str, float] = field(default_factory=dict)  # wall s per stage (not in outputs)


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


def _extrinsics(reader: LogReader, options: ReplayOptions, tol_ns: int) -> Extrinsics:
    if options.extrinsics is not None:
        from hri_tools.calibration.extrinsics import load_extrinsics

        ext = load_extrinsics(options.extrinsics)
        return Extrinsics("file", str(options.extrinsics), T_bd=ext.T_bd)
    return log_extrinsics(reader, tolerance_ns=tol_ns)


def _plant(reader: LogReader, model: RobotModel, mode: str, dynamics: str, with_truth: bool):
    """A Scene rebuilt from the log's scenario (for ground-truth distances), else a plant."""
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
    plant = Plant(mode, model=model, dynamics=dynamics)
    return None, plant


def _start_state(reader: LogReader, topic: str, t_ns: int,
                 tol_ns: int) -> tuple[JointMatch, tuple[str, ...]]:
    """The joint state at ``t_ns`` and the order of its names, from the messages
    logged within a second of it (the chunks there only); from the whole topic
    when they do not bracket it."""
    margin = tol_ns + JOINT_MARGIN_NS
    near = reader.joint_states(topic, t_ns - margin, t_ns + margin)
    match = near.at(t_ns, tol_ns)
    if not match.matched:
        near = reader.joint_states(topic)
        match = near.at(t_ns, tol_ns)
    return match, near.names


def _json_list(text: str) -> list[str]:
    import json

    try:
        v = json.loads(text)
    except json.JSONDecodeError:
        return []
    return v if isinstance(v, list) else []


def replay_log(path: str | Path, config: Config | None = None,
               options: ReplayOptions | None = None, progress: Progress | None = None,
               keep_clouds: bool = False, compiled: bool = True) -> ReplayRun:
    """Replay the log at ``path`` (see the module docstring).

    The control cycles between events run compiled (:mod:`cycles`), to the same
    bits as in Python; ``compiled`` False runs every cycle in Python."""
    cfg = config if config is not None else Config()
    opt = options if options is not None else ReplayOptions()
    path = Path(path)
    if opt.remove_at not in REMOVE_AT:
        raise ReplayError(f"--remove-at: {opt.remove_at!r} is not one of {', '.join(REMOVE_AT)}")
    if opt.task not in tasks.TASKS:
        raise ReplayError(f"--task: {opt.task!r} is not one of {', '.join(tasks.TASKS)}")
    tol_ns = round(opt.tolerance_ms * 1e6)
    t_setup = time.perf_counter()
    with contextlib.ExitStack() as es:
        reader, truncated = _open(path, es)
        for topic in (schemas.DEPTH_TOPIC, schemas.JOINT_STATES_TOPIC):
            if topic not in reader.topics:
                raise ReplayError(f"{path}: no {topic} topic: nothing to replay")
        model = load_robot(cfg.robot)
        meta = reader.hri_metadata
        chain_name = meta.get("chain") or cfg.robot.controlled_chain
        chain = model.chain(chain_name)
        idx = model.chain_indices(chain_name)
        ext = _extrinsics(reader, opt, tol_ns)
        camera = reader.image_camera(schemas.DEPTH_TOPIC).camera
        js_topic = schemas.JOINT_STATES_TOPIC
        first = next(iter(reader.decoded(js_topic)), None)
        if first is None:
            raise ReplayError(f"{path}: {js_topic} has no messages")
        missing = sorted(set(model.joint_names) - set(first[1].names))
        if missing:
            raise ReplayError(f"{path}: {js_topic} lacks joints {', '.join(missing)}")
        first_ns = int(first[1].stamp_ns)
        last = reader.last_stamp(js_topic)
        last_ns = first_ns if last is None else last
        start_ns = first_ns + (round(opt.start * 1e9) if opt.start else 0)
        end_ns = min(last_ns, first_ns + round(opt.end * 1e9)) if opt.end else last_ns
        if end_ns <= start_ns:
            raise ReplayError(f"{path}: empty time range [{start_ns / 1e9:g}, "
                              f"{end_ns / 1e9:g}] s")
        js, names = _start_state(reader, js_topic, start_ns, tol_ns)
        if not js.matched or js.position is None:
            raise ReplayError(f"{path}: no joint state at the start ({start_ns / 1e9:g} s)")
        order = np.array([names.index(n) for n in model.joint_names])
        q0 = np.asarray(js.position, float)[order]
        bad = insane_joints(model.joint_names, q0, model.lower, model.upper)
        if bad:
            raise ReplayError(f"{path}: {js_topic}: joint {bad[0].joint} = {bad[0].value:.6g} "
                              f"at the start is beyond the URDF limits (accepted up to "
                              f"{bad[0].bound:.6g}): not a reading of this robot")
        qd0 = (np.asarray(js.velocity, float)[order] if js.velocity is not None
               else np.zeros(model.n))
        p0 = chain.link_pose(q0[idx])[:3, 3]
        task = tasks.resolve_task(opt.task, meta, str(path), p0)
        terms = tasks.terms(task, opt.avoidance)
        cc = dataclasses.replace(cfg.controller, task=task.get("control", cfg.controller.task))
        ctl = Controller(chain, cfg.robot.segments, tasks.reference(task, p0), cc, terms)
        perception = Perception(model, cfg, opt.method, opt.remove_at)
        mode = opt.plant_mode or meta.get("plant_mode") or "inner_loop"
        dynamics = meta.get("plant_dynamics", "analytic")
        scene, plant = _plant(reader, model, mode, dynamics, opt.ground_truth)
        es.callback(plant.close)
        plant.reset(q0, qd0, start_ns / 1e9)
        loop = ClosedLoop(ctl, perception, idx, plant.dt)
        frames = log_frames(reader, model, ext, start_ns=start_ns, end_ns=end_ns + 1,
                            tolerance_ns=tol_ns)
        pending = next(frames, None)
        skipped: list[tuple[float, str]] = []
        qs: list[Array] = []
        clouds: list[Array] = []
        removed: list[Array] = []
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
                    cloud = loop.see(pending.stamp_ns / 1e9, pending.depth_mm, camera,
                                     pending.T_bd, pending.q, plant.q(), keep_clouds)
                    wall["perception"] += clock() - c1
                    c0 += clock() - c1
                    if keep_clouds:
                        clouds.append(cloud.points)
                        removed.append(cloud.removed_points)
                if progress is not None:
                    progress((t_ns - start_ns) / 1e9, (end_ns - start_ns) / 1e9)
                pending = next(frames, None)
                wall["log"] += clock() - c0
            if scene is not None and k % TRUTH_EVERY == 0 and scene.obstacles:
                c0 = clock()
                d = scene.closest_distances()
                rows = [i for i, ln in enumerate(d.links) if ln in chain_links]
                truth_t.append(plant.t)
                truth_robot.append(float(d.d.min()) if d.d.size else np.inf)
                truth_chain.append(float(d.d[rows].min()) if rows else np.inf)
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
            options=opt, task=task, terms=terms, chain=chain_name,
            extrinsics=f"{ext.source}: {ext.detail}", dt=plant.dt, t0=start_ns / 1e9,
            records=loop.records.stacked(),
            q=np.concatenate(qs) if qs else np.zeros((0, model.n)), frames=loop.frames,
            skipped=skipped, truth_t=np.array(truth_t), truth_min_robot=np.array(truth_robot),
            truth_min_chain=np.array(truth_chain), segment_names=ctl.links.names,
            segment_radii=ctl.links.radii.copy(), k_p=cc.k_p, v_max=cc.v_max,
            switches=[{"t": s.t, "tau": s.tau, "regulating": s.regulating,
                       "distance": s.distance} for s in ctl.switches],
            waypoints=[{"index": e.index, "t": e.t, "error": e.error}
                       for e in getattr(ref, "reached", [])],
            n_waypoints=len(getattr(ref, "points", [])), stop=ctl.stop_message,
            truncated=truncated, joint_names=model.joint_names, metadata=dict(meta),
            obstacle_clouds=clouds, removed_clouds=removed, T_bd=ext.T_bd, timing=wall)
