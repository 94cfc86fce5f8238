"""Interaction (paper Sec. IV-B): open a mapped, closed door or container."""

from __future__ import annotations

import math
import time
from collections.abc import Generator
from typing import Any, Literal

import numpy as np
from pydantic import Field

from himos_skills.manipulation.opening import ObjectJoint, OpeningConfig, OpeningFailure, OpeningResult, open_physically, push_on_pose
from himos_skills.mapping.instances import MappedInstance
from himos_skills.sim.objects import Articulated, ContainerBody, DoorBody
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import World
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills import conditions as C
from himos_skills.skills.builtin.navigate_to_instance import SLOT
from himos_skills.skills.context import SkillContext
from himos_skills.skills.contract import Contract
from himos_skills.skills.motion import GOAL_TOLERANCE, Goal, NavigationMode, could_not_get_there, go_to, goal_was_blocked, instance_goal, planned_route, play_motion
from himos_skills.skills.outcome import FailureReason, RewardComponent, Status
from himos_skills.skills.skill import Execution, Skill, SkillConfig, StepGenerator
from himos_skills.skills.traversability import clear_position

MAGIC_FAILURE_PROBABILITY = 0.15  # paper supplementary Sec. B
DOOR_REWARD = 3.0  # paper Sec. IV-C: +3 per door opened
# typed failures of the physical opening as the skill's failure reasons: every one is a failed
# try of the object (EXECUTION), none says it is unreachable. An arm that found no plan or no
# IK solution from the poses it tried drew random restarts and OMPL samples; the next try
# draws others. Reported as PLANNING, the selectors took the object for unreachable until a
# door opened: Greedy on TIAGo Pro gave up unseen_04's bathroom door after one rehearsal
# stopped at 0.24 rad, in two episodes whose other seeds opened it from the same pose.
PHYSICAL_FAILURES = {
    OpeningFailure.NO_PLAN: FailureReason.EXECUTION,
    OpeningFailure.IK_FAILURE: FailureReason.EXECUTION,
    OpeningFailure.LOST_GRASP: FailureReason.EXECUTION,
    OpeningFailure.COLLISION: FailureReason.EXECUTION,
    OpeningFailure.JOINT_LIMIT: FailureReason.EXECUTION,
}
CLEARANCE = 0.01  # m: the opening stops before the moving part would touch the robot
PUSH_ON_SHORTFALL = 0.05  # rad short of a door's clear position that is worth a push-on from the other face
SWING_BACKOFF = 0.1  # m the base backs away per step when the part would hit it
SWING_BACKOFF_STEPS = 5
SWEEP_SAMPLES = 8  # positions checked along an opening's sweep
ALTERNATIVE_RADII = (1.0, 1.25)  # m from the object's centre where a cornered robot may stand instead
ALTERNATIVE_ANGLES = tuple(math.radians(a) for a in (30, -30, 55, -55, 80, -80))


def _touches_something(world: World, body: Articulated) -> bool:
    """Whether the moving part now touches the robot, furniture or a container.

    Walls are left out: a door's leaf sits against its jambs by construction.
    """
    others = [world.robot.body, *world.furniture, *(c.body for c in world.containers if c.body != body.body)]
    return any(world.client.getClosestPoints(other, body.body, CLEARANCE) for other in others)


def _swing_hits_robot(world: World, body: Articulated) -> bool:
    """Whether the moving part, on its way from where it is to fully open, would touch the robot.

    The whole sweep is checked, not only the open position: a robot standing clear of the
    open leaf can still stand in its arc, and the opening would then stop half-way (a door
    left at 0.8 rad counts as closed and blocks the doorway).
    """
    before = body.joint_position
    hit = False
    for position in np.linspace(before, body.magic_open_position, SWEEP_SAMPLES + 1)[1:]:
        body.set_joint_position(float(position))
        if world.client.getClosestPoints(world.robot.body, body.body, CLEARANCE):
            hit = True
            break
    body.set_joint_position(before)
    return hit


def _clear_the_swing(ctx: SkillContext, body: Articulated) -> StepGenerator:
    """Back the base away (one step each) until the opening part has room to swing or slide.

    Mobility-aware: the approach delivers a pose near the object; where the door or drawer
    would hit the robot, the base moves back rather than the opening failing.
    """
    world = ctx.world
    for _ in range(SWING_BACKOFF_STEPS):
        if not _swing_hits_robot(world, body) or ctx.steps_left == 0:
            break
        pose = ctx.pose
        back = BasePose(pose.x - SWING_BACKOFF * math.cos(pose.yaw), pose.y - SWING_BACKOFF * math.sin(pose.yaw), pose.yaw)
        if not ctx.teleport(back):
            break  # nowhere to go: the opening will stop where the part meets the robot
        yield
    return Execution.success()


def _stand_elsewhere(ctx: SkillContext, body: Articulated, mode: NavigationMode, max_steps: int) -> StepGenerator:
    """Go to another pose around the object from which the moving part has room.

    Candidates lie on circles around the object (a door's doorway centre, a container's
    centre), facing it; the first that is collision-free, leaves the opening swing free and
    can be reached is taken.
    """
    world = ctx.world
    centre = np.array(body.spec.center) if isinstance(body, DoorBody) else np.array(body.pose[:2])  # type: ignore[attr-defined]
    start = ctx.pose
    base_angle = math.atan2(start.y - centre[1], start.x - centre[0])
    for radius in ALTERNATIVE_RADII:
        for offset in ALTERNATIVE_ANGLES:
            angle = base_angle + offset
            point = centre + radius * np.array([math.cos(angle), math.sin(angle)])
            pose = BasePose(float(point[0]), float(point[1]), angle + math.pi)
            world.robot.set_pose(pose)
            good = not world.robot_in_collision() and not _swing_hits_robot(world, body)
            world.robot.set_pose(start)
            if not good:
                continue
            goal = Goal((pose.x, pose.y), GOAL_TOLERANCE / 2, (float(centre[0]), float(centre[1])), 0.0)
            result = yield from go_to(ctx, goal, mode, max_steps)
            if result.status == Status.SUCCESS:
                return result
    return Execution.failure(FailureReason.PLANNING, "no reachable pose around it leaves room to open it")


def _facing(goal: Goal) -> BasePose:
    """The pose a navigation goal means: at its point, facing what it looks at."""
    x, y = goal.point
    look = goal.look_at or goal.point
    return BasePose(x, y, math.atan2(look[1] - y, look[0] - x))


def opening_kind(body: Articulated, pose: BasePose) -> str:
    """What kind of opening it is from where the robot stands: door pushed (the leaf swings away
    from the robot), door pulled (towards it), locked door, cabinet or drawer."""
    if isinstance(body, DoorBody):
        if body.locked:
            return "locked door"
        return "door pulled" if body.spec.swing_side(pose.xy) > 0 else "door pushed"
    return _kind_of(body)


def _kind_of(body: Articulated) -> str:
    return "room door" if isinstance(body, DoorBody) else str(getattr(body, "kind", "container"))


def _joint_text(body: Articulated) -> str:
    """The object's joint as a reader checks it: radians for a hinge, metres for a drawer."""
    return f"{body.joint_position:.2f} m" if _kind_of(body) == "drawer" else f"{body.joint_position:.2f} rad"


class OpenInstance(Skill):
    """Interaction (paper Sec. IV-B): open a mapped, closed door or container.

    Mobility-aware: the skill first navigates to the object's approach pose itself, from
    wherever the robot is. The "magic" opening (training) raises the joint step by step to its
    largest collision-free value and fails with probability 0.15, leaving the object untouched;
    a locked door never opens. Whether it opened is read from the joint. Opening a container
    lets the camera look in (the container is then marked searched).

    After ``give_up_after`` failed openings (3 by default: the first try and the two retries
    the Greedy baseline allows) the object is given up: its slot is freed at the next decision
    and it is drawn as an obstacle, so no selector is offered it again. This is failure
    feedback through the valid-action mask (the paper masks opened objects; its conclusion
    asks for finer failure feedback): without it the learned selector, which cannot tell a
    locked door from an unlucky one, spent a third of its steps pushing locked doors.

    In a tree::

        - skill: open_instance
          opening: magic            # magic (training) or physical (OMPL arm plan, grasp, push/pull with IK)
          failure_probability: 0.15
          navigation: teleport
          give_up_after: 3          # failed openings before the object is no longer offered (0: never)

    and invoked with ``slot: 3``.
    """

    name = "open_instance"
    contract = Contract(
        parameters=(SLOT,),
        preconditions=(C.INSTANCE_MAPPED, C.INSTANCE_OPENABLE, C.INSTANCE_CLOSED),
        effects=(C.INSTANCE_OPEN, C.CONTAINER_SEARCHED),
        failures=(FailureReason.PRECONDITION, FailureReason.PLANNING, FailureReason.EXECUTION, FailureReason.TIMEOUT),
        notes="EXECUTION failures: the magic opening failed (p = 0.15), the door is locked, or the robot blocks the swing; physical opening: lost grasp, collision, joint limit, no arm plan or IK failure (EXECUTION).",
    )

    class Config(SkillConfig):
        opening: Literal["magic", "physical"] = Field("magic", description="how the joint is moved: magic (set it) or physical (plan, grasp, push or pull)")
        failure_probability: float = Field(MAGIC_FAILURE_PROBABILITY, ge=0.0, le=1.0, description="chance that a magic opening leaves the object untouched")
        steps: int = Field(8, ge=1, le=100, description="low-level steps the opening motion takes")
        navigation: NavigationMode = Field("teleport", description="how the robot gets in front of the object")
        max_navigation_steps: int = Field(300, ge=1, description="step limit of the approach")
        corridor_moves: bool = Field(
            True,
            description="physical, omnidirectional base: also try side-on push poses for room doors and turn where there is room on the way to them (TIAGo Pro's episodes: 99 % of pushes opened, 70 % without; docs/results.md)",
        )
        pull_ajar: bool = Field(
            True,
            description="physical: a room door that swings towards the robot and that no pose pulls open is pulled ajar, let go and pushed open from its other face, from inside the room (docs/manipulation.md)",
        )
        other_arms: bool = Field(
            True,
            description="physical, a robot with more than one arm (its file's other_arms): where no pose lets the first arm open the object, the others are tried before a door is pulled only ajar (docs/manipulation.md, 'Either arm'); false: the first arm only",
        )
        planned_approaches: bool = Field(
            True,
            description="physical, an omnidirectional base: once every pose the base drives to has failed, an SE(2) path (OMPL RRTConnect) is planned to the free poses no straight, turned or routed drive reached (docs/manipulation.md); false: only the poses those drives reach",
        )
        mirrored_search: bool = Field(
            True,
            description="physical: the arm planner searches on a coal mirror of the PyBullet collision checks (several times cheaper a check) and re-checks its paths on PyBullet's; false: every check on PyBullet (docs/manipulation.md)",
        )
        feel_lock: bool = Field(
            True,
            description="physical: a door that no pose opens, not even ajar, is moved 0.15 rad where the arm reaches its handle, so that a locked one is felt held fast (and given up, give_up_held_fast) rather than failing on the rehearsal of its whole swing try after try (docs/manipulation.md); false: not moved",
        )
        give_up_held_fast: bool = Field(
            True,
            description="physical: an object whose grasped handle did not move under the push or pull (a locked door) is given up at once, not after give_up_after tries: the robot felt it held (a magic opening cannot tell a locked door from an unlucky one)",
        )
        give_up_after: int = Field(
            3, ge=0, le=100, description="failed openings (and driven approaches that got stuck or timed out) after which the object is no longer offered to a selector (0: never give up)"
        )

    def _opening_config(self) -> OpeningConfig:
        """The physical opening's parameters this skill's configuration sets (the rest as ``OpeningConfig`` has them)."""
        return OpeningConfig(
            corridor_moves=self.config.corridor_moves,
            pull_ajar=self.config.pull_ajar,
            other_arms=self.config.other_arms,
            planned_approaches=self.config.planned_approaches,
            mirrored_search=self.config.mirrored_search,
            feel_lock=self.config.feel_lock,
        )

    def execute(self, ctx: SkillContext, args: dict[str, Any]) -> StepGenerator:
        mapped = ctx.instance(args["slot"])
        assert mapped is not None
        body = ctx.registry.body_of(mapped)
        assert body is not None
        ctx.note(opening=self.config.opening, stage="approach", object=ctx.world.body_name(body.body))
        approach = yield from go_to(ctx, instance_goal(ctx, mapped), self.config.navigation, self.config.max_navigation_steps)
        stood_elsewhere = self.config.opening == "magic" and goal_was_blocked(ctx, approach)
        if stood_elsewhere:
            # the way there was free, the approach pose is not: stand elsewhere around the object
            # (as a robot cornered by the swing does) instead of failing the same way at every try;
            # where none leaves room it is a failed try, as when the swing corners it on arrival
            ctx.note(stand_elsewhere=True)
            approach = yield from _stand_elsewhere(ctx, body, self.config.navigation, self.config.max_navigation_steps)
        if approach.status != Status.SUCCESS:
            ctx.note(kind=opening_kind(body, ctx.pose), opened=False)
            if could_not_get_there(ctx, approach) or stood_elsewhere:
                # a failed try like an opening that failed, so the object is given up after a few. Else
                # a selector can choose it again and again: the shipped HIMOS selector drove at
                # one cabinet 457 times in unseen_07 (k = 6, seed 1) until the episode stalled,
                # and on TIAGo Pro timed out at one 100 times in unseen_05 (k = 1, seed 0)
                mapped.count_failed_opening(self.config.give_up_after)
            return approach
        # what the episode records keep of each opening (benchmarks/openings_in_episodes.py)
        # ... and where the robot stood when it began (x, y, yaw): an opening that fails from
        # an arrival pose can be tried again from there (benchmarks/bench_home_doors.py)
        pose = ctx.pose
        ctx.note(stage="opening", kind=opening_kind(body, pose), base_pose=[round(pose.x, 3), round(pose.y, 3), round(pose.yaw, 3)])
        started, ticks = time.perf_counter(), ctx.task.ticks
        result = yield from self._open(ctx, mapped, body)
        # wall_time: like the record's own, the one value that differs between runs of the same episode
        ctx.note(
            opened=body.is_open,
            joint_position=round(body.joint_position, 3),  # a part left short of its clear position can block the planner
            opening_ticks=ctx.task.ticks - ticks,
            wall_time=round(time.perf_counter() - started, 3),
        )
        if result.status != Status.SUCCESS:
            if result.reason != FailureReason.TIMEOUT:
                # given up, it is released from its slot at the next decision and offered to no
                # selector again (a locked door above all)
                mapped.count_failed_opening(self.config.give_up_after)
            return result
        if mapped.kind == SemanticClass.DOOR:
            ctx.reward(RewardComponent.DOOR_OPENED, DOOR_REWARD)
            ctx.traversability.invalidate()  # type: ignore[union-attr]
        else:
            ctx.mark_searched(mapped)
        return result

    def _open(self, ctx: SkillContext, mapped: MappedInstance, body: Articulated) -> StepGenerator:
        """One opening attempt from in front of the object (it is reached already)."""
        if self.config.opening == "physical":
            return (yield from self._physical_open(ctx, mapped, body))
        if isinstance(body, DoorBody) and body.locked:
            for _ in range(min(self.config.steps, ctx.steps_left)):
                ctx.wait(kind="interaction")
                yield
            return Execution.failure(FailureReason.EXECUTION, f"{mapped.name} is locked")
        failed = ctx.rng.random() < self.config.failure_probability
        yield from _clear_the_swing(ctx, body)
        if _swing_hits_robot(ctx.world, body):  # cornered: stand somewhere else around it
            moved = yield from _stand_elsewhere(ctx, body, self.config.navigation, self.config.max_navigation_steps)
            if moved.status != Status.SUCCESS:
                return moved
        return (yield from self._magic_open(ctx, body, failed))

    def _physical_open(self, ctx: SkillContext, mapped: MappedInstance, body: Articulated) -> StepGenerator:
        """The arm really opens it (himos_skills.manipulation.opening); a locked door is found locked by pushing.

        The opening tries the pose the robot stands at first, then the approach pose
        navigation aimed for (driving stops up to 0.3 m off it), then its own candidates.
        """
        rng = np.random.default_rng(int(ctx.rng.integers(1 << 31)))
        # a hinged part is pushed or pulled on until it cuts no way the planner has with it
        # wide open (if the arm gets it there): room doors left at the usual 1.35 rad aim kept
        # 5 of 21 unseen doorways shut, a cabinet door at 1.24 rad a corridor
        hinged = isinstance(body, DoorBody) or (isinstance(body, ContainerBody) and body.kind == "cabinet")
        aim = clear_position(ctx.traversability, body) if hinged and ctx.traversability is not None else None
        # poses the base cannot drive to straight are driven to round what stands between (planned)
        route = planned_route(ctx) if ctx.traversability is not None else None
        steps = open_physically(ctx.world, body, self._opening_config(), rng=rng, preferred=(_facing(instance_goal(ctx, mapped)),), aim=aim, route=route)
        outcome, timeout = yield from play_motion(ctx, steps, "opening", keep_physics=True)
        if timeout is not None:
            return timeout
        _note_how(ctx, outcome)
        # the opening tucks the arm before it returns; where it found no way back, the next
        # navigation tucks it before the base moves, or refuses to move (skills.motion.go_to)
        out = "" if outcome.arm_tucked else "; the arm is still out: navigation tucks it before the base moves, or refuses to move"
        if outcome.ajar and isinstance(body, DoorBody):  # no pose pulls it open: pulled ajar, pushed on from behind
            ajar_at = body.joint_position
            timeout = yield from self._push_on(ctx, body, aim, rng)
            if timeout is not None:
                return timeout
            if body.is_open:
                return Execution.success(f"opened the {_kind_of(body)} physically to {_joint_text(body)} (pulled ajar to {ajar_at:.2f} rad, then pushed from its other face)")
            ctx.note(failure=OpeningFailure.JOINT_LIMIT.value)
            return Execution.failure(FailureReason.EXECUTION, f"physical opening failed: pulled ajar to {ajar_at:.2f} rad, and its other face was not pushed open (push-on: {ctx.noted('push_on')})")
        if outcome.failure is not None or not body.is_open:
            reason = outcome.failure or OpeningFailure.JOINT_LIMIT
            ctx.note(failure=reason.value)
            if outcome.held_fast:
                ctx.note(held_fast=True)
                if self.config.give_up_held_fast:
                    mapped.give_up()
            return Execution.failure(PHYSICAL_FAILURES[reason], f"physical opening failed ({reason.value}): {outcome.message}{out}")
        if isinstance(body, DoorBody) and aim is not None and body.joint_position < aim - PUSH_ON_SHORTFALL:  # a cabinet's handle is on one face only
            timeout = yield from self._push_on(ctx, body, aim, rng)
            if timeout is not None:
                return timeout
        return Execution.success(f"opened the {_kind_of(body)} physically to {_joint_text(body)}")

    def _push_on(self, ctx: SkillContext, body: DoorBody, aim: float, rng: np.random.Generator) -> Generator[None, None, Execution | None]:
        """Push an open door on towards its clear position from the face its handle moves away from.

        A pulled room door stops where the arm cannot follow the handle round (about 1.2
        rad, against clear positions up to 1.56 in the unseen homes): the robot goes to stand
        against the handle's opening direction (:func:`push_on_pose`) and pushes the leaf on
        from its other face. A pushed door left short is pushed on the same way, from nearer
        (its handle moves away from the side the robot is on). The door is open either way: a push-on that cannot be reached or fails
        only leaves it where it was (noted as ``push_on``). Returns the timeout if the
        episode ran out of steps, else None.
        """
        before = body.joint_position
        pose = push_on_pose(ctx.world, body, ObjectJoint(ctx.world, body))
        preferred: tuple[BasePose, ...] = ()
        if body.spec.swing_side(ctx.world.robot.pose.xy) * body.spec.swing_side(pose.xy) > 0:  # not across the doorway
            ahead = (pose.x + math.cos(pose.yaw), pose.y + math.sin(pose.yaw))
            moved = yield from go_to(ctx, Goal((pose.x, pose.y), GOAL_TOLERANCE, ahead), self.config.navigation, self.config.max_navigation_steps)
            if moved.status != Status.SUCCESS:
                ctx.note(push_on="not reached")
                return moved if moved.reason == FailureReason.TIMEOUT else None
            preferred = (pose,)
        # else a door pulled ajar: that pose lies beyond the doorway (its leaf's other face still
        # faces the doorway), and the leaf is pushed on from where the robot stands, its edge
        # reached from inside the room (the opening's own placement picks the pose)
        route = planned_route(ctx) if ctx.traversability is not None else None
        steps = open_physically(ctx.world, body, self._opening_config(), rng=rng, preferred=preferred, aim=aim, push=True, route=route)
        outcome, timeout = yield from play_motion(ctx, steps, "opening", keep_physics=True)
        if timeout is not None:
            return timeout
        _note_how(ctx, outcome, "push_on_")
        ctx.note(push_on="pushed" if body.joint_position > before + PUSH_ON_SHORTFALL else (outcome.failure.value if outcome.failure else "no further"))
        return None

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
                    ctx.wait(kind="interaction")
                    yield
                    break
            ctx.wait(kind="interaction")
            yield
        if failed or not body.is_open:
            return Execution.failure(FailureReason.EXECUTION, "the opening failed; the object did not move" if body.joint_position == start else "the robot blocked the opening")
        return Execution.success()


def _note_how(ctx: SkillContext, outcome: OpeningResult, prefix: str = "") -> None:
    """Note in the record what an opening (or its push-on, ``prefix`` "push_on_") did beyond the usual: the robot's other arm opened it (or tried last), its base went along an SE(2)-planned path to where it opened from, a door that nothing opened was moved a little to feel its lock."""
    if outcome.arm:
        ctx.note(**{f"{prefix}arm": outcome.arm})
    if outcome.planned_approach:
        ctx.note(**{f"{prefix}planned_approach": True})
    if outcome.lock_probe:
        ctx.note(**{f"{prefix}lock_probe": True})
