# Task objects of the interactive search (design.md section 2). Read by
# himos_skills.sim.objects; edit here, not in code.

# Containers: three per episode, sampled along the apartment's container_areas.
containers:
  cabinet:
    template: cabinet.urdf.in
    width: 0.60      # m, along the wall
    depth: 0.45      # m, out of the wall
    height: 0.90
    joint: door_hinge
    open_threshold: 1.1   # rad; authors' code counts a door as open past ~1.1 rad
    magic_open_position: 1.57
    interior: {x: 0.0, y: 0.0, z: 0.06}  # where a hidden target stands, in the carcass frame
    # where the robot stands to open it, from the front face (x out, y to the hinge side):
    # towards the handle, clear of the door leaf's 0.6 m swing. TIAGo's offsets: every World
    # uses its robot's own (sim/robots/*.yaml, approach), this one is for plans without a robot
    approach: {distance: 0.8, lateral: -0.2}
  drawer:
    template: drawer_unit.urdf.in
    width: 0.60
    depth: 0.45
    height: 0.75
    joint: drawer_slide
    open_threshold: 0.09  # m; authors' code counts a drawer as open past 0.09 m
    magic_open_position: 0.38
    interior: {x: 0.0, y: 0.0, z: 0.02}  # in the drawer link frame
    approach: {distance: 0.75, lateral: 0.0}  # clear of the drawer's 0.4 m travel (TIAGo's, as above)

doors:
  template: door.urdf.in
  height: 2.05
  thickness: 0.04
  open_threshold: 1.1      # rad
  # swung past perpendicular, the leaf and its handles leave the whole doorway free
  magic_open_position: 1.7
  max_angle: 1.75
  handle_height: 1.0
  # torque that keeps a closed interior door shut until something pushes it; locked doors
  # are held by a far larger one and refuse every opening
  closed_hold_torque: 5.0
  locked_hold_torque: 100000.0

# Six target categories (c = 6). `hidden: true` categories are always placed inside a
# container when drawn (three of six, as in the paper); the others stand in free space.
targets:
  - {category: mug,    hidden: true,  shape: cylinder, size: [0.05, 0.11],       rgba: [0.85, 0.15, 0.15, 1]}
  - {category: bowl,   hidden: true,  shape: cylinder, size: [0.08, 0.07],       rgba: [0.15, 0.55, 0.85, 1]}
  - {category: book,   hidden: true,  shape: box,      size: [0.16, 0.11, 0.04], rgba: [0.2, 0.7, 0.25, 1]}
  - {category: plant,  hidden: false, shape: cylinder, size: [0.13, 0.45],       rgba: [0.1, 0.5, 0.1, 1]}
  - {category: vase,   hidden: false, shape: cylinder, size: [0.10, 0.35],       rgba: [0.8, 0.55, 0.1, 1]}
  - {category: teddy,  hidden: false, shape: box,      size: [0.22, 0.2, 0.3],   rgba: [0.55, 0.35, 0.2, 1]}
