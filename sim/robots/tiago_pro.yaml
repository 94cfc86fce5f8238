# TIAGo Pro (PAL Robotics), from the example-robot-data package: omnidirectional base,
# torso lift, two 7-DoF arms (the right one manipulates). The second robot, with other
# kinematics, that the paper's transfer claim needs (design.md section 2).
name: tiago_pro
description: "TIAGo Pro: omnidirectional base, torso lift, two 7-DoF arms, right arm used (example-robot-data)"
urdf: tiago_pro_description/robots/tiago_pro.urdf
drive: omnidirectional
base_radius: 0.36            # m: the square omni base is 0.7 m across
max_linear_velocity: 0.6
max_angular_velocity: 1.2
camera_link: head_front_camera_link
camera_link_is_optical: false   # x forward, z up (not the optical z-forward convention)
end_effector_link: arm_right_tool_link
torso_joint: torso_lift_joint
arm_joints: [arm_right_1_joint, arm_right_2_joint, arm_right_3_joint, arm_right_4_joint, arm_right_5_joint, arm_right_6_joint, arm_right_7_joint]
gripper_joints: [gripper_right_finger_joint]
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
