"""Skill trees: YAML files built into real py_trees trees that run an episode in PyBullet."""
