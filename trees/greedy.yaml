# Greedy baseline (paper Sec. V-B): drive to every newly mapped door, cabinet or target as
# soon as it is valid, otherwise local or frontier exploration with equal probability.
# Format reference: docs/trees.md. Check a copy with: himos tree check my_tree.yaml
tree: greedy
mode: eval                     # eval: 20 local-exploration steps per call; train: 4
root:
  selector_node:               # the HIMOS decision node: backend + the skills behind its 12 actions
    name: decide
    backend: greedy            # swap the selector here: sgolam, or any registered name / module:Class
    config: {retries: 2}       # the backend's keys (himos selectors list)
    actions:                   # leave a line out for the ablation (see greedy_no_frontier.yaml)
      local_exploration: {skill: local_exploration, steps_eval: 20}
      frontier_exploration: {skill: frontier_exploration, strategy: largest}
      navigate: {skill: navigate_to_instance, mode: teleport}   # mode: drive follows the path physically
      open: {skill: open_instance, opening: magic}              # magic: fails with p = 0.15
