# Ablation "without frontier exploration" (paper Sec. V-B, "w/o frontier"): the HIMOS tree with
# the selector trained without the frontier action (policies/configs/himos_selector_no_frontier.yaml)
# and no skill for that action, which is then never valid. Otherwise as trees/himos.yaml.
tree: himos_no_frontier
mode: eval
root:
  selector_node:
    name: decide
    backend: learned
    config: {policy: policies/himos_selector_no_frontier/policy.zip}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      # frontier_exploration: left out = the ablation
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
