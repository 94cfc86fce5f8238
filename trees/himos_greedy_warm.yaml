# HIMOS (paper Sec. IV): the learned selector, a MaskablePPO policy trained on himos/HighLevel-v0
# with adaptive discounting, chooses among the same skills as the baselines.
# The only differences from greedy.yaml are the name, the backend and its config.
# This one runs the selector warm-started from Greedy (policies/himos_selector/), the main tree's
# until 2026-12-16; trees/himos.yaml runs the one chosen on the validation split since (docs/results.md).
# Format reference: docs/trees.md; the backend: docs/learning.md ("Using a trained selector").
tree: himos_greedy_warm
mode: eval
root:
  selector_node:
    name: decide
    backend: learned
    # policy: a checkpoint .zip, or a training run's folder (its 'latest' checkpoint);
    # relative paths are looked up under the working directory first, then the repository
    config: {policy: policies/himos_selector/policy.zip}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
