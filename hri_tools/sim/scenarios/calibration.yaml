# Scenario calibration: remote calibration run (4.1). The left arm carries the
# red target sphere (link arm_left_target, r = 0.04 m, 0.12 m along the tool)
# through 10 poses spread over the camera's view, pausing at each, with the
# tool pointing at the camera (or up to 20° off it) so the target is seen.
# Fields: docs/simulation.md. Lengths in m, angles in rad, times in s, base frame.
name: calibration
description: "Remote calibration (4.1): the arm shows the target sphere at 10 poses, pausing at each"
source: "dissertation 4.1 and 4.1.1 (10 calibration points)"
duration: 9.0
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
p0: [0.816, 0.656, 1.337]
chain: arm_left
task:
  type: regulation          # no controller task; the arm only shows the target
  control: pose
  avoidance: []
# Joint-space moves (minimum jerk, each joint at most `speed_fraction` of its
# velocity limit at the peak, at least `move` s), then `pause` s at each pose.
# Poses: hri_tools.sim.poses.aim_configuration for the target at each point of
# `targets`, tool toward the depth camera at [2.25, 0, 0.96], every joint ≥ 30%
# of its half-range from its limits, each pose the solution nearest the last.
motion:
  type: keyframes
  start: 0.3
  move: 0.4
  pause: 0.3
  speed_fraction: 0.9
  targets:                  # target-sphere centres (base frame) the poses put it at
    - [0.85, 0.55, 1.35]
    - [0.95, 0.30, 1.35]
    - [0.70, 0.25, 1.40]
    - [0.75, 0.10, 1.20]
    - [0.85, 0.30, 1.10]
    - [0.90, 0.15, 0.95]
    - [1.00, 0.40, 0.90]
    - [0.80, 0.60, 1.00]
    - [0.95, 0.50, 1.15]
    - [0.65, 0.45, 1.15]
  poses:                    # chain joints (waist + left arm), one per target
    - [-0.031637092, -0.543247487, 0.575498275, 0.405538911, -0.670067155, -0.468441056, -0.870611524, 0.193732527]
    - [-0.197321766, -0.526273932, 0.67557772, 0.413583, -0.765909207, -0.497283824, -0.751294781, 0.091518654]
    - [0.322278033, -0.734981567, 0.951817136, 0.402139792, -1.449823404, -0.760385339, -0.401408286, 0.259048244]
    - [0.121342405, -0.47730989, 1.2050412, 0.287387076, -1.641506863, 0.962858471, 1.009410707, -0.590461465]
    - [0.010561345, -0.058556411, 0.634235682, 0.120934086, -1.490274662, 0.946924619, 0.491236675, -0.739283502]
    - [-0.118463912, 0.367052366, 0.871666593, -0.014958221, -1.401460237, -0.022810373, 0.709588014, -0.782393138]
    - [-0.344037777, 0.608215809, 0.656204841, 0.175870356, -0.719128245, -1.114263482, 0.75881834, -0.643904892]
    - [0.02942476, 0.302559062, 0.406719506, 0.314411027, -1.134656518, -1.65382297, 0.574993635, -0.970764439]
    - [-0.301476875, 0.152993066, 0.344953238, 0.4686462, -0.669566612, -2.012426631, 0.93202738, -0.828138168]
    - [0.420261396, -0.816033138, 1.053154767, 1.209728683, -1.589429254, -2.084162601, 0.287806636, -0.384554757]
# The Kinect as in every scenario: 2.25 m in front of the robot, 0.96 m high,
# turned 15° toward the left arm's workspace (see sim1.yaml).
camera: {position: [2.25, 0.0, 0.96], look_at: [0.0, 0.6, 0.96]}
world: {floor: true, wall_x: null}
obstacles: []
