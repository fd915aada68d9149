# Scenario exp2: Experiment 2: 4 rectangle waypoints while the operator keeps approaching
# Fields: docs/simulation.md. Lengths in m, angles in rad, times in s, base frame.
name: exp2
description: "Experiment 2: 4 rectangle waypoints while the operator keeps approaching"
source: "dissertation 4.4, Figs. 4.17-4.21"
duration: 20.0
# Start configuration (rad), every joint ≥ 75% of its half-range from its limits.
# Left arm: numerical IK (hri_tools.sim.poses.start_configuration) for tool0 at p0
# with the tool (−z of tool0) pointing forward (+x, toward the camera); the right
# arm holds the mirror image of the left one.
q0:
  torso_joint_b1: -0.165218601
  arm_left_joint_1_s: -0.351359243
  arm_left_joint_2_l: 0.458738406
  arm_left_joint_3_e: 0.291986007
  arm_left_joint_4_u: -0.563269693
  arm_left_joint_5_r: -0.262569766
  arm_left_joint_6_b: -0.425141012
  arm_left_joint_7_t: 0.182810995
  arm_right_joint_1_s: -0.351359243
  arm_right_joint_2_l: 0.458738406
  arm_right_joint_3_e: 0.291986007
  arm_right_joint_4_u: -0.563269693
  arm_right_joint_5_r: -0.262569766
  arm_right_joint_6_b: -0.425141012
  arm_right_joint_7_t: 0.182810995
p0: [0.816, 0.656, 1.337]   # initial EE position (dissertation 3.3 and 4.4)
chain: arm_left             # waist + left arm, n = 8
task:
  type: waypoints
  control: pose
  avoidance: [links, ee]
  # Rectangle in the vertical plane x = 0.816 m (facing the camera), 0.25 m wide
  # (toward the robot's centre, −y) and 0.20 m tall (down), starting and ending
  # at p0. Sizes are not printed in the dissertation: chosen so that the left
  # arm stays ≥ 45% of each joint's half-range from its limits with the
  # orientation held.
  waypoints:
    - [0.816, 0.406, 1.337]
    - [0.816, 0.406, 1.137]
    - [0.816, 0.656, 1.137]
    - [0.816, 0.656, 1.337]
  tolerance: 0.005          # m: a waypoint counts as reached within this
  hold: 3.0                 # s: each reached waypoint is held, then the next
motion: {type: task, speed: 0.1, hold: 1.0}   # scripted (no controller)
# The Kinect as in 4.4: 2.25 m in front of the robot, 0.96 m high, facing it,
# turned 15° (look_at y = 0.6 m) toward the left arm's workspace so that the
# end effector and an operator beside it are in view (looking at y = 0, the
# end effector would sit at the image's right edge). The same in every scenario.
camera: {position: [2.25, 0.0, 0.96], look_at: [0.0, 0.6, 0.96]}
# Static background (label 0): the floor; no wall within the Kinect's 4 m range
# (set wall_x to put one behind the robot at x = wall_x).
world: {floor: true, wall_x: null}
obstacles:
  # The operator (a 1.75 m human of primitives, one obstacle): walks in from the
  # robot's left (+y, out of view) and stops beside the rectangle's last corner
  # (p0); while the arm holds the third corner they raise the left hand above p0,
  # 0.16 m over it: between the end effector, coming up from the third corner,
  # and its last waypoint. The EE field then balances the attraction a few mm
  # short of the waypoint (K_p e_p = v_mag(d): e_p ≤ v_max/K_p = 7 mm, more than
  # the 5 mm tolerance), a local minimum, until the hand is withdrawn at 14 s;
  # then the last waypoint is reached. Keyframes and reach are ours.
  - name: operator
    kind: operator
    height: 1.75
    face: [0.8, 0.65]               # always faces the end effector's start (x, y)
    path:
      type: keyframes
      times: [0.0, 3.0, 16.0, 19.0]
      points: [
        [0.95, 2.1, 0.0],
        [0.95, 1.05, 0.0],
        [0.95, 1.05, 0.0],
        [0.95, 2.1, 0.0]]
    arm: left
    reach_target: [0.85, 0.70, 1.50]  # where the reaching hand goes: above p0
    reach:
      times: [0.0, 7.0, 9.0, 13.5, 15.0]
      values: [0.0, 0.0, 1.0, 1.0, 0.0]
