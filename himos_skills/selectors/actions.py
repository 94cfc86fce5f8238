"""The high-level action space (paper Sec. IV-C): 12 actions mapped onto skills.

Action 0 is local exploration, 1 frontier exploration, 2..11 the ten instance slots. An
instance action opens the door or container in the slot if it is closed (navigating there
first, the opening skill is mobility-aware) and otherwise navigates to it (a target). The
valid-action mask is the skills' preconditions; an ablation without a subpolicy simply has
no skill for that action, which is then never valid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.context import SkillContext
from himos_skills.skills.skill import Skill

LOCAL_EXPLORATION = 0
FRONTIER_EXPLORATION = 1
FIRST_INSTANCE_ACTION = 2
NUM_SLOTS = 10
NUM_ACTIONS = FIRST_INSTANCE_ACTION + NUM_SLOTS  # 12


@dataclass(frozen=True)
class Invocation:
    """A skill and its arguments, what an action means right now."""

    skill: Skill
    arguments: dict[str, Any]

    @property
    def label(self) -> str:
        args = ", ".join(f"{k}={v}" for k, v in self.arguments.items())
        return f"{self.skill.name}({args})"


@dataclass
class ActionSet:
    """The skills behind the 12 actions of one selector node."""

    local_exploration: Skill | None = None
    frontier_exploration: Skill | None = None
    navigate: Skill | None = None
    open: Skill | None = None

    def slot_of(self, action: int) -> int | None:
        return action - FIRST_INSTANCE_ACTION if action >= FIRST_INSTANCE_ACTION else None

    def invocation(self, ctx: SkillContext, action: int) -> Invocation | None:
        """What the action would run now (None: nothing, the action is invalid)."""
        if action == LOCAL_EXPLORATION:
            return Invocation(self.local_exploration, {}) if self.local_exploration else None
        if action == FRONTIER_EXPLORATION:
            return Invocation(self.frontier_exploration, {}) if self.frontier_exploration else None
        slot = self.slot_of(action)
        mapped = ctx.instance(slot) if slot is not None else None
        if mapped is None:
            return None
        if mapped.kind in (SemanticClass.DOOR, SemanticClass.CONTAINER) and not ctx.registry.is_open(mapped):
            return Invocation(self.open, {"slot": slot}) if self.open else None
        return Invocation(self.navigate, {"slot": slot}) if self.navigate else None

    def mask(self, ctx: SkillContext) -> np.ndarray:
        """The valid-action vector: an action is valid when its skill's preconditions hold."""
        valid = np.zeros(NUM_ACTIONS, dtype=bool)
        for action in range(NUM_ACTIONS):
            invocation = self.invocation(ctx, action)
            valid[action] = invocation is not None and invocation.skill.is_valid(ctx, **invocation.arguments)
        return valid

    def skills(self) -> list[Skill]:
        return [s for s in (self.local_exploration, self.frontier_exploration, self.navigate, self.open) if s is not None]

    def prepare(self, ctx: SkillContext) -> None:
        """Let skills that shape what the map shows (the frontier strategy) configure the context."""
        for skill in self.skills():
            configure = getattr(skill, "configure_context", None)
            if configure is not None:
                configure(ctx)


def describe(action: int) -> str:
    if action == LOCAL_EXPLORATION:
        return "local exploration"
    if action == FRONTIER_EXPLORATION:
        return "frontier exploration"
    return f"instance slot {action - FIRST_INSTANCE_ACTION}"
