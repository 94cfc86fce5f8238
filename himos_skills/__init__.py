"""himos-skills: behaviour-tree skills for interactive multi-object search (HIMOS).

Subpackages name the architecture: ``sim`` (PyBullet world, apartments, robots, camera),
``task`` (goal, found rule, SPL), ``envs`` (gymnasium environments), ``io`` (validated file
loading), ``cli`` (the ``himos`` console script).
"""

__version__ = "0.1.0"
