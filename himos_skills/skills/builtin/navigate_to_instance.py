"""Instance navigation (paper Sec. IV-B): go to a mapped door, container or target by slot."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from himos_skills.mapping.instances import MappedInstance
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills import conditions as C
from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Contract, Parameter
from himos_skills.skills.motion import NavigationMode, could_not_get_there, go_to, instance_goal
from himos_skills.skills.outcome import FailureReason, Status
from himos_skills.skills.skill import Execution, Skill, SkillConfig, StepGenerator

SLOT = Parameter("slot", int, "instance slot (0-9) of the door, container or target", minimum=0, maximum=9)


class NavigateToInstance(Skill):
    """Instance navigation (paper Sec. IV-B): go to a mapped door, container or target by slot.

    In a tree::

        - skill: navigate_to_instance
          mode: teleport        # teleport (training) or drive (physical)
          max_steps: 300

    and invoked with ``slot: 3``. The goal is slightly in front of doors and containers and
    within reach of targets; arriving near a target that was seen finds it.

    Arriving within reach of a target that is still not seen (fewer mapped cells than the
    seen rule asks: it stands under or behind furniture, or the robot is too close to look
    at it) is an EXECUTION failure: the map shows the selector nothing new, and a selector
    that chose it again would repeat a visit that changes nothing until the step limit.
    After ``give_up_after`` such visits the target is given up: its slot is freed at the
    next decision. It is offered again once it becomes seen from elsewhere. A driven
    navigation that got stuck or timed out counts as such a visit, for any instance.
    """

    name = "navigate_to_instance"
    contract = Contract(
        parameters=(SLOT,),
        preconditions=(C.INSTANCE_MAPPED, C.INSTANCE_PENDING),
        effects=(C.AT_NAVIGATION_GOAL,),
        failures=(FailureReason.PRECONDITION, FailureReason.PLANNING, FailureReason.EXECUTION, FailureReason.TIMEOUT),
        notes=(
            "Plans on the known traversability map with the current doors: a closed door blocks it (PLANNING). "
            "Arriving within reach of a target that is still not seen is an EXECUTION failure."
        ),
    )

    class Config(SkillConfig):
        mode: NavigationMode = Field("teleport", description="teleport along waypoints (training) or drive them (physical)")
        max_steps: int = Field(300, ge=1, description="waypoints (teleport) or steps (drive) before a TIMEOUT")
        give_up_after: int = Field(
            3, ge=0, le=100, description="visits that leave a target unseen (or driven navigations to an instance that got stuck or timed out) after which it is no longer offered until it is seen (0: never give up)"
        )

    def execute(self, ctx: SkillContext, args: dict[str, Any]) -> StepGenerator:
        mapped = ctx.instance(args["slot"])
        assert mapped is not None  # the precondition
        result = yield from go_to(ctx, instance_goal(ctx, mapped), self.config.mode, self.config.max_steps)
        if could_not_get_there(ctx, result):
            # the shipped HIMOS selector on TIAGo Pro chose such a drive 87 times in unseen_06
            # (k = 2, seed 0) until the episode stalled, each call one step and 100 ticks
            mapped.count_failed_visit(self.config.give_up_after)
            return result
        if result.status != Status.SUCCESS or mapped.kind != SemanticClass.TARGET or ctx.target_found(mapped):
            return result
        return self._unseen_on_arrival(ctx, mapped)

    def _unseen_on_arrival(self, ctx: SkillContext, mapped: MappedInstance) -> Execution:
        """Count a visit that reached the target but left it unseen, and give it up after ``give_up_after``."""
        mapped.count_failed_visit(self.config.give_up_after)
        body = ctx.world.targets[mapped.index]
        need = ctx.map_config.seen_min_cells(in_container=body.container is not None)
        cells = int(ctx.semantic_map.label_counts()[mapped.label])
        then = "given up until it is seen" if mapped.given_up else f"visit {mapped.failed_visits}"
        return Execution.failure(
            FailureReason.EXECUTION, f"within reach of {mapped.name}, but it is not seen: {cells} of the {need} mapped cells the seen rule needs ({then})"
        )
