# TIAGo Pro (PAL Robotics), from the example-robot-data package: omnidirectional base,
# torso lift, two 7-DoF arms (the right one manipulates; the left where the right cannot, see
# other_arms). The second robot, with other kinematics, that the paper's transfer claim needs
# (design.md section 2).
name: tiago_pro
description: "TIAGo Pro: omnidirectional base, torso lift, two 7-DoF arms, the right used first (example-robot-data)"
urdf: tiago_pro_description/robots/tiago_pro.urdf
drive: omnidirectional
# The base is not square: 0.55 m wide and 0.77 m long (0.37 m ahead of its centre, 0.41 m
# behind), measured from the URDF with both arms folded. The planning disk covers its width
# plus the margin TIAGo has over its own (4 cm): what it needs to pass a gap lengthwise,
# which it does, as the path follower and the teleporting navigation face along the path.
# 0.36 (its length) made every doorway with its own open leaf (0.84 m left of 0.9 m)
# impassable on the plans, and no episode could be drawn in 20 of 22 homes (issue #17).
# Where its length does not fit (turning on the spot by a wall), the real body's collision
# check refuses the pose and the omnidirectional base translates without turning instead.
base_radius: 0.31
footprint: {front: 0.37, back: 0.41, half_width: 0.28}
approach:
  doors:
    # the front corners (0.46 m from the centre) clear of the 0.88 m leaf's sweep round the
    # hinge 0.45 m off the doorway's centre, at the 0.2 m goal tolerance: sqrt(d^2 + 0.45^2) >= 0.88 + 0.2 + 0.46
    swing_side: 1.5
    other_side: 0.7    # the 0.37 m front clear of the wall (0.06 m) at the goal tolerance, 5 cm to spare
  containers:
    # standing on the handle side, the base's inner edge (0.28 m) meets the door leaf's
    # 0.6 m arc 0.51 m out; its front is 0.37 m ahead: 0.51 + 0.37, and 0.12 for stopping
    # short of the point (at 0.9 the swing met the robot 0.1 m closer, and it had to back off)
    cabinet: {distance: 1.0, lateral: -0.3}
    drawer: {distance: 0.85, lateral: 0.0}    # the drawer's 0.44 m travel + the 0.37 m front + 0.04
# TIAGo Pro's own base limits: driven with only under BaseSpeed.named("robot"); by default every
# robot drives at the paper's 1.0 m/s and 2.0 rad/s (himos_skills/sim/base_speed.py)
max_linear_velocity: 0.6     # m/s
max_angular_velocity: 1.2    # rad/s
camera_link: head_front_camera_link
camera_link_is_optical: false   # x forward, z up (not the optical z-forward convention)
end_effector_link: arm_right_tool_link
torso_joint: torso_lift_joint
arm_joints: [arm_right_1_joint, arm_right_2_joint, arm_right_3_joint, arm_right_4_joint, arm_right_5_joint, arm_right_6_joint, arm_right_7_joint]
gripper_joints: [gripper_right_finger_joint]
# The left arm opens where no pose lets the right one (the opening's phase 1 is searched
# again with it): a door pulled towards the robot whose handle sweeps across the chest takes
# the right forearm into the folded left arm (unseen_03's bedroom door: 13 of 35 rehearsals
# stopped there; with the left arm it opens, docs/manipulation.md "Either arm").
other_arms:
  - end_effector_link: arm_left_tool_link
    arm_joints: [arm_left_1_joint, arm_left_2_joint, arm_left_3_joint, arm_left_4_joint, arm_left_5_joint, arm_left_6_joint, arm_left_7_joint]
    gripper_joints: [gripper_left_finger_joint]
# Compact folds found by a seeded search over joint limits (smallest footprint, no
# arm-body contact); they keep both arms within 0.31 m of the base centre.
rest_positions:
  torso_lift_joint: 0.15
  head_1_joint: 0.0
  head_2_joint: -0.45
  arm_right_1_joint: -3.37
  arm_right_2_joint: -2.22
  arm_right_3_joint: 1.37
  arm_right_4_joint: 0.29
  arm_right_5_joint: 0.71
  arm_right_6_joint: -1.12
  arm_right_7_joint: -2.08
  arm_left_1_joint: 3.78
  arm_left_2_joint: -2.26
  arm_left_3_joint: -1.53
  arm_left_4_joint: 0.62
  arm_left_5_joint: 1.35
  arm_left_6_joint: 1.06
  arm_left_7_joint: 0.89
