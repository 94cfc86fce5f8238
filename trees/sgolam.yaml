# SGoLAM+ baseline (paper Sec. V-B): frontier exploration until a target is localised, then
# plan to it, opening doors and cabinets on the way. No learned component.
# The only differences from greedy.yaml are the name, the backend and its config.
tree: sgolam
mode: eval
root:
  selector_node:
    name: decide
    backend: sgolam
    config: {door_radius: 2.5, retries: 2}   # a closed door within 2.5 m counts as on the way
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
