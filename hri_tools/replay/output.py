"""``replay.mcap``: the replayed robot(s) among the logged points, for Foxglove.

One run (no ``--compare``): ``/robot_description`` (the URDF, latched), the TF tree
(each URDF link under its URDF parent; fixed joints and a fixed depth camera on
``/tf_static``, movable joints on ``/tf`` at 100 Hz, a moving (eye-in-hand) camera on
``/tf`` at each processed frame, under the root link), ``/joint_states`` (100 Hz),
``/replay/control_status`` (``hri_msgs/msg/ControlStatus``, every control cycle),
per processed frame ``/replay/obstacles`` (the cloud the controller saw) and
``/replay/removed`` (the robot's points) in the robot's root frame, the end-effector
path and its reference so far as clouds ``/replay/ee_path``, ``/replay/reference_path``
(per processed frame) and poses ``/replay/ee_pose``, ``/replay/reference_pose``
(100 Hz). Each path message holds the path from its start to the frame's current
100 Hz sample, thinned in space (:func:`path_samples`: the first sample in each cube
of :data:`PATH_STEP_M`, plus the current one), so that the newest message alone (what
Foxglove's 3D panel shows, also after a seek) draws the whole path at 3D-panel
resolution, and a message's size grows with the volume the path has swept, not with
the log's length (a path that repeats itself stops growing; not increments for the
panel's decay time to accumulate, which a seek back would lose). With several runs
(``--compare``) each run's topics are under ``/<run>/`` (``/avoidance/joint_states``,
``/avoidance/obstacles``, ...) and its frames named ``<run>/<link>``, each run's root
under a shared ``world`` (identity, on ``/tf_static``); ``/tf``, ``/tf_static`` and
``/robot_description`` are shared, so no frame has two parents. Log time = replay
time: the bytes depend only on the inputs. See docs/replay.md (Outputs).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from hri_tools import __version__
from hri_tools.atomic import interrupted_output
from hri_tools.logs import LogWriter, partial_path, schemas
from hri_tools.logs import cdr_series as cs
from hri_tools.logs.cdr_tf import EncodedSeries
from hri_tools.logs.robot_tf import moving_transforms, robot_frames
from hri_tools.replay.metrics_common import rotation_angle
from hri_tools.replay.provenance import versions
from hri_tools.replay.run import ReplayRun
from hri_tools.robot import RobotModel, load_robot

RATE_HZ = 100.0  # /tf, /joint_states and the poses; the control status every cycle
WORLD_FRAME = "world"  # the shared root of several runs' trees
PATH_STEP_M = 0.002  # the paths' cube edge: each sample within √3 · 2 mm of a kept one
_FRAME_EPS_S = 1e-12


class RunTopics(NamedTuple):
    """The topics and frame prefix of one run in ``replay.mcap``."""

    joint_states: str
    control_status: str
    obstacles: str
    removed: str
    ee_path: str
    reference_path: str
    ee_pose: str
    reference_pose: str
    frame_prefix: str


def run_topics(name: str, single: bool) -> RunTopics:
    """Run ``name``'s topics: the ROS names alone, or under ``/<name>/`` among several."""
    if single:
        return RunTopics(schemas.JOINT_STATES_TOPIC, "/replay/control_status",
                         "/replay/obstacles", "/replay/removed", "/replay/ee_path",
                         "/replay/reference_path", "/replay/ee_pose",
                         "/replay/reference_pose", "")
    b = f"/{name}"
    return RunTopics(f"{b}/joint_states", f"{b}/control_status", f"{b}/obstacles",
                     f"{b}/removed", f"{b}/ee_path", f"{b}/reference_path", f"{b}/ee_pose",
                     f"{b}/reference_pose", f"{name}/")


def write_replay_log(runs: ReplayRun | Sequence[tuple[str, ReplayRun]], path: str | Path,
                     config_digest: str) -> Path:
    """Write ``replay.mcap`` for ``runs`` ((name, run) pairs, or one run) atomically,
    through the log writer; an interrupted write is kept as ``replay.mcap.partial``."""
    pairs = [("replay", runs)] if isinstance(runs, ReplayRun) else list(runs)
    first = pairs[0][1]
    model = load_robot(first.robot)
    single = len(pairs) == 1
    topics = {name: run_topics(name, single) for name, _ in pairs}
    meta = {"source": "replay", "log": Path(first.log).name, "config_digest": config_digest,
            "hri_version": __version__, "task": json.dumps(first.task, sort_keys=True),
            "avoidance": "true" if first.options.avoidance else "false",
            "method": first.options.method or "", "remove_at": first.options.remove_at,
            "chain": first.chain, "robot": model.name,
            "runs": json.dumps({name: {"avoidance": r.options.avoidance,
                                       "method": r.options.method or "",
                                       "topic_prefix": "" if single else f"/{name}",
                                       "frame_prefix": topics[name].frame_prefix}
                                for name, r in pairs}, sort_keys=True),
            "versions": json.dumps(versions(), sort_keys=True)}
    partial = partial_path(path)
    partial.unlink(missing_ok=True)  # left by a failed run: a derived output, rewritten
    try:
        with interrupted_output([path]):  # Ctrl-C / SIGTERM: kept as replay.mcap.partial
            _write(pairs, topics, model, path, meta)
    except KeyboardInterrupt:
        raise
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    return Path(path)


def _ns(t: np.ndarray) -> np.ndarray:
    return np.array([round(float(x) * 1e9) for x in np.asarray(t).ravel()], dtype=np.int64)


def _finite_or_nan(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a[~np.isfinite(a)] = np.nan
    return a


def status_columns(run: ReplayRun) -> dict[str, np.ndarray]:
    """The ``ControlStatus`` fields of every cycle of ``run`` (schema in
    :mod:`hri_tools.logs.schemas`): distances in m with NaN for none (no obstacle
    point, no ground truth), the ground truth held from its latest 20 Hz sample."""
    R = run.records
    t = np.asarray(R["t"], dtype=float)
    n = len(t)
    eta = np.asarray(R["eta"], dtype=float).reshape(n, -1)
    clear = eta - np.asarray(run.segment_radii, dtype=float)[None, :]
    none = np.full(n, np.nan)
    if len(run.truth_t):
        i = np.searchsorted(run.truth_t, t + _FRAME_EPS_S, side="right") - 1
        truth = np.where(i >= 0, np.asarray(run.truth_min_robot)[np.clip(i, 0, None)], np.nan)
    else:
        truth = none
    return {"tau_s": R["tau"],
            "d_min_cloud_m": _finite_or_nan(clear.min(axis=1)) if clear.size else none,
            "eta_min_m": _finite_or_nan(eta.min(axis=1)) if eta.size else none,
            "d_ee_cloud_m": _finite_or_nan(R["d_ee"]), "d_min_truth_m": _finite_or_nan(truth),
            "rho_m": np.full(n, run.rho), "eta_lim_m": np.full(n, run.eta_lim),
            "position_error_m": np.linalg.norm(R["e_p"], axis=1),
            "orientation_error_rad": rotation_angle(np.linalg.norm(R["e_o"], axis=1)),
            "beta_rad": R["beta"], "gamma_rad": R["gamma"],
            "manipulability": R["manipulability"], "velocity_scale": R["scale"],
            "waypoint": np.asarray(R["waypoint"]).astype(np.int32),
            **cs.status_flag_columns(R["status"]),
            "qdot_cmd": np.asarray(R["u"], dtype=float).reshape(n, -1),
            "clearance_m": _finite_or_nan(clear)}


class _Stream(NamedTuple):
    """Messages of one topic to merge by log time: their times (nondecreasing) and
    either the encoded ``series`` or how to write the messages ``[k0, k1)``."""

    times_ns: np.ndarray
    series: EncodedSeries | None = None
    write: Callable[[int, int], None] | None = None


def _encoded(series: EncodedSeries) -> _Stream:
    return _Stream(np.asarray(series.log_times_ns, dtype=np.int64), series=series)


def _pose_rows(run: ReplayRun, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S, 7) end-effector poses at ``steps``; (S,) mask of a finite reference; (S, 7)
    reference poses (identity rotation when its orientation is not finite)."""
    R = run.records
    p, quat, pd, qd = (np.asarray(R[k], dtype=float)[steps] for k in ("p", "quat", "p_d", "q_d"))
    ee = np.concatenate([p, quat[:, 1:], quat[:, :1]], axis=1)  # (x, y, z, qx, qy, qz, qw)
    has_ref = np.all(np.isfinite(pd), axis=1)
    rot_ok = np.all(np.isfinite(qd), axis=1)
    ref = np.zeros((len(steps), 7))
    ref[:, :3] = pd
    ref[:, 6] = 1.0
    ref[rot_ok, 3:6] = qd[rot_ok, 1:]
    ref[rot_ok, 6] = qd[rot_ok, 0]
    for rows in (ee[:, 3:], ref[rot_ok, 3:]):  # unit quaternions, as PoseStamped wants
        rows /= np.linalg.norm(rows, axis=1, keepdims=True)
    return ee, has_ref, ref


def _run_streams(w: LogWriter, run: ReplayRun, model: RobotModel, tp: RunTopics
                 ) -> list[_Stream]:
    """Every message of one run but the static ones, as streams to merge."""
    root = tp.frame_prefix + model.root
    t = np.asarray(run.records["t"], dtype=float)
    if not len(t):  # stopped before its first cycle: the static tree only
        return []
    every = max(1, round(1.0 / (RATE_HZ * run.dt)))
    steps = np.arange(0, len(t), every)
    ns = _ns(t[steps])
    out: list[_Stream] = []
    frames = robot_frames(model, tp.frame_prefix)
    if frames.moving and len(steps):
        out.append(_encoded(w.encode_tf_series(ns, frames.moving,
                                                  moving_transforms(model, run.q[steps]))))
    if run.T_bd is None and len(run.T_bd_t):  # a moving camera: its pose per frame
        edge = [(root, tp.frame_prefix + schemas.DEPTH_FRAME)]
        out.append(_encoded(w.encode_tf_series(_ns(run.T_bd_t), edge,
                                                  run.T_bd_frames[:, None])))
    js = cs.joint_state_layout(model.joint_names, velocity=False)
    out.append(_encoded(cs.series(tp.joint_states, js, ns,
                                     {"position": np.asarray(run.q, float)[steps]})))
    ee, has_ref, ref = _pose_rows(run, steps)
    pose = cs.pose_stamped_layout(root)
    out.append(_encoded(cs.series(tp.ee_pose, pose, ns, {"pose": ee})))
    if has_ref.any():
        out.append(_encoded(cs.series(tp.reference_pose, pose, ns[has_ref],
                                         {"pose": ref[has_ref]})))
    out.extend(_cloud_streams(w, run, tp, root, t[steps], ee[:, :3], has_ref, ref[:, :3]))
    # every cycle, last among messages of the same instant: a 100 Hz instant's status
    # and the cycles up to the next one are written in one call
    chain = model.chain(run.chain)
    status = cs.control_status_layout(root, chain.joint_names, run.segment_names)
    out.append(_encoded(cs.series(tp.control_status, status, _ns(t), status_columns(run))))
    return out


def path_samples(points: np.ndarray, step: float = PATH_STEP_M) -> np.ndarray:
    """Indices (increasing) of the first of the (N, 3) ``points`` (m, in order) in each
    cube of edge ``step`` (m) of the grid through the frame's origin: index 0 among them,
    and every point within √3 · ``step`` of a kept one at or before it."""
    if not len(points):
        return np.zeros(0, dtype=np.int64)
    keys = np.floor(np.asarray(points, dtype=float) / step).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(first)


def path_so_far(kept: np.ndarray, n: int) -> np.ndarray:
    """Indices of the path's first ``n`` points to draw: those of ``kept``
    (:func:`path_samples`) below ``n``, and the current point ``n - 1``."""
    head = kept[:np.searchsorted(kept, n)]
    return head if n == 0 or (len(head) and head[-1] == n - 1) else np.r_[head, n - 1]


def _cloud_streams(w: LogWriter, run: ReplayRun, tp: RunTopics, root: str, t_steps: np.ndarray,
                   path: np.ndarray, has_ref: np.ndarray, ref: np.ndarray) -> list[_Stream]:
    """Per processed frame (up to the last step): the obstacle cloud, the removed points
    and the paths so far (the steps up to the first at or after the frame, thinned by
    :func:`path_so_far`)."""
    frame_t = np.asarray(run.frames.t, dtype=float)
    upto = np.searchsorted(t_steps, frame_t - _FRAME_EPS_S, side="left") + 1
    frame_t = frame_t[upto <= len(t_steps)]
    fns = _ns(frame_t)
    clouds, removed = run.obstacle_clouds, run.removed_clouds
    ref_steps = np.flatnonzero(has_ref)  # the steps with a reference
    ref = ref[ref_steps]
    ref_upto = np.searchsorted(ref_steps, upto)  # how many of them up to each frame
    kept, ref_kept = path_samples(path), path_samples(ref)

    def frame(f: int) -> None:
        if f < len(clouds):
            w.write_pointcloud(tp.obstacles, int(fns[f]), root, clouds[f])
        if f < len(removed) and removed[f] is not None:
            w.write_pointcloud(tp.removed, int(fns[f]), root, removed[f])
        w.write_pointcloud(tp.ee_path, int(fns[f]), root, path[path_so_far(kept, int(upto[f]))])
        m = int(ref_upto[f])
        if m:
            w.write_pointcloud(tp.reference_path, int(fns[f]), root,
                               ref[path_so_far(ref_kept, m)])

    def frames(k0: int, k1: int) -> None:
        for f in range(k0, k1):
            frame(f)

    return [_Stream(fns, write=frames)]


def _static_edges(pairs: Sequence[tuple[str, ReplayRun]], topics: dict[str, RunTopics],
                  model: RobotModel) -> list[tuple[str, str, np.ndarray]]:
    """Per run: the shared root → the run's root (several runs), the depth camera in
    the run's root when its T_bd is constant (a moving one is on ``/tf``)."""
    edges = []
    for name, run in pairs:
        pre = topics[name].frame_prefix
        if pre:
            edges.append((WORLD_FRAME, pre + model.root, np.eye(4)))
        if run.T_bd is not None:
            edges.append((pre + model.root, pre + schemas.DEPTH_FRAME, run.T_bd))
    return edges


def _write(pairs: Sequence[tuple[str, ReplayRun]], topics: dict[str, RunTopics],
           model: RobotModel, path: str | Path, meta: dict[str, str]) -> None:
    with LogWriter(path, meta) as w:
        t0 = min((round(float(r.records["t"][0]) * 1e9) for _, r in pairs
                  if len(r.records["t"])), default=0)
        others = [e for name, _ in pairs[1:]
                  for e in robot_frames(model, topics[name].frame_prefix).static]
        w.write_robot(t0, model, prefix=topics[pairs[0][0]].frame_prefix,
                      extra_static=[*others, *_static_edges(pairs, topics, model)])
        _merge(w, [s for name, run in pairs for s in _run_streams(w, run, model,
                                                                  topics[name])])


def _merge(w: LogWriter, streams: list[_Stream]) -> None:
    """Write every message of ``streams`` in log-time order (ties: stream order, then
    message order), so that the file reads in time order chunk after chunk: each run of
    encoded messages (of any series) in one call, each run of one other stream's."""
    if not streams:
        return
    times = np.concatenate([s.times_ns for s in streams])
    which = np.concatenate([np.full(len(s.times_ns), i) for i, s in enumerate(streams)])
    index = np.concatenate([np.arange(len(s.times_ns)) for s in streams])
    order = np.lexsort((index, which, times))
    which, index = which[order], index[order]
    encoded = np.array([s.series is not None for s in streams])[which]
    # a run ends where encoded and other messages meet, or another stream's begin
    cut = (encoded[1:] != encoded[:-1]) | (~encoded[1:] & (which[1:] != which[:-1]))
    starts = np.flatnonzero(np.r_[True, cut]).tolist()
    series = [s.series for s in streams if s.series is not None]
    slot = np.cumsum([s.series is not None for s in streams]) - 1  # stream → its series
    for a, b in zip(starts, [*starts[1:], len(which)], strict=True):
        if encoded[a]:
            w.write_encoded_many(series, slot[which[a:b]].tolist(), index[a:b].tolist())
        else:  # one stream's messages a..b: consecutive, its times being nondecreasing
            write = streams[int(which[a])].write
            assert write is not None
            write(int(index[a]), int(index[a]) + b - a)
