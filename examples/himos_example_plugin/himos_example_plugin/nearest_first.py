"""A plug-in selector: the nearest valid instance first, else the frontier, else look around.

It shows the three optional hooks of :class:`~himos_skills.selectors.backend.SelectorBackend`
besides ``select``: ``reset`` (a new episode: fresh memory), ``observe`` (the outcome of what
it chose: remember an instance with no path) and ``considered`` (the valid actions it would
still choose among: the mask less what its memory rules out).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from himos_skills.planning.grid_planner import distance_field
from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, FRONTIER_EXPLORATION, LOCAL_EXPLORATION, ActionSet
from himos_skills.selectors.backend import SelectorBackend, SelectorConfig
from himos_skills.selectors.no_path_memory import NoPathMemory
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import FailureReason, SkillOutcome


class NearestFirst(SelectorBackend):
    """Goes to the valid instance with the shortest path on the navigation map (targets
    first when ``targets_first``), explores the frontier when none is valid, and uses the
    local-exploration action last.

    An instance whose navigation found no path (a closed door in the way) is passed over
    until the number of open doors changes: planning fails without a step, so choosing it
    again at once would repeat the failure until the node ends the episode as stalled.

    In a tree::

        selector_node:
          backend: nearest_first
          config: {targets_first: true}
    """

    name = "nearest_first"

    class Config(SelectorConfig):
        targets_first: bool = Field(True, description="prefer a mapped target to doors and containers")

    def reset(self, ctx: SkillContext, actions: ActionSet, rng: np.random.Generator) -> None:
        """A new episode (called before its first decision): forget the last one's memory.

        ``rng`` is this node's generator for the episode, seeded by the episode: draw from it
        (``super().reset`` keeps it as ``self.rng``), never from a global one, so that the same
        seed replays the same choices.
        """
        super().reset(ctx, actions, rng)
        self._ctx = ctx  # observe() is given no context: slots are read from this episode's
        self._no_path = NoPathMemory(ctx)

    def observe(self, action: int, outcome: SkillOutcome) -> None:
        """Called after each chosen skill ends, before the next decision: remember an instance
        the navigation had no path to. Slots change only between decisions, so the slot of
        ``action`` still holds the instance it ran on."""
        if action >= FIRST_INSTANCE_ACTION and outcome.reason == FailureReason.PLANNING:
            mapped = self._ctx.instance(action - FIRST_INSTANCE_ACTION)
            if mapped is not None:
                self._no_path.remember(mapped.label)

    def considered(self, ctx: SkillContext, mask: np.ndarray) -> np.ndarray:
        """The valid actions less the instances with no path since the doors last changed.

        ``select`` chooses among these. A policy imitating this selector is shown them (the
        imitation options ``teacher: nearest_first, teacher_mask: true``), so it learns why a
        valid instance is passed over instead of learning to pass over reachable ones.
        """
        shown = np.asarray(mask, dtype=bool).copy()
        for mapped in ctx.registry.mapped():
            if mapped.label in self._no_path:
                shown[FIRST_INSTANCE_ACTION + mapped.slot] = False
        return shown

    def select(self, ctx: SkillContext, actions: ActionSet, mask: np.ndarray) -> int:
        assert ctx.traversability is not None
        self._no_path.refresh(ctx)  # a door opened or closed: what had no path may have one
        candidates = self.considered(ctx, mask)
        traversable, grid = ctx.traversability.get()
        field = distance_field(traversable, grid, (ctx.pose.x, ctx.pose.y))
        best: tuple[bool, float, int] | None = None
        for mapped in ctx.registry.mapped():
            action = FIRST_INSTANCE_ACTION + mapped.slot
            if not candidates[action]:
                continue
            x, y = ctx.registry.position(mapped)
            r, c = grid.world_to_cell(x, y)
            r, c = int(np.clip(r, 0, field.shape[0] - 1)), int(np.clip(c, 0, field.shape[1] - 1))
            window = field[max(r - 20, 0) : r + 21, max(c - 20, 0) : c + 21]  # within 1 m of it
            distance = float(window.min()) if window.size else np.inf
            rank = (not (self.config.targets_first and mapped.kind_name == "target"), distance, action)
            if best is None or rank < best:
                best = rank
        if best is not None:
            return best[2]
        for action in (FRONTIER_EXPLORATION, LOCAL_EXPLORATION):
            if mask[action]:
                return action
        return int(np.flatnonzero(mask)[0])
