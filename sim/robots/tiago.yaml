# TIAGo (PAL Robotics), from the example-robot-data package: differential drive, torso lift,
# 7-DoF arm. The default robot of himos-skills (design.md section 2: Fetch's description is
# not in our registries; TIAGo has the same kinematic class).
name: tiago
description: "TIAGo: differential-drive base, torso lift, 7-DoF arm (example-robot-data)"
urdf: tiago_description/robots/tiago.urdf   # relative to example-robot-data's robots folder
drive: differential
base_radius: 0.30            # m: the planning disk (the base is 0.27 m, the tucked arm reaches 0.33 m front-left)
# measured from the URDF with the arm tucked (tests/test_robots.py measures again)
footprint: {front: 0.29, back: 0.26, half_width: 0.26}
# where it stands to open things (docs/skills.md, Navigation: goals)
approach:
  doors:
    swing_side: 1.35   # m from the doorway: clear of the 0.88 m leaf's sweep round the hinge, 0.2 m goal tolerance included
    other_side: 0.6    # m: the front clear of the wall at the goal tolerance
  containers:          # from the front face; lateral + towards the hinge side
    cabinet: {distance: 0.8, lateral: -0.2}   # towards the handle, clear of the door leaf's 0.6 m swing
    drawer: {distance: 0.75, lateral: 0.0}    # clear of the drawer's 0.44 m travel, handle included
# TIAGo's own base limits: driven with only under BaseSpeed.named("robot"); by default every
# robot drives at the paper's 1.0 m/s and 2.0 rad/s (himos_skills/sim/base_speed.py)
max_linear_velocity: 0.6     # m/s
max_angular_velocity: 1.2    # rad/s
camera_link: xtion_rgb_optical_frame
end_effector_link: arm_tool_link
torso_joint: torso_lift_joint
arm_joints: [arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint, arm_6_joint, arm_7_joint]
gripper_joints: [hand_thumb_joint, hand_index_joint, hand_mrl_joint]
# PAL's "home" tuck: the arm folded inside the base footprint while driving.
rest_positions:
  torso_lift_joint: 0.15
  head_1_joint: 0.0
  head_2_joint: -0.45        # look down a little so the map sees the floor ahead
  arm_1_joint: 0.20
  arm_2_joint: -1.34
  arm_3_joint: -0.20
  arm_4_joint: 1.94
  arm_5_joint: -1.57
  arm_6_joint: 1.37
  arm_7_joint: 0.0
