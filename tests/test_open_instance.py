"""Opening: the 15% magic failure rate, locked doors, +3 per door, containers reveal targets."""

import dataclasses

import numpy as np
import pytest
from conftest import make_context

from himos_skills.sim.episode import ContainerPlacement, TargetPlacement
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.builtin import NavigateToInstance, OpenInstance
from himos_skills.skills.outcome import FailureReason, RewardComponent, Status

DRAWER_BY_LEFT_WALL = ContainerPlacement("drawer", 2.0, 0.31, np.pi / 2)


def slot_of(ctx, kind: SemanticClass) -> int:
    return next(m.slot for m in ctx.registry.mapped(kind))


def test_magic_opening_fails_fifteen_percent_of_the_time(two_rooms_world) -> None:
    ctx = make_context(two_rooms_world, start=(2.6, 2.0, 0.0))  # facing the door
    door_slot = slot_of(ctx, SemanticClass.DOOR)
    skill = OpenInstance(steps=1)
    door = two_rooms_world.doors[0]
    tries, failures = 600, 0
    ctx.task.config = ctx.task.config.__class__(max_steps=10_000)  # room for many tries
    for _ in range(tries):
        door.set_joint_position(0.0)
        ctx.traversability.invalidate()
        outcome = skill.run(ctx, slot=door_slot)
        if outcome.status == Status.FAILURE:
            assert outcome.reason == FailureReason.EXECUTION and door.joint_position == 0.0  # nothing moved
            failures += 1
        else:
            assert door.is_open
    assert failures / tries == pytest.approx(0.15, abs=0.045)  # 3 standard deviations


def test_locked_doors_never_open(two_rooms) -> None:
    from himos_skills.sim.world import World

    data = two_rooms.model_dump()
    data["doors"][0]["locked"] = True
    with World(type(two_rooms).model_validate(data)) as world:
        ctx = make_context(world, start=(2.6, 2.0, 0.0))
        slot = slot_of(ctx, SemanticClass.DOOR)
        for _ in range(5):
            outcome = OpenInstance(failure_probability=0.0).run(ctx, slot=slot)
            assert outcome.reason == FailureReason.EXECUTION and "locked" in outcome.message
        assert world.doors[0].joint_position == 0.0


def test_opening_a_door_pays_three_and_unblocks_navigation(two_rooms_world) -> None:
    world = two_rooms_world
    target = TargetPlacement("plant", 6.5, 2.0)
    ctx = make_context(world, targets=[target], start=(2.6, 2.0, 0.0))
    world.set_open(world.doors[0])  # a glimpse through the doorway maps the plant ...
    ctx.wait()
    world.doors[0].set_joint_position(0.0)  # ... and the door is shut again
    ctx.traversability.invalidate()
    plant = slot_of(ctx, SemanticClass.TARGET)
    blocked = NavigateToInstance().run(ctx, slot=plant)
    assert blocked.status == Status.FAILURE and blocked.reason == FailureReason.PLANNING
    opened = OpenInstance(failure_probability=0.0).run(ctx, slot=slot_of(ctx, SemanticClass.DOOR))
    assert opened.succeeded and opened.rewards[RewardComponent.DOOR_OPENED] == 3.0
    reached = NavigateToInstance().run(ctx, slot=plant)
    assert reached.succeeded and reached.found == ["plant"]
    assert reached.rewards[RewardComponent.TARGET_FOUND] == 10.0
    assert reached.rewards[RewardComponent.WAYPOINT] == pytest.approx(-0.05 * reached.duration, abs=0.051)


@pytest.mark.parametrize("frames", ["every_step", "sparse"])
@pytest.mark.parametrize("kind", ["drawer", "cabinet"])
def test_a_target_in_a_container_is_found_only_after_opening_it(two_rooms_world, kind: str, frames: str) -> None:
    """With frames taken only when the opening is over (sparse), the target is still found by
    the opening's own call: the next skill may move away at once, or take no tick at all."""
    container = ContainerPlacement(kind, 2.0, 0.31, np.pi / 2)
    hidden = TargetPlacement("mug", 2.0, 0.31, container=0)
    ctx = make_context(two_rooms_world, containers=[container], targets=[hidden], start=(2.0, 2.2, -np.pi / 2))
    ctx.map_config = dataclasses.replace(ctx.map_config, frames=frames)
    box = slot_of(ctx, SemanticClass.CONTAINER)
    for _ in range(10):  # standing right in front of the closed container finds nothing
        ctx.wait()
    assert not ctx.task.targets[0].seen and not ctx.task.targets[0].found
    assert not ctx.registry.mapped(SemanticClass.TARGET)
    outcome = OpenInstance(failure_probability=0.0).run(ctx, slot=box)
    assert outcome.succeeded, outcome.message
    assert ctx.task.targets[0].found and outcome.found == ["mug"]
    assert ctx.instance(box).searched
    assert not OpenInstance().is_valid(ctx, slot=box)  # open now: the mask drops it


def test_a_robot_in_the_doors_arc_blocks_the_swing_even_if_clear_of_the_open_leaf(two_rooms_world) -> None:
    """Standing clear of the fully open leaf is not enough: the leaf sweeps through the arc on its way."""
    from himos_skills.sim.robot import BasePose
    from himos_skills.skills.builtin.open_instance import _swing_hits_robot

    world = two_rooms_world
    make_context(world, start=(2.6, 2.0, 0.0))
    door = world.doors[0]
    open_only, in_arc = [], []
    for x in np.arange(3.0, 5.01, 0.1):
        for y in np.arange(0.8, 3.21, 0.1):
            world.robot.set_pose(BasePose(float(x), float(y), 0.0))
            if world.robot_in_collision():
                continue
            door.set_joint_position(door.magic_open_position)
            clear_when_open = not world.client.getClosestPoints(world.robot.body, door.body, 0.01)
            door.set_joint_position(0.0)
            if clear_when_open:
                (in_arc if _swing_hits_robot(world, door) else open_only).append((x, y))
    assert in_arc, "some pose must stand in the arc but clear of the open leaf"
    assert door.joint_position == 0.0  # the check leaves the door where it was


@pytest.mark.parametrize("give_up_after", [3, 1, 0])
def test_an_object_that_keeps_failing_to_open_is_given_up_and_leaves_its_slot(two_rooms, give_up_after: int) -> None:
    from himos_skills.mapping import palette
    from himos_skills.mapping.encoding import colour_table
    from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, ActionSet
    from himos_skills.sim.world import World

    data = two_rooms.model_dump()
    data["doors"][0]["locked"] = True
    with World(type(two_rooms).model_validate(data)) as world:
        ctx = make_context(world, start=(2.6, 2.0, 0.0))
        slot = slot_of(ctx, SemanticClass.DOOR)
        door = ctx.instance(slot)
        skill = OpenInstance(failure_probability=0.0, give_up_after=give_up_after)
        actions = ActionSet(open=skill)
        tries = give_up_after or 5
        for attempt in range(1, tries + 1):
            ctx.prepare_decision()
            assert actions.mask(ctx)[FIRST_INSTANCE_ACTION + slot], f"offered before failed opening {attempt}"
            assert skill.run(ctx, slot=slot).reason == FailureReason.EXECUTION
            assert door.failed_openings == attempt
        ctx.prepare_decision()
        offered = bool(actions.mask(ctx)[FIRST_INSTANCE_ACTION + slot])
        if give_up_after:
            assert door.given_up and door.released and not offered and ctx.instance(slot) is None
            assert tuple(colour_table(ctx.registry, set())[door.label]) == palette.OBSTACLE  # drawn as a wall, not as opened
        else:
            assert not door.given_up and offered and ctx.instance(slot) is door



def test_a_driven_approach_that_keeps_timing_out_gives_its_object_up(two_rooms_world) -> None:
    """TIAGo Pro's driven approach to a cabinet in unseen_05 timed out 100 times in a row (each
    time back to where it began), and the learned selector chose it again each time until the
    episode stalled: a timed-out approach is a failed try too."""
    ctx = make_context(two_rooms_world, start=(1.0, 1.0, 0.0))
    slot = slot_of(ctx, SemanticClass.DOOR)
    door = ctx.instance(slot)
    skill = OpenInstance(navigation="drive", max_navigation_steps=2, give_up_after=3)
    for attempt in range(1, 4):
        ctx.prepare_decision()
        assert skill.run(ctx, slot=slot).reason == FailureReason.TIMEOUT
        assert door.failed_openings == attempt
    assert door.given_up and ctx.registry.body_of(door).joint_position == 0.0  # it never got there


@pytest.mark.parametrize("headings", [1, 16], ids=["no heading fits at the goal", "a heading along the wall fits"])
def test_a_door_the_long_base_finds_no_room_at_is_not_a_failed_opening(monkeypatch, headings: int) -> None:
    """unseen_07, TIAGo Pro in the bedroom facing the bedroom door (k = 4, seed 0): its swing-side
    approach point lies in the bed, and the cell it snaps to keeps the base's width clear but
    not its 0.77 m length. Teleported there, it was refused at the last waypoint at every
    heading it tried, and three such EXECUTION failures gave the door up for good: the vase
    behind it was never found with magic opening. Now the omnidirectional base tries headings
    round the circle (one along the wall fits), and where none fits it looks for another pose
    around the door (``goal_blocked``); either way no pose leaves the leaf room to swing (the
    bed and a chair crowd it), and the door is out of reach from here (PLANNING, which Greedy
    retries once a door opens, not EXECUTION): from the corridor it swings away and opens."""
    import math

    from himos_skills.sim.apartment import apartment_path, load_apartment
    from himos_skills.sim.episode import EpisodeLayout
    from himos_skills.sim.robot import BasePose
    from himos_skills.sim.world import World
    from himos_skills.skills import motion
    from himos_skills.skills.context import SkillContext

    monkeypatch.setattr(motion, "SIDEWAYS_HEADINGS", headings)
    with World(load_apartment(apartment_path("unseen_07")), robot="tiago_pro") as world:
        layout = EpisodeLayout("unseen_07", 0, [], [TargetPlacement("vase", 2.3, 1.05)], (1.16, 3.86, -1.33), shortest_path=math.inf)
        ctx = SkillContext.start(world, layout, mode="eval", seed=0)  # started turned along the room: wedged facing the door (docs/world.md)
        world.robot.set_pose(BasePose(*layout.start))  # where the episode's robot stood (it had been drawn so), facing the door
        ctx.wait()  # a frame from there maps it
        door = next(m for m in ctx.registry.mapped(SemanticClass.DOOR) if world.body_name(ctx.registry.body_of(m).body) == "door door_bedroom_corridor")
        outcome = OpenInstance(failure_probability=0.0).run(ctx, slot=door.slot)
        assert outcome.status == Status.FAILURE and outcome.reason == FailureReason.PLANNING, outcome.message
        assert bool(outcome.details.get("goal_blocked")) == (headings == 1)  # arrived with the ring of headings
        assert door.failed_openings == 1 and not door.given_up  # a failed try (give_up_after counts them), not the end of the door
