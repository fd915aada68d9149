# Scenario exp3: Experiment 3: circle tracking with orientation regulation while the operator keeps approaching
# Fields: docs/simulation.md. Lengths in m, angles in rad, times in s, base frame.
name: exp3
description: "Experiment 3: circle tracking with orientation regulation while the operator keeps approaching"
source: "dissertation 4.4, Figs. 4.22-4.25"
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
  type: circle
  control: pose
  avoidance: [links, ee]
  switch_on_obstacle: true
  # Circle in the vertical plane x = 0.816 m through p0: centre 0.10 m toward the
  # robot's centre (−y), radius 0.10 m, one turn per 10 s (0.063 m/s). Not
  # printed in the dissertation; chosen to stay clear of singularities and limits.
  circle:
    center: [0.816, 0.556, 1.337]
    radius: 0.10
    normal: [1.0, 0.0, 0.0]
    period: 10.0
motion: {type: task}   # scripted (no controller)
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
  # robot's left (+y, out of view), stops beside the end effector (torso centre
  # 0.4 m from it in y), reaches with the left hand (the one toward the camera)
  # to 0.14 m from the end effector, then retreats. Ground-point keyframes (x, y)
  # and reach fractions are ours; the dissertation shows the scene only in photos.
  - name: operator
    kind: operator
    height: 1.75
    face: [0.8, 0.65]               # always faces the end effector's start (x, y)
    path:
      type: keyframes
      times: [0.0, 2.0, 7.0, 9.0, 11.0, 16.0, 19.0]
      points: [
        [0.95, 1.8, 0.0],
        [0.95, 1.05, 0.0],
        [0.95, 1.05, 0.0],
        [0.95, 1.6, 0.0],
        [0.95, 1.05, 0.0],
        [0.95, 1.05, 0.0],
        [0.95, 2.1, 0.0]]
    arm: left
    reach_target: [0.9, 0.80, 1.33]   # where the reaching hand goes
    reach:
      times: [0.0, 2.0, 3.0, 6.0, 7.0, 11.0, 12.0, 15.0, 16.0]
      values: [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0]
