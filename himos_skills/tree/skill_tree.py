"""A built skill tree: a py_trees root, its runtime, and running it for an episode."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees
from py_trees.common import Status as TreeStatus

from himos_skills.mapping.config import MapConfig
from himos_skills.skills.context import SkillContext
from himos_skills.task.config import Accounting
from himos_skills.tree.behaviours import TreeRuntime

# Under paper accounting an interaction's ticks are not steps, so ticks can outnumber steps;
# an episode still ends after this many ticks per step of its limit (a guard, far above the
# 2-4 ticks per step that physical episodes take), counted as stalled.
MAX_TICKS_PER_STEP = 10


@dataclass
class SkillTree:
    """A tree ready to run episodes. Build it once; run many episodes with it."""

    name: str
    root: py_trees.behaviour.Behaviour
    runtime: TreeRuntime
    source: Path | None = None
    blackboard: dict[str, Any] = field(default_factory=dict)
    mode: str = "eval"  # the skill context mode the tree is meant for
    map_config: MapConfig = MapConfig()  # its episodes' mapping numbers (the file's map: key)
    accounting: Accounting = "strict"  # how its episodes count control ticks as steps (the file's accounting: key)

    def begin_episode(self, ctx: SkillContext) -> None:
        """Attach an episode: resets every node, the statistics and the blackboard."""
        self.root.stop(TreeStatus.INVALID)
        self.runtime.begin_episode(ctx)
        self.runtime.set_initial(self.blackboard)

    def tick(self) -> TreeStatus:
        self.root.tick_once()
        return self.root.status

    def run_episode(self, ctx: SkillContext, max_ticks: int | None = None) -> TreeStatus:
        """Tick until the root returns or the episode ends; one tick is one control tick.

        The episode usually ends while a skill runs (its step found the last target, or was
        the last one allowed). Stopping the root then records that call as cut short (see
        ``behaviours._cut_short``), so the statistics account for every step of the episode.
        """
        self.begin_episode(ctx)
        every_tick = ctx.task.counts_every_tick
        limit = max_ticks if max_ticks is not None else (ctx.task.max_steps + 1) * (1 if every_tick else MAX_TICKS_PER_STEP)
        status = TreeStatus.RUNNING
        for _ in range(limit):
            status = self.tick()
            if status != TreeStatus.RUNNING or ctx.done:
                break
        else:
            if max_ticks is None and not every_tick and not ctx.done:
                self.runtime.stalled = True  # the tick guard ended it, not the step limit
        if status == TreeStatus.RUNNING:  # the episode ended while a skill ran
            status = TreeStatus.SUCCESS if ctx.task.success else TreeStatus.FAILURE
        self.root.stop(TreeStatus.INVALID)  # records the running call, cut short
        return status

    def ascii(self) -> str:
        return py_trees.display.unicode_tree(self.root, show_status=False)

    def dot(self) -> str:
        return py_trees.display.dot_tree(self.root).to_string()
