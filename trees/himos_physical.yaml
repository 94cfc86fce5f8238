# HIMOS with physical execution: the same trained selector as trees/himos.yaml (trained with
# teleporting navigation and magic opening, paper Sec. IV-D) runs skills it never trained with:
# the arm really opens doors, cabinets and drawers (docs/manipulation.md) and the base drives
# every path. The only differences from himos.yaml are the name and the skills' modes, as
# greedy_physical.yaml differs from greedy.yaml.
#   himos run trees/himos_physical.yaml --robot tiago --scene unseen_01 --seed 0 --gif run.gif --third-person
# Format reference: docs/trees.md; the backend: docs/learning.md ("Using a trained selector").
tree: himos_physical
mode: eval
# the paper's test-time step count: arm and push ticks are interaction time, a driven path
# costs its waypoints (docs/task.md); --accounting strict counts every control tick
accounting: paper
root:
  selector_node:
    name: decide
    backend: learned
    # policy: a checkpoint .zip, or a training run's folder (its 'latest' checkpoint);
    # relative paths are looked up under the working directory first, then the repository
    config: {policy: policies/himos_selector_dagger/policy.zip}
    actions:
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest, mode: drive}
      navigate: {skill: navigate_to_instance, mode: drive}
      open: {skill: open_instance, opening: physical, navigation: drive}
