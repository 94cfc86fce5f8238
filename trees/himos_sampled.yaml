# HIMOS with the selector sampling its choice (deterministic: false, seeded per episode) instead of
# taking the most likely valid action; otherwise trees/himos.yaml.
# The only differences from himos.yaml: the name and deterministic: false.
# Format reference: docs/trees.md; the backend: docs/learning.md ("Using a trained selector").
tree: himos_sampled
mode: eval
root:
  selector_node:
    name: decide
    backend: learned
    # policy: a checkpoint .zip, or a training run's folder (its 'latest' checkpoint);
    # relative paths are looked up under the working directory first, then the repository
    config: {policy: policies/himos_selector_dagger/policy.zip, deterministic: false}  # sample from the masked policy
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
