"""A plug-in skill that drives the base itself: what ``tuck_before_moving`` and ``ctx.drive`` return.

``yield from tuck_before_moving(ctx)`` returns an :class:`~himos_skills.skills.skill.Execution`:
a success (with no step taken when the arm is already tucked, one step per arm waypoint when
it tucks it), or the failure to return as it is (EXECUTION: the arm is out with no
collision-free way back, the base must not move; TIMEOUT: the episode ran out of steps while
tucking). ``ctx.drive(command)`` takes one low-level step and returns a
:class:`~himos_skills.sim.world.BaseStep`: ``moved`` (metres the base travelled) and
``collided`` (the move would have collided, so it was not taken: ``moved`` is 0 and the
collision penalty is booked).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Contract
from himos_skills.skills.motion import tuck_before_moving
from himos_skills.skills.outcome import FailureReason, Status
from himos_skills.skills.skill import Execution, Skill, SkillConfig, StepGenerator

ARRIVED = 1e-3  # m short of the distance that counts as there (the last step is scaled to fit)


class DriveForward(Skill):
    """Drives the base straight ahead for ``distance`` metres, and stops at the first collision.

    Fails with EXECUTION when blocked (the robot stays where the obstacle stopped it) or when
    the arm is out and cannot be tucked, with TIMEOUT when the episode runs out of steps. It
    serves an exploration action (it takes no slot).

    In a tree::

        local_exploration: {skill: drive_forward, distance: 0.5}
    """

    name = "drive_forward"
    contract = Contract(failures=(FailureReason.PRECONDITION, FailureReason.EXECUTION, FailureReason.TIMEOUT))

    class Config(SkillConfig):
        distance: float = Field(0.5, gt=0.0, le=3.0, description="metres to drive straight ahead")

    def execute(self, ctx: SkillContext, args: dict[str, Any]) -> StepGenerator:
        tucked = yield from tuck_before_moving(ctx)  # an Execution; steps (and yields) only if the arm is out
        if tucked.status != Status.SUCCESS:
            return tucked  # EXECUTION (no way back to the tuck) or TIMEOUT: the base has not moved
        spec = ctx.world.robot.spec
        per_step = spec.max_linear_velocity * ctx.world.config.control_dt  # metres of a full-speed step
        travelled = 0.0
        while self.config.distance - travelled > ARRIVED:
            if ctx.steps_left == 0:
                return Execution.failure(FailureReason.TIMEOUT, f"the episode ran out of steps after {travelled:.2f} m")
            command = np.zeros(spec.action_dim, dtype=np.float32)
            command[0] = min(1.0, (self.config.distance - travelled) / per_step)  # forward, for both drives
            step = ctx.drive(command)  # a BaseStep: step.moved (m), step.collided
            yield
            if step.collided:
                return Execution.failure(FailureReason.EXECUTION, f"blocked after {travelled:.2f} of {self.config.distance} m")
            travelled += step.moved
        return Execution.success(f"drove {travelled:.2f} m")
