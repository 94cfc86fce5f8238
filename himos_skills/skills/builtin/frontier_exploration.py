"""Global exploration (paper Sec. IV-B): navigate to the chosen frontier point."""

from __future__ import annotations

import math
from typing import Any

from pydantic import Field

from himos_skills.mapping.frontiers import DEFAULT_STRATEGY, Strategy
from himos_skills.skills import conditions as C
from himos_skills.skills.context import FRONTIER_STANDOFF, FRONTIER_VISITED_RADIUS, SkillContext
from himos_skills.skills.contract import Contract
from himos_skills.skills.motion import Goal, NavigationMode, go_to
from himos_skills.skills.outcome import FailureReason, Status
from himos_skills.skills.skill import Execution, Skill, SkillConfig, StepGenerator


# moves to a frontier that may fail on their way (stuck, a waypoint blocked, out of time) before it is given up
FRONTIER_TRIES = 2


class FrontierExploration(Skill):
    """Global exploration (paper Sec. IV-B): navigate to the chosen frontier point.

    The frontier comes from the semantic map's occupancy, dilated once with a 5x5 kernel; the
    point is chosen by the context before each decision and drawn on the map (far points are
    projected onto a circle around the robot in another colour), so the selector sees where
    this skill would go. Which cluster, by ``strategy``:

    - ``largest`` (default): the cluster with the most cells, at its medoid, as the authors'
      released code does (``frontier_selection: fabian``);
    - ``nearest``: the nearest cluster, as the paper's text suggests (our default until
      issue #18, which the shipped learned selectors were trained with);
    - ``geometric_utility``: the largest size over distance, the supplementary's ablation.

    In a tree::

        - skill: frontier_exploration
          strategy: largest       # largest, nearest or geometric_utility
          mode: teleport          # teleport (training) or drive (physical)
    """

    name = "frontier_exploration"
    contract = Contract(
        preconditions=(C.FRONTIER_EXISTS,),
        effects=(C.AT_NAVIGATION_GOAL,),
        failures=(FailureReason.PRECONDITION, FailureReason.PLANNING, FailureReason.EXECUTION, FailureReason.TIMEOUT),
    )

    class Config(SkillConfig):
        strategy: Strategy = Field(DEFAULT_STRATEGY, description="how the frontier cluster is chosen: largest (the authors' code), nearest (the paper's text) or geometric_utility (the ablation)")
        mode: NavigationMode = Field("teleport", description="teleport along waypoints (training) or drive them (physical)")
        max_steps: int = Field(300, ge=1, description="waypoints (teleport) or steps (drive) before a TIMEOUT")

    def configure_context(self, ctx: SkillContext) -> None:
        """The context draws the frontier this skill would take; it needs the strategy."""
        ctx.frontier_strategy = self.config.strategy

    def execute(self, ctx: SkillContext, args: dict[str, Any]) -> StepGenerator:
        self.configure_context(ctx)
        frontier = ctx.update_frontier()
        if frontier is None:  # checked by the precondition; the map cannot shrink in between
            return Execution.failure(FailureReason.PRECONDITION, "no frontier left")
        # stop where the camera sees the frontier, and look at it
        goal = Goal(frontier.point, FRONTIER_STANDOFF, look_at=frontier.point)
        result = yield from go_to(ctx, goal, self.config.mode, self.config.max_steps)
        # reached and looked at, or not reachable: either way never this frontier again
        if result.status == Status.SUCCESS or result.reason == FailureReason.PLANNING:
            ctx.visited_frontiers.append(frontier.point)
        elif result.reason in (FailureReason.EXECUTION, FailureReason.TIMEOUT):
            self._count_failed_move(ctx, frontier.point)
        return result

    @staticmethod
    def _count_failed_move(ctx: SkillContext, point: tuple[float, float]) -> None:
        """A move that failed on its way (stuck, a waypoint blocked, out of time) has not looked at the frontier: it stays, until ``FRONTIER_TRIES`` moves near it have failed.

        Giving a frontier up at its first failed move dropped whole rooms: TIAGo Pro's driven
        moves stuck at 0.7-4 per episode (TIAGo's at none), each took the frontier with it,
        and in the episodes lost against magic opening the robot ran local exploration for
        800-990 of its 1000 steps, no frontier left, the target's room never seen. A drive that
        runs out of its tick budget counts too: never given up, one frontier took 45 timed-out
        drives (each a waypoint or none, hundreds of ticks) until the episode's tick guard
        stalled it.
        """
        earlier = sum(math.dist(point, failed) <= FRONTIER_VISITED_RADIUS for failed in ctx.failed_frontiers)
        ctx.failed_frontiers.append(point)
        if earlier + 1 >= FRONTIER_TRIES:
            ctx.visited_frontiers.append(point)
