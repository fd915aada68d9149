# Scenario singular: the singular stop of §3.3.6
# Fields: docs/simulation.md. Lengths in m, angles in rad, times in s, base frame.
name: singular
description: "Singular stop (3.3.6): a waypoint out of reach stretches the arm until w(θ) falls below the threshold"
source: "dissertation 3.3.6 (end): the robot is stopped for safety near a singularity"
duration: 6.0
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
  control: position
  avoidance: [links, ee]
  # One waypoint out of reach, straight ahead of the shoulder: the arm stretches
  # toward it until the manipulability w(θ) (3.39) falls below
  # controller.min_manipulability and the controller stops the robot (end of
  # §3.3.6: "stops the robot for safety").
  waypoints:
    - [1.60, 0.90, 1.40]
  tolerance: 0.005
motion: {type: task, speed: 0.1, hold: 1.0}
# The Kinect as in 4.4: 2.25 m in front of the robot, 0.96 m high, facing it,
# turned 15° (look_at y = 0.6 m) toward the left arm's workspace so that the
# end effector and an operator beside it are in view (looking at y = 0, the
# end effector would sit at the image's right edge). The same in every scenario.
camera: {position: [2.25, 0.0, 0.96], look_at: [0.0, 0.6, 0.96]}
# Static background (label 0): the floor; no wall within the Kinect's 4 m range
# (set wall_x to put one behind the robot at x = wall_x).
world: {floor: true, wall_x: null}
obstacles: []
