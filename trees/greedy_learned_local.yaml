# Greedy as trees/greedy.yaml, with the DAgger-trained local explorer (policies/local_exploration_dagger/,
# docs/local_exploration.md) in the local exploration skill instead of the rule-based ReactiveExplorer.
# Greedy explores locally in half of its exploration calls, so this is where the local explorer
# shows in a tree (docs/results.md, "The learned local explorer in the main tree").
# The only differences from greedy.yaml: the name and the local exploration skill's policy.
# Format reference: docs/trees.md; the skill: docs/local_exploration.md ("Using it").
tree: greedy_learned_local
mode: eval
root:
  selector_node:
    name: decide
    backend: greedy
    config: {retries: 2}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20, policy: policies/local_exploration_dagger/policy.zip}
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
