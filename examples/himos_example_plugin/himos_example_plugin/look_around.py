"""A plug-in skill: turn on the spot through a full circle to map all around the robot."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Contract
from himos_skills.skills.outcome import FailureReason, RewardComponent
from himos_skills.skills.skill import Execution, Skill, SkillConfig, StepGenerator

FULL_TURN = 2 * math.pi


class LookAround(Skill):
    """Turns the base in place through a full circle (or ``turns`` of one), mapping all around.

    The head camera never sees behind the robot; one turn fills the map around it. It costs
    what a local-exploration invocation costs (-0.05).

    In a tree::

        local_exploration: {skill: look_around, turns: 1.0}
    """

    name = "look_around"
    contract = Contract(failures=(FailureReason.PRECONDITION, FailureReason.TIMEOUT))

    class Config(SkillConfig):
        turns: float = Field(1.0, gt=0.0, le=3.0, description="how many full circles to turn")

    def execute(self, ctx: SkillContext, args: dict[str, Any]) -> StepGenerator:
        ctx.reward(RewardComponent.EXPLORATION, -0.05)
        spec = ctx.world.robot.spec
        per_step = spec.max_angular_velocity * ctx.world.config.control_dt
        steps = math.ceil(self.config.turns * FULL_TURN / per_step)
        command = np.zeros(spec.action_dim, dtype=np.float32)
        command[-1] = 1.0  # the last component is the angular velocity for both drives
        for i in range(steps):
            if ctx.steps_left == 0:
                return Execution.failure(FailureReason.TIMEOUT, f"the episode ran out of steps after {i} of {steps}")
            ctx.drive(command)
            yield
        return Execution.success()
