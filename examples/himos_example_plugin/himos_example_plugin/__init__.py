"""An example himos-skills plug-in: a skill (look_around) and a selector (nearest_first)."""
