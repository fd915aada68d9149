"""Every URDF link frame of a robot as pybullet places it (an FK independent of
hri_tools), for the tests of the robot's TF tree in the logs we write."""

from __future__ import annotations

import numpy as np
import pybullet as pb


def _pose(position, quaternion) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.array(pb.getMatrixFromQuaternion(quaternion)).reshape(3, 3)
    T[:3, 3] = position
    return T


class BulletFrames:
    """The URDF at ``path`` loaded (fixed base) in a DIRECT client of its own."""

    def __init__(self, path: str) -> None:
        self.cid = pb.connect(pb.DIRECT)
        self.body = pb.loadURDF(str(path), useFixedBase=True, physicsClientId=self.cid)
        self.root = pb.getBodyInfo(self.body, physicsClientId=self.cid)[0].decode()
        self.joint: dict[str, int] = {}  # joint name -> pybullet index
        self.link: dict[str, int] = {}  # child link name -> the same index
        for i in range(pb.getNumJoints(self.body, physicsClientId=self.cid)):
            info = pb.getJointInfo(self.body, i, physicsClientId=self.cid)
            self.joint[info[1].decode()] = i
            self.link[info[12].decode()] = i

    def frames(self, q: dict[str, float]) -> dict[str, np.ndarray]:
        """Pose (4×4) of every link's URDF frame in the root link's frame with the joints
        at ``q`` (name → rad or m): getLinkState's worldLinkFrame (indices 4, 5, not
        the inertial frame at 0, 1), the root's URDF frame being the base's inertial
        pose times the inverse of its local inertial frame."""
        for name, v in q.items():
            pb.resetJointState(self.body, self.joint[name], float(v), physicsClientId=self.cid)
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        dyn = pb.getDynamicsInfo(self.body, -1, physicsClientId=self.cid)
        T_wr = _pose(pos, orn) @ np.linalg.inv(_pose(dyn[3], dyn[4]))
        T_rw = np.linalg.inv(T_wr)
        out = {self.root: np.eye(4)}
        for link, i in self.link.items():
            st = pb.getLinkState(self.body, i, computeForwardKinematics=True,
                                 physicsClientId=self.cid)
            out[link] = T_rw @ _pose(st[4], st[5])
        return out

    def close(self) -> None:
        pb.disconnect(self.cid)
