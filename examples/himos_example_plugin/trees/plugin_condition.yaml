# A plug-in condition in a tree's condition node: before the plug-in tree (plugin.yaml) takes
# over, the robot turns once on the spot, unless the instance in slot 0 is already within
# 1.5 m of it. `instance_near` comes from the entry-point group himos_skills.conditions of
# this package (pyproject.toml); its `slot` argument is checked at load like a built-in one.
tree: plugin_condition
mode: eval
root:
  sequence:
    name: main
    memory: true
    children:
      - selector:
          name: first_look
          memory: true
          children:
            - condition: {name: slot_0_near, condition: instance_near, args: {slot: 0}}
            - skill: {name: look_first, skill: look_around, config: {turns: 1.0}}
      - include: plugin.yaml
