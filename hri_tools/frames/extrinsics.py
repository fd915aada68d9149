"""Where the camera pose T_bd (the depth image's frame in the robot's root link) comes
from, in this order: a given matrix (an extrinsics file from ``hri calibrate``), the
log's TF tree (``/tf_static``, then with ``/tf``: :mod:`tf_tree`, robot links by FK
at the frame's joint state), or the log's ``/ground_truth/camera_pose`` (our sim
logs: the nearest pose within the tolerance). With none of them, an error naming
the frame, the topic and the frames the tree has: never an identity fallback.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hri_tools.frames.errors import FramesError
from hri_tools.frames.tf_tree import Chain, PoseAt, TfTree, edge_series, shared_edge
from hri_tools.logs import DEFAULT_TOLERANCE_NS, schemas
from hri_tools.logs.frames import JOINT_MARGIN_NS

if TYPE_CHECKING:
    from hri_tools.logs import LogReader
    from hri_tools.robot import RobotModel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Extrinsics:
    """T_bd per frame: one matrix (``T_bd``), a TF chain (``chain``, its robot link placed
    by FK), or a pose per stamp (``stamps_ns``, ``poses``: ground truth). ``source``:
    "file", "tf_static" (a constant chain), "tf" or "ground_truth"; ``frame``: the
    image frame_id a TF chain ends at ("" for the other sources)."""

    source: str
    detail: str
    T_bd: Array | None = None
    stamps_ns: NDArray[np.int64] | None = None
    poses: Array | None = None
    tolerance_ns: int = DEFAULT_TOLERANCE_NS
    chain: Chain | None = None
    model: RobotModel | None = None
    frame: str = ""

    def at(self, stamp_ns: int, q: Array | None = None) -> PoseAt:
        """T_bd for a frame at ``stamp_ns`` with joint state ``q`` (model order; needed
        when the chain starts at a moving link), or None with the reason."""
        if self.T_bd is not None:
            return PoseAt(self.T_bd, "")
        if self.chain is not None:
            pose = self.chain.at(stamp_ns, self.tolerance_ns)
            if pose.T is None or self.model is None or self.chain.link == self.model.root:
                return pose
            if q is None:
                return PoseAt(None, f"no joint state to place {self.chain.link}")
            i = self.model.tree_links.index(self.chain.link)
            return PoseAt(self.model.link_pose_array(q)[i] @ pose.T, "")
        assert self.stamps_ns is not None and self.poses is not None
        i = int(np.searchsorted(self.stamps_ns, stamp_ns))
        best = None
        for j in (i - 1, i):
            if 0 <= j < len(self.stamps_ns):
                dt = abs(int(self.stamps_ns[j]) - stamp_ns)
                if dt <= self.tolerance_ns and (best is None or dt < best[0]):
                    best = (dt, j)
        if best is None:
            return PoseAt(None, f"no {self.source} pose within {self.tolerance_ns / 1e6:g} ms")
        return PoseAt(self.poses[best[1]], "")


def file_extrinsics(T_bd: Array, detail: str) -> Extrinsics:
    """A fixed T_bd (4×4, depth optical frame in the root link), e.g. from a file."""
    return Extrinsics("file", detail, T_bd=np.asarray(T_bd, dtype=float))


def tf_tree(reader: LogReader, *, dynamic: bool, start_ns: int | None = None,
            end_ns: int | None = None, robot_links: Iterable[str] = ()) -> TfTree:
    """The log's TF tree: every ``/tf_static`` message (latest per edge wins), and when
    ``dynamic`` the ``/tf`` samples logged in [start_ns, end_ns) widened by a second
    (edges between two ``robot_links`` are not kept: FK places those). A pair of frames
    on both topics (either direction): :class:`FramesError` naming the edge."""
    static = reader.tf_static()
    series = {}
    if dynamic and schemas.TF_TOPIC in reader.topics:
        lo = None if start_ns is None else start_ns - JOINT_MARGIN_NS
        hi = None if end_ns is None else end_ns + JOINT_MARGIN_NS
        links = set(robot_links)
        samples: dict[tuple[str, str], list[tuple[int, Array]]] = {}
        for transforms in reader.tf(lo, hi):
            for tr in transforms:
                if tr.parent in links and tr.child in links:
                    continue
                samples.setdefault((tr.parent, tr.child), []).append((tr.stamp_ns, tr.T))
        series = {k: edge_series(*k, v) for k, v in samples.items()}
    both = shared_edge(static, series)
    if both is not None:
        raise FramesError(f"{reader.path}: TF edge {both[0]} → {both[1]} is on both "
                          f"{schemas.TF_STATIC_TOPIC} and {schemas.TF_TOPIC}: which one holds "
                          "is ambiguous", path=reader.path, topic=schemas.TF_TOPIC, frame=both[1])
    return TfTree(static, series)


def static_pose(reader: LogReader, parent: str, child: str) -> Array | None:
    """Pose of ``child`` in ``parent`` composed over ``/tf_static`` (any chain of edges,
    e.g. a RealSense's colour → camera_link → depth), None when not linked."""
    chain = TfTree(reader.tf_static()).chain(child, (parent,))
    return None if chain is None else chain.constant


def _chain_detail(chain: Chain, root: str, tf: bool) -> str:
    via = "" if chain.link == root else f"{root} → {chain.link} by FK, then "
    what = "/tf_static + /tf" if tf else "/tf_static"
    return f"{via}{what} {' → '.join(chain.path)}"


def log_extrinsics(reader: LogReader, model: RobotModel | None = None,
                   frame_id: str | None = None, topic: str = schemas.DEPTH_TOPIC, *,
                   tolerance_ns: int = DEFAULT_TOLERANCE_NS, start_ns: int | None = None,
                   end_ns: int | None = None) -> Extrinsics:
    """T_bd of the depth images of ``topic`` (header ``frame_id``; None: the first
    image's) from the log: the TF chain from the robot (``model``; None: the default
    robot) to ``frame_id`` (``/tf`` read only when ``/tf_static`` alone does not link
    them; its samples logged in [start_ns, end_ns) ± 1 s), else
    ``/ground_truth/camera_pose``, else :class:`FramesError`."""
    if model is None:
        from hri_tools.robot import load_robot

        model = load_robot()
    if frame_id is None:
        frame_id = next((str(m.frame_id) for _, m in reader.decoded(topic)), "")
    if not frame_id:
        raise FramesError(f"{reader.path}: no extrinsics: {topic}: the depth images have an "
                          "empty frame_id: the camera cannot be placed through TF (give "
                          "--extrinsics FILE)", path=reader.path, topic=topic)
    links = model.tree_links
    tree = tf_tree(reader, dynamic=False)
    chain = tree.chain(frame_id, links)
    used_tf = False
    if chain is None and schemas.TF_TOPIC in reader.topics:
        tree = tf_tree(reader, dynamic=True, start_ns=start_ns, end_ns=end_ns,
                       robot_links=links)
        chain = tree.chain(frame_id, links)
        used_tf = True
    if chain is not None and not used_tf and schemas.TF_TOPIC in reader.topics:
        # /tf_static alone links the camera: /tf (its first seconds) must not hold an
        # edge of /tf_static too, which would leave it ambiguous (tf_tree raises)
        s0 = reader.start_ns if start_ns is None else start_ns
        tf_tree(reader, dynamic=True, start_ns=s0, end_ns=s0, robot_links=links)
    if chain is not None:
        const = chain.constant
        if const is not None and chain.link == model.root:
            return Extrinsics("tf_static", _chain_detail(chain, model.root, False), T_bd=const,
                              frame=frame_id)
        return Extrinsics("tf", _chain_detail(chain, model.root, used_tf and bool(chain.dynamic)),
                          tolerance_ns=tolerance_ns, chain=chain, model=model, frame=frame_id)
    gt = schemas.GT_CAMERA_POSE_TOPIC
    if gt in reader.topics:
        series = reader.poses(gt)
        if len(series.stamps_ns):
            if series.frame_id not in ("", model.root):
                raise FramesError(f"{reader.path}: {gt} is in frame {series.frame_id!r}, "
                                  f"expected {model.root}", path=reader.path, topic=gt)
            order = np.argsort(series.stamps_ns, kind="stable")
            return Extrinsics("ground_truth", gt, stamps_ns=series.stamps_ns[order],
                              poses=series.poses[order], tolerance_ns=tolerance_ns)
    known = tree.frames
    shown = ", ".join(known[:30]) + (f", ... ({len(known)} frames)" if len(known) > 30 else "")
    why = "is not in the TF tree" if frame_id not in known else \
        f"is not linked to the robot's links ({model.root} ...) in the TF tree"
    raise FramesError(f"{reader.path}: no extrinsics: frame {frame_id!r} of {topic} {why} (frames: "
                      f"{shown or 'none'}); give --extrinsics FILE (from `hri calibrate`)",
                      path=reader.path, topic=topic, frame=frame_id)
