"""Robot removal per frame: fast path vs brute force vs an open3d peer, 320×240 and 640×480.

Usage: .venv/bin/python benchmarks/bench_filter.py [--smoke] [--frames N] [--threads T]
       [--sizes 320x240,640x480] [--json]

The scene is rendered by pybullet (TinyRenderer, exact Kinect pinhole projection) from
the stand-in URDF at the experiments' camera placement (2.25 m in front, 0.96 m
high): the full 15-joint robot at seeded random configurations, a floor, a back wall
and a person-sized obstacle 0.3-0.6 m from the left arm; depth gets the Kinect noise
model and is stored as 16UC1 millimetres. Ground-truth labels come from pybullet's
segmentation mask.

Rows, per resolution and method (all on the same frames, in one run):
- removal: shapes at q + robot removal on the organised cloud (fast path), and the
  brute-force reference (every valid point against every shape, numpy);
- pipeline: depth → cloud (4.12) → removal → reach crop (§4.3.3), fast path
  (buffers reused) and brute force;
- peer: open3d RaycastingScene.compute_distance to the URDF's collision meshes placed
  at q, removing points within 2 cm of the robot's surface (the exact-geometry
  approach of mesh/body filters), on the same cloud.
- isolated points: the neighbour count of the isolated-point filter
  (``filtering.obstacles.neighbour_counts``, radius 8 cm, cap 3) on every valid
  point of the frame (wall, floor, robot and person: the worst case, no removal
  first); its "brute force" column is the exact reference, scipy's cKDTree
  ``query_ball_point(return_length=True)`` on the same points (the counts must
  be identical); recall: the share of non-robot points not rejected.
Times are ms per frame (median and 95th percentile); Mpts/s counts every pixel of
the frame. Recall/precision are against the ground-truth labels.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections.abc import Callable

import numba
import numpy as np
import pybullet as pb

from hri_tools.filtering import METHODS, RobotFilter
from hri_tools.filtering import fast as fast_path
from hri_tools.filtering import labels as lab
from hri_tools.filtering.accuracy import score, total
from hri_tools.filtering.obstacles import MIN_NEIGHBOURS, NEIGHBOUR_RADIUS, neighbour_counts
from hri_tools.filtering.reference import label_reference, robot_codes
from hri_tools.filtering.urdf_geometry import collision_geometry
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.robot import URDF_PATH, RobotModel, load_robot
from hri_tools.sensing import apply_noise, depth_to_cloud, depth_to_cloud_reference, to_millimetres
from hri_tools.sim.kinect import buffer_to_depth, projection_matrix, view_matrix

KINECT = PinholeCamera(640, 480, 575.8, 575.8, 314.5, 235.5)
PEER_DISTANCE = 0.02  # m from the collision surface removed by the open3d peer


def look_at(pos, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Optical frame (z forward, x right, y down) at ``pos`` facing ``target``."""
    pos = np.asarray(pos, dtype=float)
    z = np.asarray(target, dtype=float) - pos
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, pos
    return T


class Scene:
    """pybullet world: the stand-in, floor, wall and a person-sized obstacle."""

    def __init__(self, model: RobotModel) -> None:
        self.model = model
        self.cid = pb.connect(pb.DIRECT)
        self.body = pb.loadURDF(str(URDF_PATH), useFixedBase=True, physicsClientId=self.cid)
        self.joint, link_of = {}, {-1: model.root}
        for j in range(pb.getNumJoints(self.body, physicsClientId=self.cid)):
            info = pb.getJointInfo(self.body, j, physicsClientId=self.cid)
            self.joint[info[1].decode()] = j
            link_of[j] = info[12].decode()
        self.code = {k: model.links.index(v) + 1 for k, v in link_of.items()}
        self._box([0.5, 0.0, -0.01], [3.0, 3.0, 0.01])
        self._box([-1.6, 0.0, 1.5], [0.01, 3.0, 1.5])
        self.person = [self._box([0, 0, 0], [0.12, 0.2, 0.3]),
                       self._sphere(0.11), self._box([0, 0, 0], [0.3, 0.05, 0.05])]

    def _box(self, centre, half) -> int:
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=self.cid)
        return pb.createMultiBody(0, -1, vis, centre, physicsClientId=self.cid)

    def _sphere(self, r: float) -> int:
        vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=r, physicsClientId=self.cid)
        return pb.createMultiBody(0, -1, vis, [0, 0, 0], physicsClientId=self.cid)

    def place_person(self, near: np.ndarray, rng: np.random.Generator) -> None:
        """Torso, head and an outstretched arm 0.3-0.6 m from ``near``, toward the camera."""
        c = near + np.array([rng.uniform(0.3, 0.6), rng.uniform(-0.2, 0.2), 0.0])
        c[2] = max(c[2], 0.9)
        for b, off in zip(self.person, ([0.15, 0, -0.1], [0.15, 0, 0.32], [-0.12, 0, 0.1]),
                          strict=True):
            pb.resetBasePositionAndOrientation(b, list(c + off), [0, 0, 0, 1],
                                               physicsClientId=self.cid)

    def render(self, cam: PinholeCamera, T_bd: np.ndarray, q: np.ndarray,
               near: float = 0.05, far: float = 8.0) -> tuple[np.ndarray, np.ndarray]:
        """True depth (m) and ground-truth labels (0, link + 1, 1000 + k)."""
        for i, name in enumerate(self.model.joint_names):
            pb.resetJointState(self.body, self.joint[name], float(q[i]), physicsClientId=self.cid)
        W, H = cam.width, cam.height
        img = pb.getCameraImage(W, H, view_matrix(T_bd), projection_matrix(cam, near, far),
                                renderer=pb.ER_TINY_RENDERER,
                                flags=pb.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
                                physicsClientId=self.cid)
        buf = np.reshape(np.asarray(img[3], dtype=float), (H, W))
        seg = np.reshape(np.asarray(img[4], dtype=np.int64), (H, W))
        z = np.where(seg >= 0, buffer_to_depth(buf, near, far), 0.0)  # the sim's conversion
        gt = np.zeros((H, W), np.uint16)
        hit = seg >= 0
        obj = np.where(hit, seg & ((1 << 24) - 1), -1)
        link = np.where(hit, (seg >> 24) - 1, -2)
        for k, c in self.code.items():
            gt[(obj == self.body) & (link == k)] = c
        for i, b in enumerate(self.person):
            gt[obj == b] = 1000 + i
        return z, gt


class Open3dPeer:
    """Points within PEER_DISTANCE of the URDF collision meshes (open3d raycasting)."""

    def __init__(self, model: RobotModel) -> None:
        import open3d as o3d

        self.o3d, self.model = o3d, model
        self.meshes = []
        for p in collision_geometry(URDF_PATH):
            if p.kind == "box":
                m = o3d.geometry.TriangleMesh.create_box(*p.size)
                m.translate(-0.5 * np.asarray(p.size))
            elif p.kind == "cylinder":
                m = o3d.geometry.TriangleMesh.create_cylinder(p.size[0], p.size[1], 24)
            else:
                m = o3d.geometry.TriangleMesh.create_sphere(p.size[0], 12)
            m.transform(p.origin)
            self.meshes.append((p.link, np.asarray(m.vertices), np.asarray(m.triangles)))

    def removed(self, cloud, q: np.ndarray) -> np.ndarray:
        o3d = self.o3d
        poses = self.model.link_poses(q)
        scene = o3d.t.geometry.RaycastingScene()
        for link, v, t in self.meshes:
            T = poses[link]
            scene.add_triangles(o3d.core.Tensor((v @ T[:3, :3].T + T[:3, 3]).astype(np.float32)),
                                o3d.core.Tensor(t.astype(np.uint32)))
        pts = cloud.points[cloud.valid].astype(np.float32)
        d = scene.compute_distance(o3d.core.Tensor(pts)).numpy()
        out = np.zeros(cloud.shape, dtype=bool)
        out[cloud.valid] = d < PEER_DISTANCE
        return out


def _stats(ts: list[float]) -> tuple[float, float]:
    a = np.asarray(ts) * 1e3
    return float(np.median(a)), float(np.percentile(a, 95))


def _timed(fn: Callable[[], object], repeats: int, out: list[float]) -> object:
    res = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = fn()
        out.append(time.perf_counter() - t0)
    return res


def make_frames(model: RobotModel, cam: PinholeCamera, n: int, seed: int):
    """``n`` noisy 16UC1 frames with ground truth at the default placement."""
    rng = np.random.default_rng(seed)
    scene = Scene(model)
    T = look_at([2.25, 0.0, 0.96], [0.0, 0.0, 0.96])
    frames = []
    for _ in range(n):
        q = rng.uniform(model.lower, model.upper) * 0.6
        segs = model.segments(q)
        scene.place_person(segs.ends[segs.names.index("arm_left_link_4_u"), 1], rng)
        z, gt = scene.render(cam, T, q)
        depth = to_millimetres(apply_noise(z, rng))
        frames.append((depth, gt, q))
    pb.disconnect(scene.cid)
    return T, frames


def _brute(f: RobotFilter, frames, cam, T, n: int) -> tuple[list[float], list[float], list]:
    """Brute-force removal and pipeline times on the first ``n`` frames, and labels."""
    t_rm, t_pipe, labels = [], [], []
    for depth, _gt, q in frames[:n]:
        cloud = depth_to_cloud_reference(depth, cam, T)
        pts = cloud.points[cloud.valid]
        _timed(lambda q=q, pts=pts: robot_codes(f.shapes(q), pts), 1, t_rm)

        def brute(d=depth, q=q):
            c = depth_to_cloud_reference(d, cam, T)
            s = f.shapes(q)
            return label_reference(c, s, s.enlarged(f.reach_margin), f.workspace)

        labels.append(_timed(brute, 1, t_pipe))
    return t_rm, t_pipe, labels


def _fast(f: RobotFilter, frames, cam, T, repeats: int) -> tuple[list[float], list[float], list]:
    """Fast removal and pipeline times on every frame (each ``repeats`` times), labels."""
    t_rm, t_pipe, labels = [], [], []
    prev = f(frames[0][0], cam, T, frames[0][2])  # warm-up
    for depth, _gt, q in frames:
        cloud = depth_to_cloud(depth, cam, T)
        lbl = np.empty(cloud.shape, np.uint16)

        def removal(cloud=cloud, lbl=lbl, q=q):
            shapes = f.shapes(q)
            fast_path.initial_labels(cloud, lbl, f.threads)
            fast_path.remove_robot(cloud, lbl, shapes, cam, T, threads=f.threads)

        _timed(removal, repeats, t_rm)
        for _ in range(repeats):
            t0 = time.perf_counter()
            prev = f(depth, cam, T, q, out=prev)
            t_pipe.append(time.perf_counter() - t0)
        labels.append(prev.labels.copy())
    return t_rm, t_pipe, labels


def _isolated_rows(frames, cam: PinholeCamera, T, repeats: int, peer_frames: int,
                   size: str) -> list[dict]:
    """The row timing the isolated-point neighbour count: ours (removal_ms, also
    pipeline_ms: the count is the whole stage) and its exact reference, scipy's
    cKDTree (brute_ms, on the first ``peer_frames`` frames; counts must agree);
    recall: the share of the non-robot points (scene and person) kept."""
    from scipy.spatial import cKDTree

    nan = float("nan")
    clouds = [depth_to_cloud(d, cam, T) for d, _gt, _q in frames]
    pts = [np.ascontiguousarray(c.points[c.valid], dtype=float) for c in clouds]
    neighbour_counts(pts[0][:10], NEIGHBOUR_RADIUS, MIN_NEIGHBOURS)  # compile / load
    ours, theirs, kept, scene = [], [], 0, 0
    for k, (P, c, fr) in enumerate(zip(pts, clouds, frames, strict=True)):
        got = _timed(lambda P=P: neighbour_counts(P, NEIGHBOUR_RADIUS, MIN_NEIGHBOURS),
                     repeats, ours)
        gt = fr[1][c.valid]
        obstacle = (gt == 0) | (gt >= 1000)
        kept += int((got[obstacle] >= MIN_NEIGHBOURS).sum())
        scene += int(obstacle.sum())
        if k < peer_frames:
            def peer(P=P):
                n = cKDTree(P).query_ball_point(P, NEIGHBOUR_RADIUS, return_length=True)
                return np.minimum(n - 1, MIN_NEIGHBOURS)
            if not np.array_equal(got, _timed(peer, 1, theirs)):
                raise SystemExit("isolated-point count differs from scipy's cKDTree")
    n_pts = float(np.mean([len(p) for p in pts]))
    m, m95 = _stats(ours)
    ref = _stats(theirs)[0]
    return [dict(size=size, method=f"isolated points: neighbour grid, {n_pts:.0f} pts "
                 "(reference: scipy cKDTree)", threads=1, removal_ms=m, removal_p95=m95,
                 removal_mpts=n_pts / m / 1e3, brute_ms=ref, speedup=ref / m,
                 pipeline_ms=m, pipeline_p95=m95, pipeline_mpts=n_pts / m / 1e3,
                 pipeline_brute_ms=ref, recall=kept / scene if scene else nan, precision=nan,
                 false_removal=nan)]


def run(sizes: list[tuple[int, int]], n_frames: int, repeats: int, brute_frames: int,
        threads: list[int], seed: int = 0) -> list[dict]:
    """Rows of the table (see the module docstring)."""
    model = load_robot()
    peer = Open3dPeer(model)
    rows = []
    nan = float("nan")
    for w, h in sizes:
        cam = KINECT.scaled(w, h)
        T, frames = make_frames(model, cam, n_frames, seed)
        px = w * h
        for method in METHODS:
            b_rm, b_pipe, b_labels = _brute(RobotFilter(model, method), frames, cam, T,
                                            brute_frames)
            for n in threads:
                f = RobotFilter(model, method, threads=n)
                t_rm, t_pipe, labels = _fast(f, frames, cam, T, repeats)
                for a, b in zip(labels, b_labels, strict=False):
                    if not np.array_equal(a, b):
                        raise SystemExit(f"fast path differs from brute force ({method})")
                acc = total(score(lb, fr[1]) for lb, fr in zip(labels, frames, strict=True))
                rm, rm95 = _stats(t_rm)
                pp, pp95 = _stats(t_pipe)
                rows.append(dict(size=f"{w}x{h}", method=method, threads=n, removal_ms=rm,
                                 removal_p95=rm95, removal_mpts=px / rm / 1e3,
                                 brute_ms=_stats(b_rm)[0], speedup=_stats(b_rm)[0] / rm,
                                 pipeline_ms=pp, pipeline_p95=pp95, pipeline_mpts=px / pp / 1e3,
                                 pipeline_brute_ms=_stats(b_pipe)[0], recall=acc.recall,
                                 precision=acc.precision, false_removal=acc.false_removal_rate))
        t_peer, accs = [], []
        for depth, gt, q in frames[: max(brute_frames, 1)]:
            cloud = depth_to_cloud(depth, cam, T)
            removed = _timed(lambda c=cloud, q=q: peer.removed(c, q), 1, t_peer)
            pred = np.where(removed, 1, lab.KEPT).astype(np.uint16)
            pred[~cloud.valid] = lab.NO_READING
            accs.append(score(pred, gt))
        acc = total(accs)
        pm, pm95 = _stats(t_peer)
        rows.append(dict(size=f"{w}x{h}", method=f"peer: open3d, < {PEER_DISTANCE} m of mesh",
                         threads=0, removal_ms=pm, removal_p95=pm95, removal_mpts=px / pm / 1e3,
                         brute_ms=nan, speedup=nan, pipeline_ms=nan, pipeline_p95=nan,
                         pipeline_mpts=nan, pipeline_brute_ms=nan, recall=acc.recall,
                         precision=acc.precision, false_removal=acc.false_removal_rate))
        rows += _isolated_rows(frames, cam, T, repeats, max(brute_frames, 1), f"{w}x{h}")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--smoke", action="store_true", help="tiny run for CI (< 20 s)")
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=5, help="timed runs per frame (fast path)")
    ap.add_argument("--brute-frames", type=int, default=3, help="frames timed by brute force")
    ap.add_argument("--threads", default="1,2", help="kernel thread counts to measure")
    ap.add_argument("--sizes", default="320x240,640x480")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = ap.parse_args()
    threads = [int(t) for t in args.threads.split(",")]
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    if args.smoke:
        sizes, args.frames, args.repeats, args.brute_frames = [(80, 60)], 2, 2, 1
    load0 = os.getloadavg()[0]
    rows = run(sizes, args.frames, args.repeats, args.brute_frames, threads)  # type: ignore[arg-type]
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    print(f"# robot removal, 15-joint stand-in, {args.frames} frames × {args.repeats} runs "
          f"(brute force and peer: {args.brute_frames} frames)")
    print(f"# machine: {platform.machine()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, numba {numba.__version__}; load average "
          f"{load0:.2f} → {os.getloadavg()[0]:.2f}")
    print("| size | method | threads | removal ms (median / p95) | Mpts/s | brute force ms "
          "| × faster | depth→cloud→removal→crop ms (median / p95) | brute force ms | recall "
          "| precision |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['size']} | {r['method']} | {r['threads'] or '-'} "
              f"| {r['removal_ms']:.2f} / {r['removal_p95']:.2f} "
              f"| {r['removal_mpts']:.0f} | {r['brute_ms']:.0f} | {r['speedup']:.0f} "
              f"| {r['pipeline_ms']:.2f} / {r['pipeline_p95']:.2f} | {r['pipeline_brute_ms']:.0f} "
              f"| {r['recall']:.4f} | {r['precision']:.4f} |")


if __name__ == "__main__":
    main()
