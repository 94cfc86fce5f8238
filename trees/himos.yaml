# HIMOS (paper Sec. IV): the learned selector, a MaskablePPO policy trained on himos/HighLevel-v0
# with adaptive discounting, chooses among the same skills as the baselines. The only differences
# from greedy.yaml are the name, the backend and its config. The selector: policies/himos_selector_dagger/,
# warm-started from SGoLAM+ with instance features and two DAgger rounds, then PPO; chosen among the
# trained selectors on the validation split (docs/results.md, "Choosing the shipped selector").
# Format reference: docs/trees.md; the backend: docs/learning.md ("Using a trained selector").
tree: himos
mode: eval
root:
  selector_node:
    name: decide
    backend: learned
    # policy: a checkpoint .zip, or a training run's folder (its 'latest' checkpoint);
    # relative paths are looked up under the working directory first, then the repository
    config: {policy: policies/himos_selector_dagger/policy.zip}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
