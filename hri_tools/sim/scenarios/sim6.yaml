# Scenario sim6: Table 3.1 VI: circle tracking, position + orientation control, link + EE avoidance
# Fields: docs/simulation.md. Lengths in m, angles in rad, times in s, base frame.
name: sim6
description: "Table 3.1 VI: circle tracking, position + orientation control, link + EE avoidance"
source: "dissertation 3.3.6"
duration: 25.0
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
  switch_on_obstacle: true  # tracking → regulation while an obstacle is within ρ (3.4)
  # Circle in the vertical plane x = 0.816 m through p0: centre 0.10 m toward the
  # robot's centre (−y), radius 0.10 m, one turn per 10 s (0.063 m/s). Not
  # printed in the dissertation; chosen to stay clear of singularities and limits.
  circle:
    center: [0.816, 0.556, 1.337]
    radius: 0.10
    normal: [1.0, 0.0, 0.0]
    period: 10.0
# Scripted motion for `hri record` (no controller): resolved-rate IK on the circle.
motion: {type: task}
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
  # Static obstacles of simulations III-VI (others than I-II's), near the upper
  # arm but more than ρ = 0.6 m from every point of the circle, so that only the
  # moving obstacle switches tracking to regulation:
  - name: static_below
    kind: sphere
    radius: 0.04
    path: {type: static, position: [0.15, 0.45, 1.05]}   # 0.24 m below the upper arm (link_3_e)
  - name: static_above
    kind: sphere
    radius: 0.04
    path: {type: static, position: [0.20, 0.15, 1.52]}   # 0.27 m above the shoulder (link_2_l)
  # Dynamic obstacle (the same in III-VI): one pass parallel to the task plane,
  # 0.064 m in front of it (x = 0.88 m) and 0.16 m above the circle's centre
  # height (z = 1.497 m), from y = 1.8 m to y = −0.9 m at 0.15 m/s. It enters ρ
  # = 0.6 m of the end effector at ~5.2 s, half a turn into the circle, when the
  # EE is near the circle's −y side; the reference then pauses (§3.4) and the
  # pass goes over the parked EE at ~0.17 m (< ρ/3 = 0.2 m, where v_mag is
  # 98% of v_max) and 0.17 m over the tool (pointing forward to x = 0.936 m):
  # the nearest approach of the run, mid-task; then tracking resumes (~12.8 s).
  # The static spheres stay ≥ 0.24 m from the arm, so they are not the minimum.
  - name: moving
    kind: sphere
    radius: 0.04
    path:
      type: keyframes
      times: [0.0, 18.0]
      points: [[0.88, 1.8, 1.497], [0.88, -0.9, 1.497]]
