"""An example himos-skills plug-in: skills (look_around, drive_forward), a selector (nearest_first) and a condition (instance_near)."""
