"""Physical manipulation: arm kinematics (pinocchio), arm motion planning (OMPL) and the physical opening."""
