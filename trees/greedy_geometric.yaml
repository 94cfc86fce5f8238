# Ablation "geometric utility" (supplementary): frontier exploration picks the frontier
# cluster with the largest size over geodesic distance instead of the nearest one.
tree: greedy_geometric
mode: eval
root:
  selector_node:
    name: decide
    backend: greedy
    config: {retries: 2}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: geometric_utility}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
