# Ablation "without local exploration" (paper Sec. V-B, "w/o expl"): the HIMOS tree with the
# selector trained without the local exploration action (policies/configs/himos_selector_no_local.yaml)
# and no skill for that action, which is then never valid. Otherwise as trees/himos.yaml.
tree: himos_no_local
mode: eval
root:
  selector_node:
    name: decide
    backend: learned
    config: {policy: policies/himos_selector_no_local/policy.zip}
    actions:
      # local_exploration: left out = the ablation
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
