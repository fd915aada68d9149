# Scenario sim2: Table 3.1 II: 4 waypoints (rectangle), position + orientation control, link + EE avoidance
# Fields: docs/simulation.md. Lengths in m, angles in rad, times in s, base frame.
name: sim2
description: "Table 3.1 II: 4 waypoints (rectangle), position + orientation control, link + EE avoidance"
source: "dissertation 3.3.2"
duration: 15.0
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
  hold: 4.5                 # s: each reached corner is held, then the next: the
                            # rectangle takes ~14 s, so the task still runs when the
                            # moving obstacle comes nearest
# Scripted motion for `hri record` (no controller): resolved-rate IK along the
# task path, minimum-jerk segments at 0.1 m/s, 1 s at each waypoint.
motion: {type: task, speed: 0.1, hold: 1.0}
# The Kinect as in 4.4: 2.25 m in front of the robot, 0.96 m high, facing it,
# turned 15° (look_at y = 0.6 m) toward the left arm's workspace so that the
# end effector and an operator beside it are in view (looking at y = 0, the
# end effector would sit at the image's right edge). The same in every scenario.
camera: {position: [2.25, 0.0, 0.96], look_at: [0.0, 0.6, 0.96]}
# Static background (label 0): the floor; no wall within the Kinect's 4 m range
# (set wall_x to put one behind the robot at x = wall_x).
world: {floor: true, wall_x: null}
# Point obstacles ("perfectly detected" in the dissertation's simulations).
obstacles:
  # Static obstacles of simulations I and II, near the left arm (distances at q0):
  - name: static_upper
    kind: sphere
    radius: 0.04
    path: {type: static, position: [0.35, 0.45, 1.55]}   # 0.28 m above the elbow (link_4_u)
  - name: static_lower
    kind: sphere
    radius: 0.04
    path: {type: static, position: [0.55, 0.80, 1.10]}   # 0.30 m below and outside the forearm
  # Dynamic obstacle: moves parallel to the task plane, 0.23 m in front of it
  # (x = 1.05 m), back and forth across the rectangle along y (±0.35 m, 8 s
  # period), starting at its −y end (phase −π/2), far from p0: it crosses the
  # rectangle at 2, 6 and 10 s, while the corners are being reached and held.
  - name: moving
    kind: sphere
    radius: 0.04
    path: {type: oscillate, center: [1.05, 0.53, 1.25], amplitude: [0.0, 0.35, 0.0], period: 8.0,
           phase: -1.5707963}
