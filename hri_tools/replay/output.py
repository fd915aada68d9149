"""``replay.mcap``: the replayed robot among the logged points, for Foxglove.

Topics: ``/joint_states`` and ``/tf`` (every link, 100 Hz) of the replayed robot;
``/tf_static`` (the depth camera, when T_bd is constant); per processed frame
``/replay/obstacles`` (the cloud the controller saw) and ``/replay/removed``
(the robot's points), PointCloud2 in ``base_link``; the end-effector path and
its reference as growing PointCloud2 ``/replay/ee_path`` and
``/replay/reference_path`` (markers), and PoseStamped ``/replay/ee_pose``,
``/replay/reference_pose`` at 100 Hz. Log time = replay time, so the bytes
depend only on the inputs.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hri_tools import __version__
from hri_tools.atomic import interrupted_output
from hri_tools.geometry import quaternion
from hri_tools.logs import LogWriter, partial_path, schemas
from hri_tools.replay.provenance import versions
from hri_tools.replay.run import ReplayRun
from hri_tools.robot import load_robot

RATE_HZ = 100.0


def write_replay_log(run: ReplayRun, path: str | Path, config_digest: str) -> Path:
    """Write ``replay.mcap`` for ``run`` (atomically, through the log writer); an
    interrupted write is kept as ``replay.mcap.partial``."""
    model = load_robot()
    links = [n for n in model.links if n != model.root]
    t = run.records["t"]
    every = max(1, round(1.0 / (RATE_HZ * run.dt)))
    meta = {"source": "replay", "log": Path(run.log).name, "config_digest": config_digest,
            "hri_version": __version__, "task": json.dumps(run.task, sort_keys=True),
            "avoidance": "true" if run.options.avoidance else "false",
            "method": run.options.method or "", "remove_at": run.options.remove_at,
            "chain": run.chain,
            "versions": json.dumps(versions(), sort_keys=True)}
    frame_t = np.array(run.frames.t)
    partial = partial_path(path)
    partial.unlink(missing_ok=True)  # left by a failed run: a derived output, rewritten
    try:
        with interrupted_output([path]):  # Ctrl-C / SIGTERM: kept as replay.mcap.partial
            _write(run, path, meta, model, links, t, every, frame_t)
    except KeyboardInterrupt:
        raise
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    return Path(path)


def _write(run: ReplayRun, path: str | Path, meta: dict[str, str], model, links, t,
           every: int, frame_t: np.ndarray) -> None:
    with LogWriter(path, meta) as w:
        if run.T_bd is not None:
            w.write_tf(0, [(schemas.BASE_FRAME, schemas.DEPTH_FRAME, run.T_bd)], static=True)
        path_pts: list[np.ndarray] = []
        ref_pts: list[np.ndarray] = []
        f = 0
        steps = range(0, len(t), every)
        tree = list(model.tree_links)
        rows = [tree.index(n) for n in links]
        tf = w.encode_tf_series(  # every /tf message in one pass (issue 16: no per-message cost)
            [round(float(t[k]) * 1e9) for k in steps], [(schemas.BASE_FRAME, n) for n in links],
            np.array([model.link_pose_array(run.q[k])[rows] for k in steps]).reshape(
                len(steps), len(links), 4, 4))
        for i, k in enumerate(steps):
            ns = round(float(t[k]) * 1e9)
            q = run.q[k]
            w.write_joint_state(ns, model.joint_names, q)
            w.write_encoded(tf, i)
            p, pd = run.records["p"][k], run.records["p_d"][k]
            qd = run.records["q_d"][k]
            T = np.eye(4)
            T[:3, :3] = quaternion.to_matrix(run.records["quat"][k])
            T[:3, 3] = p
            w.write_pose("/replay/ee_pose", ns, schemas.BASE_FRAME, T)
            if np.all(np.isfinite(pd)):
                Tr = np.eye(4)
                if np.all(np.isfinite(qd)):
                    Tr[:3, :3] = quaternion.to_matrix(qd)
                Tr[:3, 3] = pd
                w.write_pose("/replay/reference_pose", ns, schemas.BASE_FRAME, Tr)
                ref_pts.append(pd)
            path_pts.append(p)
            while f < len(frame_t) and frame_t[f] <= t[k] + 1e-12:
                fns = round(float(frame_t[f]) * 1e9)
                if f < len(run.obstacle_clouds):
                    w.write_pointcloud("/replay/obstacles", fns, schemas.BASE_FRAME,
                                       run.obstacle_clouds[f])
                if f < len(run.removed_clouds) and run.removed_clouds[f] is not None:
                    w.write_pointcloud("/replay/removed", fns, schemas.BASE_FRAME,
                                       run.removed_clouds[f])
                w.write_pointcloud("/replay/ee_path", fns, schemas.BASE_FRAME,
                                   np.array(path_pts).reshape(-1, 3))
                if ref_pts:
                    w.write_pointcloud("/replay/reference_path", fns, schemas.BASE_FRAME,
                                       np.array(ref_pts).reshape(-1, 3))
                f += 1
