"""SGoLAM+ (paper Sec. V-B, after Kim et al. 2021): frontier exploration until a target is
localised, then plan to it; open doors and containers on the way. No learned component."""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from himos_skills.mapping.instances import MappedInstance
from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, FRONTIER_EXPLORATION, LOCAL_EXPLORATION, ActionSet
from himos_skills.selectors.backend import SelectorBackend, SelectorConfig
from himos_skills.selectors.no_path_memory import NoPathMemory
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import FailureReason, SkillOutcome


class SGoLAM(SelectorBackend):
    """In order of priority:

    1. a localised (mapped) target not yet found: plan to it (the nearest first);
    2. a mapped container not yet opened: open it (targets hide there; "open cabinets when
       applicable");
    3. a closed door within ``door_radius``: open it (it is on the way);
    4. frontier exploration while a frontier exists;
    5. the nearest closed door anywhere (the frontier is exhausted behind closed doors);
    6. local exploration as the last resort.

    Each object is given up after ``retries`` failed attempts, so a locked door does not
    trap it. An object it has no path to (behind a closed door) is skipped, not given up,
    until another door opens: counting those as attempts gave up doors that only became
    reachable later, and shut SGoLAM+ out of rooms (seen_06, k = 2).

    In a tree::

        selector:
          backend: sgolam
          door_radius: 2.5
    """

    name = "sgolam"

    class Config(SelectorConfig):
        door_radius: float = Field(2.5, gt=0.0, description="metres within which a closed door counts as on the way")
        retries: int = Field(2, ge=0, le=10, description="failed attempts after which an object is given up")

    def reset(self, ctx: SkillContext, actions: ActionSet, rng: np.random.Generator) -> None:
        super().reset(ctx, actions, rng)
        # by (label, step first mapped): slots are reused once done, and a target given up on
        # and offered again once seen is mapped anew
        self._failures: dict[tuple[int, int], int] = {}
        self._unreachable = NoPathMemory(ctx)  # labels with no path now, retried once a door opens
        self._ctx = ctx

    def _ruled_out(self, mapped: MappedInstance) -> bool:
        """No path to it now, or given up after too many failed attempts."""
        return mapped.label in self._unreachable or self._failures.get(_key(mapped), 0) > self.config.retries

    def _candidates(self, ctx: SkillContext, mask: np.ndarray, kind: SemanticClass) -> list[tuple[float, int]]:
        found = []
        for mapped in ctx.registry.mapped(kind):
            action = FIRST_INSTANCE_ACTION + mapped.slot
            if mask[action] and not self._ruled_out(mapped):
                x, y = ctx.registry.position(mapped)
                found.append((math.hypot(x - ctx.pose.x, y - ctx.pose.y), action))
        return sorted(found)

    def select(self, ctx: SkillContext, actions: ActionSet, mask: np.ndarray) -> int:
        self._unreachable.refresh(ctx)  # new ways: what had no path may have one now
        for kind in (SemanticClass.TARGET, SemanticClass.CONTAINER):
            candidates = self._candidates(ctx, mask, kind)
            if candidates:
                return candidates[0][1]
        doors = self._candidates(ctx, mask, SemanticClass.DOOR)
        if doors and doors[0][0] <= self.config.door_radius:
            return doors[0][1]
        if mask[FRONTIER_EXPLORATION]:
            return FRONTIER_EXPLORATION
        if doors:
            return doors[0][1]
        if mask[LOCAL_EXPLORATION]:
            return LOCAL_EXPLORATION
        return int(np.flatnonzero(mask)[0])

    def considered(self, ctx: SkillContext, mask: np.ndarray) -> np.ndarray:
        """Valid actions less the objects with no path now and those given up."""
        shown = np.asarray(mask, dtype=bool).copy()
        for mapped in ctx.registry.mapped():
            if self._ruled_out(mapped):
                shown[FIRST_INSTANCE_ACTION + mapped.slot] = False
        return shown

    def observe(self, action: int, outcome: SkillOutcome) -> None:
        if action >= FIRST_INSTANCE_ACTION and not outcome.succeeded and outcome.reason != FailureReason.PRECONDITION:
            mapped = self._ctx.instance(action - FIRST_INSTANCE_ACTION)  # slots change only between decisions
            if mapped is None:
                return
            if outcome.reason == FailureReason.PLANNING:
                self._unreachable.remember(mapped.label)
            else:
                self._failures[_key(mapped)] = self._failures.get(_key(mapped), 0) + 1


def _key(mapped: MappedInstance) -> tuple[int, int]:
    """One mapping of one instance: a target offered again after it was given up is a new one."""
    return mapped.label, mapped.first_mapped_step
