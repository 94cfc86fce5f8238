# Greedy baseline (trees/greedy.yaml) with physical opening: the arm really opens doors,
# cabinets and drawers (OMPL RRTConnect to a pre-grasp pose, grasp, push or pull with
# pinocchio IK, the base following; docs/manipulation.md), and the robot drives along its
# paths instead of teleporting. Slower than the magic opening: for demonstrations and the
# "done when" of issue #5, not for training.
#   himos run trees/greedy_physical.yaml --robot tiago --scene seen_01 --seed 0 --gif run.gif --third-person
tree: greedy_physical
mode: eval
# the paper's test-time step count: arm and push ticks are interaction time, a driven path
# costs its waypoints (docs/task.md); --accounting strict counts every control tick
accounting: paper
root:
  selector_node:
    name: decide
    backend: greedy
    config: {retries: 2}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest, mode: drive}
      navigate: {skill: navigate_to_instance, mode: drive}
      open: {skill: open_instance, opening: physical, navigation: drive}
