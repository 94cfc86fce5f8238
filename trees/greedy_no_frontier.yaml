# Ablation "without frontier exploration" (paper Sec. V-C): the greedy tree with no skill for
# the frontier action, which is then never valid; the selector explores locally instead.
tree: greedy_no_frontier
mode: eval
root:
  selector_node:
    name: decide
    backend: greedy
    config: {retries: 2}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      # frontier_exploration: left out = the ablation
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
