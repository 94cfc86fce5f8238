# HIMOS (paper Sec. IV): the learned selector, a MaskablePPO policy trained on himos/HighLevel-v0
# with adaptive discounting, chooses among the same skills as the baselines. The only differences
# from greedy.yaml are the name, the backend and its config.
# This one runs the selector warm-started from SGoLAM+ with instance features and SGoLAM+'s mask
# (policies/himos_selector_features/), the main tree's from 2026-12-16 to 2026-12-17; trees/himos.yaml
# runs the same recipe with two DAgger rounds, chosen over it on the validation split.
# Format reference: docs/trees.md; the backend: docs/learning.md ("Using a trained selector").
tree: himos_features
mode: eval
root:
  selector_node:
    name: decide
    backend: learned
    # policy: a checkpoint .zip, or a training run's folder (its 'latest' checkpoint);
    # relative paths are looked up under the working directory first, then the repository
    config: {policy: policies/himos_selector_features/policy.zip}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
