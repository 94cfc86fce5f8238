"""Interaction (paper Sec. IV-B): open a mapped, closed door or container."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field

from himos_skills.sim.objects import Articulated, DoorBody
from himos_skills.sim.world import World
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills import conditions as C
from himos_skills.skills.builtin.navigate_to_instance import SLOT
from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Contract
from himos_skills.skills.motion import NavigationMode, go_to, instance_goal
from himos_skills.skills.outcome import FailureReason, RewardComponent, Status
from himos_skills.skills.skill import Execution, Skill, SkillConfig, StepGenerator

MAGIC_FAILURE_PROBABILITY = 0.15  # paper supplementary Sec. B
DOOR_REWARD = 3.0  # paper Sec. IV-C: +3 per door opened
CLEARANCE = 0.01  # m: the opening stops before the moving part would touch the robot


def _touches_something(world: World, body: Articulated) -> bool:
    """Whether the moving part now touches the robot, furniture or a container.

    Walls are left out: a door's leaf sits against its jambs by construction.
    """
    others = [world.robot.body, *world.furniture, *(c.body for c in world.containers if c.body != body.body)]
    return any(world.client.getClosestPoints(other, body.body, CLEARANCE) for other in others)


class OpenInstance(Skill):
    """Interaction (paper Sec. IV-B): open a mapped, closed door or container.

    Mobility-aware: the skill first navigates to the object's approach pose itself, from
    wherever the robot is. The "magic" opening (training) raises the joint step by step to its
    largest collision-free value and fails with probability 0.15, leaving the object untouched;
    a locked door never opens. Whether it opened is read from the joint. Opening a container
    lets the camera look in (the container is then marked searched).

    In a tree::

        - skill: open_instance
          opening: magic            # magic (training); physical arrives with the manipulation skills
          failure_probability: 0.15
          navigation: teleport

    and invoked with ``slot: 3``.
    """

    name = "open_instance"
    contract = Contract(
        parameters=(SLOT,),
        preconditions=(C.INSTANCE_MAPPED, C.INSTANCE_OPENABLE, C.INSTANCE_CLOSED),
        effects=(C.INSTANCE_OPEN, C.CONTAINER_SEARCHED),
        failures=(FailureReason.PRECONDITION, FailureReason.PLANNING, FailureReason.EXECUTION, FailureReason.TIMEOUT),
        notes="EXECUTION failures: the magic opening failed (p = 0.15), the door is locked, or the robot blocks the swing.",
    )

    class Config(SkillConfig):
        opening: Literal["magic"] = Field("magic", description="how the joint is moved")
        failure_probability: float = Field(MAGIC_FAILURE_PROBABILITY, ge=0.0, le=1.0, description="chance that a magic opening leaves the object untouched")
        steps: int = Field(8, ge=1, le=100, description="low-level steps the opening motion takes")
        navigation: NavigationMode = Field("teleport", description="how the robot gets in front of the object")
        max_navigation_steps: int = Field(300, ge=1, description="step limit of the approach")

    def execute(self, ctx: SkillContext, args: dict[str, Any]) -> StepGenerator:
        mapped = ctx.instance(args["slot"])
        assert mapped is not None
        approach = yield from go_to(ctx, instance_goal(ctx, mapped), self.config.navigation, self.config.max_navigation_steps)
        if approach.status != Status.SUCCESS:
            return approach
        body = ctx.registry.body_of(mapped)
        assert body is not None
        if isinstance(body, DoorBody) and body.locked:
            for _ in range(min(self.config.steps, ctx.steps_left)):
                ctx.wait()
                yield
            return Execution.failure(FailureReason.EXECUTION, f"{mapped.name} is locked")
        failed = ctx.rng.random() < self.config.failure_probability
        result = yield from self._magic_open(ctx, body, failed)
        if result.status != Status.SUCCESS:
            return result
        if mapped.kind == SemanticClass.DOOR:
            ctx.reward(RewardComponent.DOOR_OPENED, DOOR_REWARD)
            ctx.traversability.invalidate()  # type: ignore[union-attr]
        else:
            ctx.mark_searched(mapped)
        return Execution.success()

    def _magic_open(self, ctx: SkillContext, body: Articulated, failed: bool) -> StepGenerator:
        """Raise the joint over the configured steps to its largest collision-free value."""
        world = ctx.world
        start = body.joint_position
        targets = np.linspace(start, body.magic_open_position, self.config.steps + 1)[1:]
        for position in targets:
            if ctx.steps_left == 0:
                return Execution.failure(FailureReason.TIMEOUT, "the episode ran out of steps while opening")
            if not failed:
                previous = body.joint_position
                world.set_open(body, float(position))
                if _touches_something(world, body):
                    world.set_open(body, previous)  # the moving part would hit the robot: stop here
                    failed = not body.is_open
                    ctx.wait()
                    yield
                    break
            ctx.wait()
            yield
        if failed or not body.is_open:
            return Execution.failure(FailureReason.EXECUTION, "the opening failed; the object did not move" if body.joint_position == start else "the robot blocked the opening")
        return Execution.success()
