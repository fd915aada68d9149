"""Render the DIA10 stand-in with pybullet's software renderer (docs/img/robot.png).

Usage: .venv/bin/python scripts/render_robot.py [OUT.png]
The left arm is at the start configuration that reaches p_0 (found by IK).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pybullet as pb

from hri_tools.robot import URDF_PATH, load_robot, solve_ik


def main(out: Path) -> None:
    robot = load_robot()
    chain = robot.chain("arm_left")
    q = np.zeros(robot.n)
    res = solve_ik(chain, [0.816, 0.656, 1.337], np.zeros(chain.n), centering=1.0,
                   max_iter=3000)
    q[robot.chain_indices("arm_left")] = res.q
    q[robot.joint_index("arm_right_joint_2_l")] = 0.6
    q[robot.joint_index("arm_right_joint_4_u")] = -0.9
    cid = pb.connect(pb.DIRECT)
    body = pb.loadURDF(str(URDF_PATH), useFixedBase=True, physicsClientId=cid)
    names = {pb.getJointInfo(body, j, physicsClientId=cid)[1].decode(): j
             for j in range(pb.getNumJoints(body, physicsClientId=cid))}
    for i, name in enumerate(robot.joint_names):
        pb.resetJointState(body, names[name], q[i], physicsClientId=cid)
    plane = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[1.5, 1.5, 0.001],
                                 rgbaColor=[0.85, 0.85, 0.82, 1], physicsClientId=cid)
    pb.createMultiBody(0, -1, plane, [0.3, 0, -0.001], physicsClientId=cid)
    w, h = 960, 720
    view = pb.computeViewMatrix([2.6, 1.6, 1.9], [0.2, 0.1, 0.9], [0, 0, 1])
    proj = pb.computeProjectionMatrixFOV(45, w / h, 0.1, 10)
    img = pb.getCameraImage(w, h, view, proj, renderer=pb.ER_TINY_RENDERER,
                            lightDirection=[1, 1, 2], shadow=1, physicsClientId=cid)
    rgb = np.reshape(np.asarray(img[2], dtype=np.uint8), (h, w, 4))[:, :, :3]
    pb.disconnect(cid)
    fig, ax = plt.subplots(figsize=(w / 100, h / 100), dpi=100)
    ax.imshow(rgb)
    ax.set_axis_off()
    ax.set_title("DIA10 stand-in: left arm at p_0 = [0.816, 0.656, 1.337] m (red: target)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/img/robot.png"))
