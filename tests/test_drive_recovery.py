"""Driven navigation recovers from what its base runs into: back off, replan around it, go on.

A physical robot meets obstacles its planning map does not show (a chair moved, furniture the
grid rounds away, a corner its pure-pursuit path cuts). Each test puts a pillar the
traversability map does not know on the planned path; the drive must still arrive.
"""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
from conftest import make_context

from himos_skills.sim.episode import TargetPlacement
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World
from himos_skills.skills import motion
from himos_skills.skills.builtin import NavigateToInstance
from himos_skills.skills.outcome import Status

PILLAR_XY = (5.6, 2.0)  # on the straight path through the doorway to the plant
PILLAR_HALF = 0.08  # m


def _unmapped_pillar(world: World) -> None:
    shape = world.client.createCollisionShape(p.GEOM_BOX, halfExtents=[PILLAR_HALF, PILLAR_HALF, 0.5])
    body = world.client.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape, basePosition=[*PILLAR_XY, 0.5])
    world._obstacles.add(body)  # an obstacle to the robot, never rasterised into the traversability map
    world.semantics.set_stuff(body, SemanticClass.OBSTACLE)  # the camera maps it as what it is
    world.semantics.rebuild(world.client.getNumBodies())


def _drive_to_plant(world: World, yaw: float = 0.0):
    ctx = make_context(world, targets=[TargetPlacement("plant", 6.9, 2.0)], start=(2.6, 2.0, yaw))
    world.set_open(world.doors[0])
    ctx.traversability.invalidate()
    ctx.wait()
    _unmapped_pillar(world)
    plant = next(m.slot for m in ctx.registry.mapped(SemanticClass.TARGET))
    return ctx, NavigateToInstance(mode="drive").run(ctx, slot=plant)


@pytest.mark.parametrize("robot", ["tiago", "tiago_pro"])
def test_a_drive_that_runs_into_an_unmapped_obstacle_replans_around_it_and_arrives(two_rooms, robot: str) -> None:
    with World(two_rooms, robot=robot) as world:
        ctx, outcome = _drive_to_plant(world)
        assert outcome.succeeded, outcome.message
        assert outcome.details.get("drive_replans", 0) >= 1
        assert outcome.found == ["plant"]
        assert not world.robot_in_collision()


def test_an_omnidirectional_base_whose_move_is_refused_while_it_faces_its_path_replans_too(two_rooms) -> None:
    """TIAGo Pro's approach in unseen_05 stood still for its whole tick budget, 100 times in a
    row: its move was refused, its turn alone was taken (it already faced along the path, so the
    turn left it where it was), and no collision was counted. Started a hair off the path's
    heading, it meets the pillar facing along the path, turning by less than a thousandth of a
    radian a tick: a step that leaves the base where it was counts as refused."""
    with World(two_rooms, robot="tiago_pro") as world:
        ctx, outcome = _drive_to_plant(world, yaw=0.01)
        assert outcome.succeeded, outcome.message
        assert outcome.details.get("drive_replans", 0) >= 1


def test_without_replanning_the_same_drive_is_stuck(two_rooms, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(motion, "DRIVE_REPLANS", 0)
    with World(two_rooms, robot="tiago") as world:
        _, outcome = _drive_to_plant(world)
        assert not outcome.succeeded and outcome.details.get("drive_stuck")


def test_a_replan_narrows_its_margin_where_the_wide_one_closes_a_doorway(two_rooms) -> None:
    """A contact at the doorway's jamb, kept wide of on a late attempt, would shut the doorway:
    the replan then keeps a narrower margin and still goes through."""
    with World(two_rooms, robot="tiago") as world:
        ctx = make_context(world, start=(2.6, 2.0, 0.0))
        world.set_open(world.doors[0])
        ctx.traversability.invalidate()
        goal = motion.Goal(point=(6.5, 2.0), tolerance=0.1)
        jamb = np.array([world.doors[0].spec.latch])  # where the base touched the doorway's far jamb
        replan = motion._replanner(ctx, goal)
        path = replan(jamb, motion.DRIVE_REPLANS + 1)
        assert path is not None and path[-1][0] > world.doors[0].spec.center[0]  # through the doorway


def test_the_omnidirectional_base_along_a_wall_moves_off_it_before_it_turns(two_rooms) -> None:
    """TIAGo Pro's long side 3 cm from a wall: turning in place swings a corner into it.

    The follower translates and turns in one command; where that move is refused, the drive
    takes the part of it that is free (the translation away from the wall, then the turn)
    instead of refusing the whole command tick after tick.
    """
    with World(two_rooms, robot="tiago_pro") as world:
        ctx = make_context(world, start=(1.5, 0.36, 0.0))
        assert not world.robot_in_collision() and world.base_move_collides(np.array([0.0, 0.0, 1.0]))  # a turn in place hits the wall
        before = ctx.task.collisions
        outcome = _run(motion.go_to(ctx, motion.Goal((1.5, 2.0), 0.15), "drive", 200))
        assert outcome.status == Status.SUCCESS, outcome.message
        assert ctx.task.collisions == before  # no move refused: none replanned around
        assert ctx.pose.y > 1.8


def _run(steps):
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value


def test_an_object_whose_driven_approach_keeps_getting_stuck_is_given_up(two_rooms, monkeypatch: pytest.MonkeyPatch) -> None:
    from himos_skills.sim.episode import ContainerPlacement
    from himos_skills.skills.builtin import OpenInstance

    monkeypatch.setattr(motion, "DRIVE_REPLANS", 0)
    with World(two_rooms, robot="tiago") as world:
        ctx = make_context(world, containers=[ContainerPlacement("drawer", 7.69, 2.0, np.pi)], start=(2.6, 2.0, 0.0))
        world.set_open(world.doors[0])
        ctx.traversability.invalidate()
        ctx.wait()
        _unmapped_pillar(world)  # on the way through the doorway to the drawer
        drawer = next(m for m in ctx.registry.mapped(SemanticClass.CONTAINER))
        skill = OpenInstance(navigation="drive", give_up_after=3)
        for attempt in range(3):
            assert not drawer.given_up
            outcome = skill.run(ctx, slot=drawer.slot)
            assert not outcome.succeeded and outcome.details.get("drive_stuck"), outcome.message
        assert drawer.given_up  # no selector is offered it again


def test_tiago_pro_wedged_diagonally_in_a_small_bathroom_slides_to_where_it_can_turn_and_leaves() -> None:
    """unseen_04's 1.5 by 1.45 m bathroom, where a driven episode left TIAGo Pro at (1.29, 3.32)
    facing -0.85 rad: the turn to face out through the door touches a wall, the translation
    out touches it too, and the episode's last 12 frontier explorations stuck "after 0 of N
    waypoints". The drive slides the base to a spot where every heading of the turn is free,
    turns there and drives out."""
    import math

    from himos_skills.sim.apartment import apartment_path, load_apartment
    from himos_skills.sim.episode import EpisodeLayout
    from himos_skills.skills.context import SkillContext

    with World(load_apartment(apartment_path("unseen_04")), robot="tiago_pro") as world:
        ctx = SkillContext.start(world, EpisodeLayout("unseen_04", 0, [], [], (1.29, 3.32, -0.85), shortest_path=math.inf), mode="eval", seed=0)
        door = next(d for d in world.doors if d.spec.name == "door_living_room_bathroom_2")
        world.set_open(door, 1.35)
        ctx.traversability.invalidate()
        out = np.array([[1.9, 3.4], [2.4, 3.4], [2.9, 3.4]])  # through the doorway into the living room
        follower = motion.PathFollower.for_robot(world.robot.spec)
        command = follower.command(ctx.pose, np.vstack([ctx.pose.xy, out]))
        assert all(world.base_move_collides(c) for c in (command, *motion._parts(ctx, command)))  # wedged: nothing the follower does is free
        ticks = _run(motion.turn_where_there_is_room(ctx, follower, np.vstack([ctx.pose.xy, out])))
        assert ticks is not None and not world.robot_in_collision()
        assert abs(math.remainder(ctx.pose.yaw - follower.heading(ctx.pose, np.vstack([ctx.pose.xy, out])), math.tau)) < 0.3
        outcome = _run(motion.go_to(ctx, motion.Goal((2.9, 3.4), 0.15), "drive", 200))
        assert outcome.status == Status.SUCCESS, outcome.message


@pytest.mark.parametrize(("turns", "escapes"), [(0, 0), (motion.DRIVE_TURNS, 0), (0, motion.DRIVE_ESCAPES)])
def test_the_wedged_drive_out_of_the_small_bathroom_sticks_without_a_turn_where_there_is_room_or_an_escape(
    turns: int, escapes: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Either recovery alone gets it out: the turn at a spot with room, or the SE(2) escape."""
    import math

    from himos_skills.sim.apartment import apartment_path, load_apartment
    from himos_skills.sim.episode import EpisodeLayout
    from himos_skills.skills.context import SkillContext

    monkeypatch.setattr(motion, "DRIVE_TURNS", turns)
    monkeypatch.setattr(motion, "DRIVE_ESCAPES", escapes)
    with World(load_apartment(apartment_path("unseen_04")), robot="tiago_pro") as world:
        ctx = SkillContext.start(world, EpisodeLayout("unseen_04", 0, [], [], (1.29, 3.32, -0.85), shortest_path=math.inf), mode="eval", seed=0)
        world.set_open(next(d for d in world.doors if d.spec.name == "door_living_room_bathroom_2"), 1.35)
        ctx.traversability.invalidate()
        outcome = _run(motion.go_to(ctx, motion.Goal((2.9, 3.4), 0.15), "drive", 200))
        assert (outcome.status == Status.SUCCESS) == (turns + escapes > 0), outcome.message


def _wedged_beside_the_bathroom_door(world: World):
    """unseen_02, seed 2, k = 3: TIAGo Pro stood at (2.52, 3.94) facing 0.785 rad beside the first
    bathroom's open leaf (1.44 rad), free to move 5 cm in 2 of 16 directions, and six frontier
    explorations in a row from there stuck "after 0 of N waypoints" (turns and replans tried)."""
    import math

    from himos_skills.sim.episode import EpisodeLayout
    from himos_skills.skills.context import SkillContext

    ctx = SkillContext.start(world, EpisodeLayout("unseen_02", 0, [], [], (2.52, 3.94, math.pi / 4), shortest_path=math.inf), mode="eval", seed=0)
    world.set_open(next(d for d in world.doors if d.spec.name == "door_bathroom_1_corridor"), 1.44)
    world.robot.set_pose(motion.BasePose(2.52, 3.94, math.pi / 4))  # the layout's start was moved off the closed leaf
    ctx.traversability.invalidate()
    return ctx


def _free_directions(world: World) -> int:
    import math

    pose = world.robot.pose
    return sum(not world.base_collides_at(motion.BasePose(pose.x + 0.05 * math.cos(a * math.tau / 16), pose.y + 0.05 * math.sin(a * math.tau / 16), pose.yaw)) for a in range(16))


@pytest.mark.parametrize("escapes", [0, motion.DRIVE_ESCAPES])
def test_tiago_pro_wedged_beside_an_open_leaf_drives_out_along_an_se2_path(escapes: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """Where turning, turning at a spot with room and replanning all leave it stuck, the base
    plans its way out in SE(2) (turning and translating together) to the path ahead and drives
    on: without the escape the same drive is stuck. Where the escape leaves the base depends on
    OMPL's stream, which the process's earlier tests have drawn from: in about 1 draw in 14 it
    ends at a heading from which the drive sticks again further on (one escape per drive), so
    the test asks that it left the wedge, and that most draws arrive is measured, not asserted."""
    from himos_skills.manipulation.arm_planner import seed_planner
    from himos_skills.planning.base_escape import plan_escape
    from himos_skills.sim.apartment import apartment_path, load_apartment

    seed_planner(0)
    monkeypatch.setattr(motion, "DRIVE_ESCAPES", escapes)
    planned = []
    monkeypatch.setattr(motion, "plan_escape", lambda *args: planned.append(escape := plan_escape(*args)) or escape)
    with World(load_apartment(apartment_path("unseen_02")), robot="tiago_pro") as world:
        ctx = _wedged_beside_the_bathroom_door(world)
        assert not world.robot_in_collision() and _free_directions(world) <= 3  # the wedge is real
        start = world.robot.pose
        outcome = _run(motion.go_to(ctx, motion.Goal((3.0, 4.6), 0.2), "drive", 200))
        assert not world.robot_in_collision()
        assert len(planned) == escapes and all(path is not None for path in planned)
        left = float(((world.robot.pose.xy - start.xy) ** 2).sum() ** 0.5)
        if escapes == 0:
            assert outcome.status != Status.SUCCESS and left < 0.1, outcome.message  # stuck where it was
        else:  # out of the wedge along the planned path, then on to the goal (or stuck again further on)
            assert left > 0.3 and _free_directions(world) > 3, outcome.message
