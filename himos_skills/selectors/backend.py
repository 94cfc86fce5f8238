"""The interface every selector backend implements (cf. habitat-lab's HighLevelPolicy).

A backend is built once per tree (``__init__(**config)``, validated by its ``Config``),
reset at each episode with its own seeded generator, and asked for one action per
decision, given the context and the valid-action mask. It may observe the outcome of what it
chose. It never sees an invalid action chosen for it: the node only runs valid ones.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from himos_skills.selectors.actions import ActionSet
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import SkillOutcome
from himos_skills.skills.skill import SkillConfig, validated_config


class SelectorConfig(SkillConfig):
    """Base of a backend's configuration (unknown keys are errors)."""


class SelectorBackend:
    """Chooses the next high-level action among the valid ones."""

    name: ClassVar[str] = ""
    Config: ClassVar[type[SelectorConfig]] = SelectorConfig

    def __init__(self, **config: Any) -> None:
        self.config = validated_config(self.Config, f"selector '{self.name}'", config)
        self.rng = np.random.default_rng(0)

    @classmethod
    def check(cls, config: SelectorConfig) -> None:
        """What ``himos tree check`` runs instead of building the backend: check what a valid
        configuration refers to (a checkpoint, say) without side effects or running code
        from it, raising :class:`~himos_skills.errors.HimosError`. Default: nothing beyond
        ``Config``."""

    @property
    def chooses_invalid(self) -> bool:
        """Whether this backend may choose an action whose preconditions do not hold.

        False for every rule-based backend: the node treats such a choice as a bug. True for
        the learned selector of the "without masking" ablation, whose invalid choices the node
        spends one idle step on, as the training env does.
        """
        return False

    @property
    def repeats_forever(self) -> bool:
        """Whether the invalid action just chosen is one this backend will choose at every later
        decision of the episode.

        An invalid choice changes nothing but one idle step; a deterministic policy that makes
        the same one on an observation it has already made it on, with only invalid choices in
        between, goes round that cycle until the step limit, so the node may end the episode
        there (stalled): no success, path or SPL differs.
        False for a backend that never chooses an invalid action.
        """
        return False

    def reset(self, ctx: SkillContext, actions: ActionSet, rng: np.random.Generator) -> None:
        """A new episode starts, before its first decision; ``rng`` is the episode's generator
        for this backend (seeded by the episode: draw from it so seeds replay). A backend is
        built once per tree and serves all its episodes: per-episode state belongs here."""
        self.rng = rng

    def select(self, ctx: SkillContext, actions: ActionSet, mask: np.ndarray) -> int:  # pragma: no cover - abstract
        raise NotImplementedError

    def observe(self, action: int, outcome: SkillOutcome) -> None:
        """What happened with the chosen action, after its skill ends (status, reason,
        duration) and before the next decision (optional). Slots change only between
        decisions, so the action's slot still holds the instance it ran on."""

    def considered(self, ctx: SkillContext, mask: np.ndarray) -> np.ndarray:
        """The valid actions this backend would still choose among, after its last ``select``:
        ``mask`` less what its own memory rules out (no path until a door opens, given up).

        A policy imitating a rule-based backend is shown this mask (``imitation.teacher_mask``):
        shown the plain one, it sees the teacher pass over valid doors for no visible reason
        (SGoLAM+ explored locally in 605 of 804 such decisions with a door it knew to be
        unreachable still valid) and learns to pass over reachable ones too. The selector node
        never calls it; a backend that wants its memory applied calls it from ``select``.
        Default: ``mask``."""
        return np.asarray(mask, dtype=bool)
