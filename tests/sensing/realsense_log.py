"""Twin depth logs of one ray-cast scene, written as ROS drivers write them.

A pybullet scene (floor, wall, boxes, spheres, the stand-in robot at a seeded
configuration and the KUKA iiwa of ``pybullet_data``) is ray-cast (``rayTestBatch``)
along each pixel's true ray, so the depth of every pixel is exact. Twin A ("plain")
is a pinhole camera (D = 0) with 32FC1 metres on our default topics and
``/tf_static`` base_link → camera_depth_optical_frame. Twin B ("RealSense") has the
realsense2_camera topics, its TF chain base_link → camera_link → camera_depth_frame
→ camera_depth_optical_frame, 16UC1 with a depth scale of 0.25 mm (an L515's) and a
plumb_bob distortion with D ≠ 0, its pixels cast along the *distorted* rays (found
here by OpenCV's own fixed-point iteration, not by
:mod:`hri_tools.geometry.distortion`). Both have /joint_states and are written by
the official ``mcap`` writer with ``mcap_ros2`` (message definitions from rosbags'
typestore), as rosbag2 would.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data
from mcap_ros2.writer import Writer
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

from hri_tools.robot import URDF_PATH, load_robot

W, H = 320, 240
K = (300.0, 301.0, 161.3, 118.7)  # fx, fy, cx, cy (px), both twins
PLUMB_BOB = (0.12, -0.25, 0.001, -0.0008, 0.09)  # k1, k2, t1, t2, k3
L515_SCALE = 0.00025  # m per unit
#: a strong barrel plumb_bob: r (1 − 0.5 r²) peaks at r = √(2/3), r_d = 0.5443, inside
#: this image (its corners are at r_d ≈ 0.67): the pixels past it have no ray
FOLDING_D = (-0.5, 0.0, 0.0, 0.0, 0.0)
#: realsense2_camera's camera_depth_frame → camera_depth_optical_frame rotation (x, y, z, w)
OPTICAL_QUAT = (-0.5, 0.5, -0.5, 0.5)
#: camera_link → camera_depth_frame (a translation, as the driver publishes it)
LINK_TO_DEPTH = np.array([0.0, -0.0115, 0.0004])
CAMERA_POS = (2.2, 0.45, 1.3)
CAMERA_TARGET = (0.0, 0.0, 0.8)
FAR = 6.0  # m, how far the rays are cast
STAMP_NS = 1_700_000_000_000_000_000
#: rays per rayTestBatch call (a call returns at most MAX_RAY_INTERSECTION_BATCH_SIZE − 1)
BATCH = 8192


def look_at(pos, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Pose of an optical frame (z forward, x right, y down) at ``pos`` facing ``target``."""
    pos = np.asarray(pos, dtype=float)
    z = np.asarray(target, dtype=float) - pos
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, pos
    return T


def opencv_distort(x: np.ndarray, y: np.ndarray, d) -> tuple[np.ndarray, np.ndarray]:
    """plumb_bob as OpenCV's documentation writes it (cv::projectPoints)."""
    k1, k2, p1, p2, k3 = d
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    return (x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
            y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)


def opencv_undistort(xd: np.ndarray, yd: np.ndarray, d, iters: int = 200
                     ) -> tuple[np.ndarray, np.ndarray]:
    """OpenCV's fixed-point iteration (cvUndistortPointsInternal), checked to converge."""
    k1, k2, p1, p2, k3 = d
    x, y = xd.copy(), yd.copy()
    for _ in range(iters):
        r2 = x * x + y * y
        icdist = 1 / (1 + ((k3 * r2 + k2) * r2 + k1) * r2)
        dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        x, y = (xd - dx) * icdist, (yd - dy) * icdist
    fx, fy = opencv_distort(x, y, d)
    assert max(np.abs(fx - xd).max(), np.abs(fy - yd).max()) < 1e-12
    return x, y


def pixel_rays(d=None) -> np.ndarray:
    """(H, W, 3) optical-frame directions (x/z, y/z, 1) of every pixel centre; with D,
    the rays the distortion maps onto the pixel centres."""
    fx, fy, cx, cy = K
    v, u = np.mgrid[0:H, 0:W].astype(float)
    x, y = (u - cx) / fx, (v - cy) / fy
    if d is not None:
        x, y = opencv_undistort(x, y, d)
    return np.stack([x, y, np.ones_like(x)], -1)


@dataclass(frozen=True)
class Cast:
    """The ray-cast truth of one camera: depth z (m, 0 = miss), base-frame hit points
    (NaN on a miss), the body hit (−1 = none), its link and the surface normal."""

    z: np.ndarray
    points: np.ndarray
    body: np.ndarray
    link: np.ndarray
    normal: np.ndarray


class RayScene:
    """Boxes, spheres, a floor, a wall and a KUKA iiwa in a pybullet DIRECT client."""

    def __init__(self) -> None:
        self.cid = pb.connect(pb.DIRECT)
        self.spheres: list[int] = []
        self.boxes: list[int] = []
        c = self.cid
        self._box([0.5, 0.0, -0.01], [3.0, 3.0, 0.01])  # floor
        self._box([-1.2, 0.0, 1.5], [0.01, 3.0, 1.5])  # wall
        self._box([0.7, -0.35, 0.3], [0.2, 0.15, 0.3], yaw=0.4)
        self._box([0.25, 0.55, 0.95], [0.1, 0.12, 0.08], yaw=-0.7, pitch=0.3)
        self._sphere([0.9, 0.45, 0.55], 0.2)
        self._sphere([-0.3, -0.7, 1.25], 0.25)
        self.kuka = pb.loadURDF(str(Path(pybullet_data.getDataPath()) / "kuka_iiwa/model.urdf"),
                                [-0.7, -0.9, 0.0], useFixedBase=True, physicsClientId=c)
        for j, q in enumerate([0.3, 0.6, 0.0, -1.2, 0.2, 0.8, 0.0]):
            pb.resetJointState(self.kuka, j, q, physicsClientId=c)
        # the stand-in, what `hri filter` removes, at a seeded configuration
        model = load_robot()
        self.joint_names = list(model.joint_names)
        self.q = np.random.default_rng(5).uniform(model.lower, model.upper) * 0.5
        self.robot = pb.loadURDF(str(URDF_PATH), useFixedBase=True, physicsClientId=c)
        index = {pb.getJointInfo(self.robot, j, physicsClientId=c)[1].decode(): j
                 for j in range(pb.getNumJoints(self.robot, physicsClientId=c))}
        for name, q in zip(self.joint_names, self.q, strict=True):
            pb.resetJointState(self.robot, index[name], float(q), physicsClientId=c)

    def _box(self, centre, half, yaw: float = 0.0, pitch: float = 0.0) -> None:
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half), physicsClientId=self.cid)
        q = pb.getQuaternionFromEuler([0.0, pitch, yaw])
        self.boxes.append(pb.createMultiBody(0, col, -1, list(centre), q,
                                             physicsClientId=self.cid))

    def _sphere(self, centre, r: float) -> None:
        col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=r, physicsClientId=self.cid)
        self.spheres.append(pb.createMultiBody(0, col, -1, list(centre),
                                               physicsClientId=self.cid))

    def cast(self, T_bo: np.ndarray, rays: np.ndarray) -> Cast:
        """Cast every pixel's ray (optical-frame directions (H, W, 3), z = 1) from the
        camera at pose ``T_bo`` in the base (world) frame."""
        o = T_bo[:3, 3]
        dirs = rays.reshape(-1, 3) @ T_bo[:3, :3].T
        to = o + FAR * dirs
        hits = []
        for s in range(0, len(to), BATCH):
            chunk = to[s:s + BATCH]
            hits += pb.rayTestBatch([list(o)] * len(chunk), chunk.tolist(), numThreads=1,
                                    physicsClientId=self.cid)
        assert len(hits) == len(to)
        body = np.array([h[0] for h in hits])
        link = np.array([h[1] for h in hits])
        frac = np.array([h[2] for h in hits])
        normal = np.array([h[4] for h in hits], dtype=float)
        hit = body >= 0
        z = np.where(hit, frac * FAR, 0.0)  # along the optical axis: the rays have z = 1
        pts = np.where(hit[:, None], o + z[:, None] * dirs, np.nan)
        return Cast(z.reshape(H, W), pts.reshape(H, W, 3), body.reshape(H, W),
                    link.reshape(H, W), normal.reshape(H, W, 3))

    def close(self) -> None:
        pb.disconnect(self.cid)


def _stamp(t_ns: int) -> dict:
    return {"sec": int(t_ns // 1_000_000_000), "nanosec": int(t_ns % 1_000_000_000)}


def _transform(parent: str, child: str, T: np.ndarray) -> dict:
    x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
    return {"header": {"stamp": _stamp(STAMP_NS), "frame_id": parent}, "child_frame_id": child,
            "transform": {"translation": dict(zip("xyz", map(float, T[:3, 3]), strict=True)),
                          "rotation": {"x": float(x), "y": float(y), "z": float(z),
                                       "w": float(w)}}}


@dataclass(frozen=True)
class Twin:
    """What one log holds: topics, frame, TF edges, the image, D."""

    path: Path
    depth_topic: str
    info_topic: str
    frame_id: str
    tf: list[tuple[str, str, np.ndarray]]
    encoding: str
    data: np.ndarray
    d: tuple[float, ...]
    joint_names: list[str]
    q: np.ndarray


def write_twin(twin: Twin, n_frames: int = 2) -> Path:
    """Write a twin as an MCAP file: /tf_static first, then ``n_frames`` × (camera_info,
    image) at 10 Hz, with /joint_states (the scene's q) every 10 ms from 50 ms before
    the first frame to 50 ms after the last, in log-time order."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    fx, fy, cx, cy = K
    with open(twin.path, "wb") as f:
        w = Writer(f)
        schemas = {name: w.register_msgdef(name, ts.generate_msgdef(name, ros_version=2)[0])
                   for name in ("tf2_msgs/msg/TFMessage", "sensor_msgs/msg/CameraInfo",
                                "sensor_msgs/msg/Image", "sensor_msgs/msg/JointState")}
        t0 = STAMP_NS - 50_000_000
        w.write_message("/tf_static", schemas["tf2_msgs/msg/TFMessage"],
                        {"transforms": [_transform(p, c, T) for p, c, T in twin.tf]},
                        log_time=t0, publish_time=t0)
        item = twin.data.dtype.itemsize
        frames = [STAMP_NS + i * 100_000_000 for i in range(n_frames)]
        for t in range(t0, frames[-1] + 50_000_001, 10_000_000):
            w.write_message("/joint_states", schemas["sensor_msgs/msg/JointState"], {
                "header": {"stamp": _stamp(t), "frame_id": ""}, "name": twin.joint_names,
                "position": [float(v) for v in twin.q], "velocity": [], "effort": []},
                log_time=t, publish_time=t)
            if t not in frames:
                continue
            header = {"stamp": _stamp(t), "frame_id": twin.frame_id}
            w.write_message(twin.info_topic, schemas["sensor_msgs/msg/CameraInfo"], {
                "header": header, "height": H, "width": W, "distortion_model": "plumb_bob",
                "d": list(twin.d), "k": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
                "r": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
                "p": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
                "binning_x": 0, "binning_y": 0,
                "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0,
                        "do_rectify": False}}, log_time=t, publish_time=t)
            w.write_message(twin.depth_topic, schemas["sensor_msgs/msg/Image"], {
                "header": header, "height": H, "width": W, "encoding": twin.encoding,
                "is_bigendian": 0, "step": W * item,
                "data": np.ascontiguousarray(twin.data).tobytes()}, log_time=t, publish_time=t)
        w.finish()
    return twin.path


@dataclass(frozen=True)
class Twins:
    """Both logs with their ray-cast truth and the optical frame's pose."""

    plain: Path
    realsense: Path
    truth_plain: Cast
    truth_realsense: Cast
    T_bo: np.ndarray
    #: the floor (z = 0) and the wall (x = −1.19): pybullet hits them exactly; on the
    #: other bodies its hits (a convex cast) lie within ~1 mm of the surface
    floor: int
    wall: int
    #: twin B's image and TF with :data:`FOLDING_D` in its CameraInfo (for the report of
    #: the pixels without a ray; its depths are B's, not cast along that lens's rays)
    folded: Path


def make_twins(folder: Path, scene: RayScene) -> Twins:
    """Cast the scene for both cameras and write the two logs into ``folder``."""
    T_bo = look_at(CAMERA_POS, CAMERA_TARGET)
    a = scene.cast(T_bo, pixel_rays())
    b = scene.cast(T_bo, pixel_rays(PLUMB_BOB))
    T_do = np.eye(4)
    T_do[:3, :3] = Rotation.from_quat(OPTICAL_QUAT).as_matrix()
    T_ld = np.eye(4)
    T_ld[:3, 3] = LINK_TO_DEPTH
    T_bl = T_bo @ np.linalg.inv(T_ld @ T_do)
    plain = write_twin(Twin(folder / "plain.mcap", "/camera/depth/image_raw",
                            "/camera/depth/camera_info", "camera_depth_optical_frame",
                            [("base_link", "camera_depth_optical_frame", T_bo)], "32FC1",
                            a.z.astype(np.float32), (0.0,) * 5, scene.joint_names, scene.q))
    raw = np.rint(b.z / L515_SCALE).astype(np.uint16)
    realsense = write_twin(Twin(folder / "realsense.mcap", "/camera/depth/image_rect_raw",
                                "/camera/depth/camera_info", "camera_depth_optical_frame",
                                [("base_link", "camera_link", T_bl),
                                 ("camera_link", "camera_depth_frame", T_ld),
                                 ("camera_depth_frame", "camera_depth_optical_frame", T_do)],
                                "16UC1", raw, PLUMB_BOB, scene.joint_names, scene.q))
    folded = write_twin(Twin(folder / "folded.mcap", "/camera/depth/image_rect_raw",
                             "/camera/depth/camera_info", "camera_depth_optical_frame",
                             [("base_link", "camera_depth_optical_frame", T_bo)], "16UC1",
                             raw, FOLDING_D, scene.joint_names, scene.q))
    return Twins(plain, realsense, a, b, T_bo, scene.boxes[0], scene.boxes[1], folded)
