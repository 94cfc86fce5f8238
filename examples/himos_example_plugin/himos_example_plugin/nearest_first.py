"""A plug-in selector: the nearest valid instance first, else the frontier, else look around."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from himos_skills.planning.grid_planner import distance_field
from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, FRONTIER_EXPLORATION, LOCAL_EXPLORATION, ActionSet
from himos_skills.selectors.backend import SelectorBackend, SelectorConfig
from himos_skills.skills.context import SkillContext


class NearestFirst(SelectorBackend):
    """Goes to the valid instance with the shortest path on the navigation map (targets
    first when ``targets_first``), explores the frontier when none is valid, and uses the
    local-exploration action last.

    In a tree::

        selector_node:
          backend: nearest_first
          config: {targets_first: true}
    """

    name = "nearest_first"

    class Config(SelectorConfig):
        targets_first: bool = Field(True, description="prefer a mapped target to doors and containers")

    def select(self, ctx: SkillContext, actions: ActionSet, mask: np.ndarray) -> int:
        assert ctx.traversability is not None
        traversable, grid = ctx.traversability.get()
        field = distance_field(traversable, grid, (ctx.pose.x, ctx.pose.y))
        best: tuple[bool, float, int] | None = None
        for mapped in ctx.registry.mapped():
            action = FIRST_INSTANCE_ACTION + mapped.slot
            if not mask[action]:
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
