# HIMOS as trees/himos.yaml, with the learned local exploration policy (policies/local_exploration/,
# docs/local_exploration.md) in the local exploration skill instead of the rule-based ReactiveExplorer.
# The paper's HIMOS uses a learned local policy; ours collides more than ReactiveExplorer on its own
# task, and the selector was trained with ReactiveExplorer, so the main tree keeps that one.
# The only differences from himos.yaml: the name and the local exploration skill's policy.
# Format reference: docs/trees.md; the skill: docs/local_exploration.md ("Using it").
tree: himos_learned_local
mode: eval
root:
  selector_node:
    name: decide
    backend: learned
    # policy: a checkpoint .zip, or a training run's folder (its 'latest' checkpoint);
    # relative paths are looked up under the working directory first, then the repository
    config: {policy: policies/himos_selector_dagger/policy.zip}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20, policy: policies/local_exploration/policy.zip}
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
