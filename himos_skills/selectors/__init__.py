"""Selector backends: who chooses the next skill (paper Sec. IV-C and V-B).

Every backend implements the small interface of :class:`~.backend.SelectorBackend` and
chooses one of the twelve high-level actions among those the valid-action mask allows;
HIMOS's learned PPO policy, Greedy, SGoLAM+ and any user backend are interchangeable with
a one-line change of a tree's YAML.
"""
