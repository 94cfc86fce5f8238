# Ablation "without local exploration" (paper Sec. V-C): no skill for the local-exploration
# action; the selector can only explore through frontiers.
tree: greedy_no_local
mode: eval
root:
  selector_node:
    name: decide
    backend: greedy
    config: {retries: 2}
    actions:
      # local_exploration: left out = the ablation
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
