# SGoLAM+ baseline (trees/sgolam.yaml) with physical execution: the arm really opens doors,
# cabinets and drawers (docs/manipulation.md) and the base drives every path. The only
# differences from sgolam.yaml are the name, the accounting and the skills' modes, as
# greedy_physical.yaml differs from greedy.yaml.
#   himos run trees/sgolam_physical.yaml --robot tiago --scene unseen_01 --seed 0
tree: sgolam_physical
mode: eval
# the paper's test-time step count: arm and push ticks are interaction time, a driven path
# costs its waypoints (docs/task.md); --accounting strict counts every control tick
accounting: paper
root:
  selector_node:
    name: decide
    backend: sgolam
    config: {door_radius: 2.5, retries: 2}   # a closed door within 2.5 m counts as on the way
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest, mode: drive}
      navigate: {skill: navigate_to_instance, mode: drive}
      open: {skill: open_instance, opening: physical, navigation: drive}
