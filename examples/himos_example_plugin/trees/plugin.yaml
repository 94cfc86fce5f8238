# trees/greedy.yaml with the example plug-in's parts swapped in, and no code change:
# the selector is the plug-in's nearest_first, local exploration is its look_around skill.
# Both resolve by entry point once the package is installed
# (pip install -e examples/himos_example_plugin); without installing, name them as
# himos_example_plugin.nearest_first:NearestFirst and
# himos_example_plugin.look_around:LookAround instead.
tree: plugin
mode: eval
root:
  selector_node:
    name: decide
    backend: nearest_first
    config: {targets_first: true}
    actions:
      local_exploration: {skill: look_around, turns: 1.0}
      frontier_exploration: {skill: frontier_exploration, strategy: nearest}
      navigate: {skill: navigate_to_instance, mode: teleport}
      open: {skill: open_instance, opening: magic}
