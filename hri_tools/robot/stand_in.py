"""The DIA10 stand-in: kinematics of the Motoman SDA10F (ROS-Industrial
``motoman_sda10f_support``, BSD), written into our own URDF.

Choices of ours (see ``docs/robot.md``):

- the base frame is on the floor; the waist axis is 0.9 m up (a pedestal);
- the published rpy values 1.57 are taken as π/2 exactly; the tool0 yaw is the
  published −3.13;
- geometry is compound primitives (links, motor housings, flange, tool), not
  the filters' bounding shapes, so that the filters' error is measurable;
- a red calibration target sphere (r = 0.04 m) on the left tool, and a fixed
  ``tool_tip`` frame on each arm that ends the tool's bounding segment;
- a fixed ``torso_link_top`` frame between the shoulders ends the torso segment.

:func:`build_urdf` writes the URDF text; the shipped
``data/dia10_stand_in.urdf`` is its output (a test checks they agree).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

URDF_PATH = Path(__file__).with_name("data") / "dia10_stand_in.urdf"

PEDESTAL_HEIGHT = 0.9
TARGET_RADIUS = 0.04
TOOL_LENGTH = 0.08
TARGET_OFFSET = TOOL_LENGTH + TARGET_RADIUS  # target centre on the tool axis (m)
HALF_PI = math.pi / 2.0


@dataclass(frozen=True)
class ArmJoint:
    """One row of the SDA10F arm table (left arm; ``s`` flips signs for the right)."""

    name: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis_sign: int  # axis = (0, 0, axis_sign * s)
    limit: float
    velocity: float
    radius: float  # the link's radius for filters and avoidance (m)


ARM_TABLE: tuple[ArmJoint, ...] = (
    ArmJoint("joint_1_s", "link_1_s", (0.09996, 0.0275, 0.32214), (HALF_PI, 0, 0), -1,
             3.13, 2.95, 0.09),
    ArmJoint("joint_2_l", "link_2_l", (0, 0.0577, -0.2255), (-HALF_PI, 0, 0), -1,
             1.90, 2.95, 0.08),
    ArmJoint("joint_3_e", "link_3_e", (0, 0.1690, -0.0454), (HALF_PI, 0, 0), -1,
             2.95, 2.95, 0.08),
    ArmJoint("joint_4_u", "link_4_u", (0, -0.0085, -0.181), (-HALF_PI, 0, 0), 1,
             2.36, 2.95, 0.07),
    ArmJoint("joint_5_r", "link_5_r", (0, 0.1936, 0.0155), (HALF_PI, 0, 0), 1,
             3.13, 3.48, 0.07),
    ArmJoint("joint_6_b", "link_6_b", (0, 0.0080, -0.155), (-HALF_PI, 0, 0), 1,
             1.90, 3.48, 0.06),
    ArmJoint("joint_7_t", "link_7_t", (0, 0.168, -0.015), (HALF_PI, 0, 0), -1,
             3.13, 6.97, 0.05),
)
TORSO_LIMIT = 2.967
TORSO_VELOCITY = 2.269
TOOL0_RPY = (0.0, 0.0, -3.13)


def arm_joint_origin(row: ArmJoint, s: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Origin (xyz, rpy) of an arm joint for side ``s`` (+1 left, −1 right)."""
    x, y, z = row.xyz
    if row.name == "joint_1_s":
        return (x, y * s, z), (HALF_PI, 0.0, (s - 1) * HALF_PI)
    return (x, y, z), row.rpy


def joint_names() -> list[str]:
    """The 15 actuated joints in URDF order: waist, left arm, right arm."""
    names = ["torso_joint_b1"]
    for arm in ("arm_left", "arm_right"):
        names += [f"{arm}_{row.name}" for row in ARM_TABLE]
    return names


# --------------------------------------------------------------------------- URDF text

def _fmt(v: float) -> str:
    return repr(float(v)) if abs(v) > 1e-15 else "0"


def _v(xs: tuple[float, ...] | list[float] | np.ndarray) -> str:
    return " ".join(_fmt(x) for x in xs)


def _cyl_rpy(direction: np.ndarray) -> tuple[float, float, float]:
    """rpy turning a URDF cylinder's z axis onto ``direction``."""
    d = direction / np.linalg.norm(direction)
    pitch = math.atan2(math.hypot(d[0], d[1]), d[2])
    yaw = math.atan2(d[1], d[0])
    return (0.0, pitch, yaw)


def _inertial(mass: float, r: float, length: float) -> str:
    ixx = mass * (3 * r * r + length * length) / 12.0
    izz = mass * r * r / 2.0
    return (f'    <inertial><mass value="{_fmt(mass)}"/><origin xyz="0 0 0"/>'
            f'<inertia ixx="{ixx:.6g}" iyy="{ixx:.6g}" izz="{izz:.6g}" '
            f'ixy="0" ixz="0" iyz="0"/></inertial>\n')


def _shape(kind: str, xyz, rpy, size: str, material: str) -> str:
    geom = {"box": f'<box size="{size}"/>', "cylinder": f"<cylinder {size}/>",
            "sphere": f'<sphere radius="{size}"/>'}[kind]
    origin = f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>'
    return (f'    <visual>{origin}<geometry>{geom}</geometry>'
            f'<material name="{material}"/></visual>\n'
            f'    <collision>{origin}<geometry>{geom}</geometry></collision>\n')


def _link(name: str, body: str = "", inertial: str = "") -> str:
    # frame-only links get a negligible mass, so simulators add none of their own
    inertial = inertial or _inertial(1e-4, 0.005, 0.01)
    return f'  <link name="{name}">\n{inertial}{body}  </link>\n'


def _joint(name, kind, parent, child, xyz, rpy, axis=None, limit=None, velocity=None) -> str:
    s = f'  <joint name="{name}" type="{kind}">\n'
    s += f'    <parent link="{parent}"/><child link="{child}"/>\n'
    s += f'    <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>\n'
    if axis is not None:
        s += f'    <axis xyz="{_v(axis)}"/>\n'
        s += (f'    <limit lower="{_fmt(-limit)}" upper="{_fmt(limit)}" '
              f'velocity="{_fmt(velocity)}" effort="100"/>\n')
    return s + "  </joint>\n"


def _arm_links(arm: str, s: int) -> str:
    out = ""
    for i, row in enumerate(ARM_TABLE):
        link = f"{arm}_{row.child}"
        r = row.radius
        body = ""
        # motor housing: a cylinder along the joint axis (z of the link frame)
        body += _shape("cylinder", (0, 0, 0), (0, 0, 0),
                       f'radius="{_fmt(0.65 * r)}" length="{_fmt(1.3 * r)}"', "housing")
        if i + 1 < len(ARM_TABLE):
            nxt = np.array(arm_joint_origin(ARM_TABLE[i + 1], s)[0])
            length = float(np.linalg.norm(nxt))
            body += _shape("cylinder", nxt / 2, _cyl_rpy(nxt),
                           f'radius="{_fmt(0.6 * r)}" length="{_fmt(length)}"', "arm")
        else:
            length = 0.02
            body += _shape("cylinder", (0, 0, -0.01), (0, 0, 0),
                           'radius="0.045" length="0.02"', "flange")
        out += _link(link, body, _inertial(max(4.0 - 0.5 * i, 0.8), 0.6 * r, length))
    d = -1  # the flange faces along −z of link_7_t (and tool0) on both arms
    tool_body = _shape("box", (0, 0, d * TOOL_LENGTH / 2), (0, 0, 0),
                       f"0.06 0.06 {_fmt(TOOL_LENGTH)}", "tool")
    out += _link(f"{arm}_link_tool0", tool_body, _inertial(0.5, 0.03, TOOL_LENGTH))
    out += _link(f"{arm}_tool_tip")
    if s == 1:
        out += _link(f"{arm}_target",
                     _shape("sphere", (0, 0, 0), (0, 0, 0), _fmt(TARGET_RADIUS), "target"),
                     _inertial(0.05, TARGET_RADIUS, 2 * TARGET_RADIUS))
    return out


def _arm_joints(arm: str, s: int) -> str:
    out = ""
    parent = "torso_link_b1"
    for row in ARM_TABLE:
        xyz, rpy = arm_joint_origin(row, s)
        child = f"{arm}_{row.child}"
        out += _joint(f"{arm}_{row.name}", "revolute", parent, child, xyz, rpy,
                      (0, 0, row.axis_sign * s), row.limit, row.velocity)
        parent = child
    out += _joint(f"{arm}_joint_7_tool0", "fixed", parent, f"{arm}_link_tool0",
                  (0, 0, 0), TOOL0_RPY)
    d = -1  # outward, as for the tool body
    out += _joint(f"{arm}_joint_tool_tip", "fixed", f"{arm}_link_tool0", f"{arm}_tool_tip",
                  (0, 0, d * TARGET_OFFSET), (0, 0, 0))
    if s == 1:
        out += _joint(f"{arm}_joint_target", "fixed", f"{arm}_link_tool0", f"{arm}_target",
                      (0, 0, d * TARGET_OFFSET), (0, 0, 0))
    return out


def build_urdf() -> str:
    """The stand-in URDF as text (deterministic)."""
    h = PEDESTAL_HEIGHT
    top = (0.09996, 0.0, 0.32214)
    materials = (
        '  <material name="pedestal"><color rgba="0.35 0.35 0.38 1"/></material>\n'
        '  <material name="torso"><color rgba="0.55 0.6 0.7 1"/></material>\n'
        '  <material name="arm"><color rgba="0.2 0.35 0.75 1"/></material>\n'
        '  <material name="housing"><color rgba="0.15 0.2 0.45 1"/></material>\n'
        '  <material name="flange"><color rgba="0.6 0.6 0.6 1"/></material>\n'
        '  <material name="tool"><color rgba="0.25 0.25 0.25 1"/></material>\n'
        '  <material name="target"><color rgba="1 0 0 1"/></material>\n'
    )
    base_body = _shape("box", (0, 0, h / 2), (0, 0, 0), f"0.26 0.26 {_fmt(h)}", "pedestal")
    torso_body = (_shape("box", (0.05, 0, 0.16), (0, 0, 0), "0.16 0.18 0.30", "torso")
                  + _shape("cylinder", (0, 0, 0.03), (0, 0, 0),
                           'radius="0.13" length="0.06"', "housing"))
    s = '<?xml version="1.0"?>\n'
    s += "<!-- Generated by hri_tools.robot.stand_in.build_urdf(); do not edit by hand. -->\n"
    s += '<robot name="dia10_stand_in">\n' + materials
    s += _link("base_link", base_body, _inertial(50.0, 0.2, h))
    s += _link("torso_link_b1", torso_body, _inertial(15.0, 0.12, 0.32))
    s += _link("torso_link_top")
    s += _joint("torso_joint_b1", "revolute", "base_link", "torso_link_b1", (0, 0, h),
                (0, 0, 0), (0, 0, 1), TORSO_LIMIT, TORSO_VELOCITY)
    s += _joint("torso_joint_top", "fixed", "torso_link_b1", "torso_link_top", top, (0, 0, 0))
    for arm, side in (("arm_left", 1), ("arm_right", -1)):
        s += _arm_links(arm, side)
        s += _arm_joints(arm, side)
    return s + "</robot>\n"


def write_urdf(path: Path = URDF_PATH) -> Path:
    """Write :func:`build_urdf` to ``path`` (the shipped file by default)."""
    path.write_text(build_urdf())
    return path
