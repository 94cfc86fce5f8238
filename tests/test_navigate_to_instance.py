"""Instance navigation: reaches every mapped instance that is reachable, in both modes."""

import math
from dataclasses import replace

import numpy as np
import pytest
from conftest import make_context

from himos_skills.planning.grid_planner import plan_path
from himos_skills.sim.apartment import apartment_path, load_apartment
from himos_skills.mapping.config import MapConfig
from himos_skills.sim.episode import ContainerPlacement, EpisodeLayout, TargetPlacement, sample_episode
from himos_skills.sim.robot import BasePose
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World
from himos_skills.skills.builtin import FrontierExploration, NavigateToInstance
from himos_skills.skills.context import SkillContext
from himos_skills.skills.motion import instance_goal
from himos_skills.skills.outcome import FailureReason, RewardComponent, Status


@pytest.mark.parametrize("scene,seed", [("seen_02", 0), ("unseen_04", 3)])
def test_navigation_reaches_every_mapped_reachable_instance(scene: str, seed: int) -> None:
    apartment = load_apartment(apartment_path(scene))
    with World(apartment) as world:
        layout = sample_episode(apartment, world.catalog, seed, world.robot.spec.base_radius, mode="eval", num_objects=6)
        ctx = SkillContext.start(world, layout, mode="eval", seed=seed)
        for door in world.doors:
            world.set_open(door)
        ctx.traversability.invalidate()
        explore = FrontierExploration()
        while explore.is_valid(ctx) and ctx.steps < 400:
            explore.run(ctx)
        navigate = NavigateToInstance()
        tried = 0
        for mapped in ctx.registry.mapped():
            if not navigate.is_valid(ctx, slot=mapped.slot):
                continue  # found targets and open doors are no navigation goals
            goal = instance_goal(ctx, mapped)
            traversable, grid = ctx.traversability.get()
            reachable = plan_path(traversable, grid, (ctx.pose.x, ctx.pose.y), goal.point, goal.tolerance).reached_goal
            outcome = navigate.run(ctx, slot=mapped.slot)
            if reachable:
                tried += 1
                assert outcome.status == Status.SUCCESS, f"{mapped.name}: {outcome.message}"
                assert math.dist((ctx.pose.x, ctx.pose.y), goal.point) <= ctx.navigation_goal[1] + 1e-6
            else:  # no plan to the nominal goal: a planning failure, or the skill's fallback goal
                # (a door's approach moves to the nearest cell the robot can reach) got it there
                assert outcome.status == Status.SUCCESS or outcome.reason == FailureReason.PLANNING, outcome.message
        assert tried >= 2


@pytest.mark.parametrize("robot", ["tiago", "tiago_pro"])
def test_drive_mode_follows_the_path_with_the_base_controller(two_rooms, robot: str) -> None:
    with World(two_rooms, robot=robot) as world:
        ctx = make_context(world, targets=[TargetPlacement("plant", 6.5, 2.0)], start=(2.6, 2.0, 0.0))
        world.set_open(world.doors[0])  # a layout starts with doors closed
        ctx.traversability.invalidate()
        ctx.wait()
        plant = next(m.slot for m in ctx.registry.mapped(SemanticClass.TARGET))
        outcome = NavigateToInstance(mode="drive").run(ctx, slot=plant)
        assert outcome.succeeded, outcome.message
        assert outcome.found == ["plant"]
        assert outcome.duration > outcome.path_length / (world.robot.spec.max_linear_velocity * world.config.control_dt) * 0.9
        assert ctx.task.collisions <= 3


def test_teleport_mode_charges_each_waypoint_and_observes_from_it(two_rooms_world) -> None:
    box = ContainerPlacement("cabinet", 6.0, 3.69, -np.pi / 2)
    ctx = make_context(two_rooms_world, containers=[box], start=(1.0, 1.0, 0.0))
    two_rooms_world.set_open(two_rooms_world.doors[0])  # a layout starts with doors closed
    ctx.traversability.invalidate()
    ctx.wait()
    cabinet = [m for m in ctx.registry.mapped(SemanticClass.CONTAINER)]
    if not cabinet:  # not in view from the start: look through the doorway first
        ctx.teleport(ctx.pose.__class__(3.3, 2.0, 0.3))
        cabinet = ctx.registry.mapped(SemanticClass.CONTAINER)
    explored_before = ctx.semantic_map.explored.sum()
    outcome = NavigateToInstance().run(ctx, slot=cabinet[0].slot)
    assert outcome.succeeded
    waypoints = round(-outcome.rewards[RewardComponent.WAYPOINT] / 0.05)
    assert waypoints >= 6 and outcome.duration in (waypoints, waypoints + 1)  # + one turn to face it
    assert ctx.semantic_map.explored.sum() > explored_before  # it mapped on the way


def _unseeable_plant_context(world: World) -> SkillContext:
    """A plant in the right room under a seen rule no target can meet, the door open."""
    layout = EpisodeLayout("two_rooms", 0, [], [TargetPlacement("plant", 6.5, 2.0)], (2.6, 2.0, 0.0), shortest_path=math.inf)
    ctx = SkillContext.start(world, layout, mode="eval", seed=0, map_config=MapConfig(target_seen_min_cells=100_000))
    world.set_open(world.doors[0])
    ctx.traversability.invalidate()
    ctx.wait()
    return ctx


def test_a_target_reached_but_not_seen_fails_and_is_given_up_until_it_is_seen(two_rooms) -> None:
    """The v2 stall: SGoLAM+ went back to a target under furniture, 0 steps a visit, until the
    tree declared the episode stalled. Each visit that leaves it unseen is a failure now."""
    with World(two_rooms) as world:
        ctx = _unseeable_plant_context(world)
        plant = next(iter(ctx.registry.mapped(SemanticClass.TARGET)))
        navigate = NavigateToInstance(give_up_after=2)
        first = navigate.run(ctx, slot=plant.slot)
        assert first.reason == FailureReason.EXECUTION and "not seen" in first.message and "visit 1" in first.message, first.message
        assert math.dist(ctx.pose.xy, (6.5, 2.0)) <= ctx.task.config.found_distance
        assert not plant.given_up
        second = navigate.run(ctx, slot=plant.slot)
        assert second.reason == FailureReason.EXECUTION and "given up" in second.message
        ctx.prepare_decision()
        assert plant.released and ctx.instance(plant.slot) is None  # no selector is offered it
        # seen from afar after all: offered again, as a new instance, and navigation finds it
        assert ctx.teleport(BasePose(2.6, 2.0, 0.0))
        ctx.map_config = MapConfig()
        ctx.wait()
        ctx.wait()
        again = ctx.registry.by_label[plant.label]
        assert again is not plant and not again.given_up and ctx.instance(again.slot) is again
        assert navigate.run(ctx, slot=again.slot).succeeded
        assert ctx.task.success


def test_a_driven_navigation_that_keeps_timing_out_gives_its_instance_up(two_rooms_world) -> None:
    """The shipped HIMOS selector on TIAGo Pro chose one driven navigation 87 times in unseen_06,
    each timing out and going back to where it began, until the episode stalled."""
    ctx = make_context(two_rooms_world, start=(1.0, 1.0, 0.0))
    door = next(iter(ctx.registry.mapped(SemanticClass.DOOR)))
    navigate = NavigateToInstance(mode="drive", max_steps=2, give_up_after=3)
    for visit in range(1, 4):
        ctx.prepare_decision()
        assert navigate.run(ctx, slot=door.slot).reason == FailureReason.TIMEOUT
        assert door.failed_visits == visit
    assert door.given_up
    ctx.prepare_decision()
    assert ctx.instance(door.slot) is None  # no selector is offered it


def test_sgolam_gives_an_unseeable_target_up_instead_of_stalling(two_rooms) -> None:
    from himos_skills.paths import TREES_DIR
    from himos_skills.tree.loader import load_tree

    tree = load_tree(TREES_DIR / "sgolam.yaml")
    with World(two_rooms) as world:
        ctx = _unseeable_plant_context(world)
        ctx.task.config = replace(ctx.task.config, max_steps=150)
        tree.run_episode(ctx)
        assert not tree.runtime.stalled
        assert ctx.steps == 150  # it explored on to the step limit
        visits = [d for d in tree.runtime.statistics.decisions if d.outcome.skill == "navigate_to_instance"]
        assert 1 <= len(visits) <= 3


def test_a_target_goal_whose_nearest_reachable_cell_is_out_of_reach_is_a_planning_failure(two_rooms_world) -> None:
    """Found in the #18 protocol: a plant beside a bed whose floor an open leaf covered; the
    nearest cell the robot could reach was 1.46 m off, outside the 1.3 m found distance, and
    each 'arrival' there found nothing. Navigation says it cannot get within reach instead."""
    from himos_skills.skills.motion import Goal, go_to

    ctx = make_context(two_rooms_world, start=(1.0, 1.0, 0.0))
    table = (2.0, 3.0)  # the two-room home's 1.2 x 0.8 m table: its centre's nearest reachable cell is over 0.7 m off

    def run(goal: Goal):  # noqa: ANN202
        steps = go_to(ctx, goal, "teleport", 300)
        try:
            while True:
                next(steps)
        except StopIteration as stop:
            return stop.value

    refused = run(Goal(table, 0.0, table, snap_radius=1.0, reach=0.5))
    assert refused.status == Status.FAILURE and refused.reason == FailureReason.PLANNING and "within 0.50 m" in refused.message
    assert ctx.pose.x == 1.0 and ctx.pose.y == 1.0  # it did not move
    arrived = run(Goal(table, 0.0, table, snap_radius=1.0))  # without a reach: as close as it gets
    assert arrived.status == Status.SUCCESS and math.dist((ctx.pose.x, ctx.pose.y), table) > 0.5


@pytest.mark.parametrize("mode", ["teleport", "drive"])
def test_a_teleported_robot_that_cannot_turn_to_face_its_goal_steps_to_where_it_can(mode: str) -> None:
    """unseen_01 (k = 6, seed 0): TIAGo Pro beside the kitchen cabinet, facing along the room,
    its 0.77 m base's back corner against the teddy on the floor whenever it turned towards the
    cabinet. It opened the cabinet facing away, the book inside was never seen, and the cabinet
    counted as searched. Teleported, it now steps up to 0.3 m to where it can face the cabinet;
    driven, it turns in place or not at all (noted)."""
    from himos_skills.skills.motion import Goal, go_to

    with World(load_apartment(apartment_path("unseen_01")), robot="tiago_pro") as world:
        start = (1.38, 4.66, math.pi / 2)
        cabinet = ContainerPlacement("cabinet", 2.54, 4.444, math.pi)
        layout = EpisodeLayout("unseen_01", 0, [cabinet], [TargetPlacement("teddy", 0.95, 4.9)], start, shortest_path=math.inf)
        ctx = SkillContext.start(world, layout, mode="eval", seed=0)
        facing = math.atan2(cabinet.y - start[1], cabinet.x - start[0])
        world.robot.set_pose(BasePose(start[0], start[1], facing))
        assert world.robot_in_collision()  # the turn in place is refused
        world.robot.set_pose(BasePose(*start))
        outcome = None
        steps = go_to(ctx, Goal((start[0], start[1]), 0.2, (cabinet.x, cabinet.y)), mode, 10)
        try:
            while True:
                next(steps)
        except StopIteration as stop:
            outcome = stop.value
        assert outcome is not None and outcome.status == Status.SUCCESS  # already there
        pose = ctx.pose
        if mode == "teleport":
            assert 0.0 < math.dist((pose.x, pose.y), start[:2]) <= 0.3 + 1e-9
            assert abs(math.remainder(pose.yaw - math.atan2(cabinet.y - pose.y, cabinet.x - pose.x), math.tau)) < 1e-6
            assert not world.robot_in_collision()
        else:
            assert (pose.x, pose.y, pose.yaw) == pytest.approx(start)
