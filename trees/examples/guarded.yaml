# An example of composing trees: Greedy gets a budget of 600 low-level steps; if it has not
# found every target by then, one geometric-utility frontier sweep runs (when a frontier is
# left), and SGoLAM+ takes over for the rest of the episode.
#
#   search (selector: the first child that does not fail wins)
#   ├── greedy_budget (timeout: 600 steps)
#   │   └── greedy_phase      <- include ../greedy.yaml
#   └── sweep_then_sgolam (sequence)
#       ├── optional_sweep (failure_is_success)
#       │   └── sweep (sequence)
#       │       ├── frontier_left      (condition frontier_exists)
#       │       └── far_frontier       (skill frontier_exploration)
#       └── sgolam_phase      <- include ../sgolam.yaml
tree: guarded
mode: eval
blackboard: {phase_budget: 600}      # initial keys, in this tree's own blackboard namespace
root:
  selector:
    name: search
    memory: true                     # resume at the running child instead of restarting
    children:
      - timeout:
          name: greedy_budget
          steps: 600                 # low-level steps, not seconds
          child:
            include: {path: ../greedy.yaml, name: greedy_phase}   # renames the included root
      - sequence:
          name: sweep_then_sgolam
          children:
            - failure_is_success:
                name: optional_sweep
                child:
                  sequence:
                    name: sweep
                    children:
                      - condition: {name: frontier_left, condition: frontier_exists}
                      - skill:
                          name: far_frontier
                          skill: frontier_exploration
                          config: {strategy: geometric_utility, mode: teleport}
            - include: {path: ../sgolam.yaml, name: sgolam_phase}
