"""Instance navigation (paper Sec. IV-B): go to a mapped door, container or target by slot."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from himos_skills.skills import conditions as C
from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Contract, Parameter
from himos_skills.skills.motion import NavigationMode, go_to, instance_goal
from himos_skills.skills.outcome import FailureReason
from himos_skills.skills.skill import Skill, SkillConfig, StepGenerator

SLOT = Parameter("slot", int, "instance slot (0-9) of the door, container or target", minimum=0, maximum=9)


class NavigateToInstance(Skill):
    """Instance navigation (paper Sec. IV-B): go to a mapped door, container or target by slot.

    In a tree::

        - skill: navigate_to_instance
          mode: teleport        # teleport (training) or drive (physical)
          max_steps: 300

    and invoked with ``slot: 3``. The goal is slightly in front of doors and containers and
    within reach of targets; arriving near a target that was seen finds it.
    """

    name = "navigate_to_instance"
    contract = Contract(
        parameters=(SLOT,),
        preconditions=(C.INSTANCE_MAPPED, C.INSTANCE_PENDING),
        effects=(C.AT_NAVIGATION_GOAL,),
        failures=(FailureReason.PRECONDITION, FailureReason.PLANNING, FailureReason.EXECUTION, FailureReason.TIMEOUT),
        notes="Plans on the known traversability map with the current doors: a closed door blocks it (PLANNING).",
    )

    class Config(SkillConfig):
        mode: NavigationMode = Field("teleport", description="teleport along waypoints (training) or drive them (physical)")
        max_steps: int = Field(300, ge=1, description="waypoints (teleport) or steps (drive) before a TIMEOUT")

    def execute(self, ctx: SkillContext, args: dict[str, Any]) -> StepGenerator:
        mapped = ctx.instance(args["slot"])
        assert mapped is not None  # the precondition
        return (yield from go_to(ctx, instance_goal(ctx, mapped), self.config.mode, self.config.max_steps))
