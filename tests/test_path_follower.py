"""Path follower: both robots drive from one room to the other through the open door, the
planner reports the far room unreachable behind the closed door, and the controller's shape
(turn in place, slow in sharp turns, omni translation, giving up when stuck) holds."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from himos_skills.planning.grid_planner import plan_path, waypoints
from himos_skills.planning.path_follower import (
    MAX_CONSECUTIVE_COLLISIONS,
    STALL_STEPS,
    TURN_IN_PLACE_ANGLE,
    PathFollower,
)
from himos_skills.sim.apartment import load_apartment
from himos_skills.sim.occupancy import rasterize, traversable
from himos_skills.sim.robot import BasePose
from himos_skills.sim.world import BaseStep, World
from himos_skills.skills.traversability import TraversabilityCache

TWO_ROOMS = Path(__file__).parent / "data" / "two_rooms.yaml"
START = BasePose(1.0, 1.0, 0.0)
GOAL = (7.0, 3.0)
MAX_STEPS = 400  # the route is about 6.5 m at 0.1 m per step (the paper's 1.0 m/s): ~65 steps
ALLOWED_COLLISIONS = 3
RESOLUTION = 0.05


@pytest.fixture(params=["tiago", "tiago_pro"])
def world(request: pytest.FixtureRequest) -> Iterator[World]:
    with World(load_apartment(TWO_ROOMS), robot=request.param) as w:
        yield w


def test_both_robots_follow_a_plan_through_the_open_door(world: World) -> None:
    world.set_open(world.doors[0])
    # the navigation skills' map: walls as the world builds them, the open leaf drawn
    traversable_cells, grid = TraversabilityCache(world).get()
    plan = plan_path(traversable_cells, grid, START.xy, GOAL)
    assert plan.reached_goal
    path = waypoints(plan.points)
    assert world.teleport_base(START)
    follower = PathFollower.for_robot(world.robot.spec)
    assert (follower.max_linear, follower.max_angular) == (1.0, 2.0)  # normalised by the speed the world drives at
    steps: list[BaseStep] = []
    result = follower.follow(world, path, MAX_STEPS, on_step=steps.append)
    assert result.reached and result.reason == "reached"
    assert math.dist(world.robot.pose.xy, GOAL) <= follower.goal_tolerance + RESOLUTION
    assert result.collisions <= ALLOWED_COLLISIONS
    assert result.last_feasible_index == len(path) - 1
    assert len(steps) == result.steps < MAX_STEPS
    assert result.travelled == pytest.approx(sum(s.moved for s in steps))
    assert result.travelled < plan.length * 1.1  # no wandering


def test_the_far_room_is_unreachable_behind_the_closed_door(world: World) -> None:
    grid = rasterize(world.apartment, RESOLUTION, "closed", extra_footprints=[])
    plan = plan_path(traversable(grid, world.robot.spec.base_radius), grid, START.xy, GOAL)
    assert not plan.reached_goal and plan.cells == []


def test_on_step_can_interrupt_and_the_last_waypoint_is_kept(world: World) -> None:
    path = np.array([[1.5, 1.0], [2.0, 1.0], [2.5, 1.0], [3.0, 1.0]])
    assert world.teleport_base(START)
    moved: list[float] = []

    def stop_after_a_metre(step: BaseStep) -> bool:
        moved.append(step.moved)
        return sum(moved) >= 1.05

    result = PathFollower.for_robot(world.robot.spec).follow(world, path, MAX_STEPS, on_step=stop_after_a_metre)
    assert result.reason == "interrupted" and not result.reached
    assert result.last_feasible_index == 1  # past (2.0, 1.0), short of (2.5, 1.0)


# ------------------------------------------------------------- controller shape, no world
DIFF = PathFollower("differential", max_linear=0.6, max_angular=1.2)
OMNI = PathFollower("omnidirectional", max_linear=0.6, max_angular=1.2)


def test_differential_turns_in_place_beyond_sixty_degrees() -> None:
    behind = np.array([[-1.0, 0.3], [-2.0, 0.3]])
    v, w = DIFF.command(BasePose(0.0, 0.0, 0.0), behind)
    assert v == 0.0 and w == pytest.approx(1.0)
    side = np.array([[0.0, -1.0], [0.0, -2.0]])  # 90 degrees to the right
    v, w = DIFF.command(BasePose(0.0, 0.0, 0.0), side)
    assert v == 0.0 and w == pytest.approx(-1.0)


def test_differential_slows_down_the_sharper_the_turn() -> None:
    speeds = []
    for angle in np.radians([0.0, 20.0, 40.0, 55.0]):
        path = np.array([[math.cos(angle), math.sin(angle)], [2 * math.cos(angle), 2 * math.sin(angle)]])
        v, w = DIFF.command(BasePose(0.0, 0.0, 0.0), path)
        speeds.append(v)
        assert w == pytest.approx(0.0, abs=1e-12) if angle == 0 else w > 0
    assert speeds[0] == pytest.approx(1.0)
    assert all(a > b > 0 for a, b in zip(speeds, speeds[1:]))
    assert TURN_IN_PLACE_ANGLE == pytest.approx(math.radians(60))


def test_omni_translates_in_the_body_frame_towards_the_lookahead_point() -> None:
    pose = BasePose(0.0, 0.0, math.pi / 2)  # facing +y
    path = np.array([[1.0, 0.0], [2.0, 0.0]])  # straight ahead in world x: to the robot's right
    vx, vy, w = OMNI.command(pose, path)
    assert vx == pytest.approx(0.0, abs=1e-9) and vy < 0  # sideways to the right
    assert w < 0  # turning to face the path direction (+x)
    assert OMNI.command(BasePose(0.0, 0.0, 0.0), path).shape == (3,)


def test_done_within_the_goal_tolerance() -> None:
    path = np.array([[1.0, 0.0]])
    assert DIFF.done(BasePose(0.9, 0.0, 0.0), path)
    assert not DIFF.done(BasePose(0.8, 0.0, 0.0), path)
    assert DIFF.done(BasePose(0.0, 0.0, 0.0), np.zeros((0, 2)))
    np.testing.assert_array_equal(DIFF.command(BasePose(0.95, 0.0, 0.0), path), [0.0, 0.0])


class _Robot:
    def __init__(self) -> None:
        self.pose = BasePose(0.0, 0.0, 0.0)


class BlockedWorld:
    """A world whose base never moves: every command collides, or (``collide=False``) is a no-op."""

    def __init__(self, collide: bool) -> None:
        self.robot = _Robot()
        self.collide = collide

    def move_base(self, command: np.ndarray) -> BaseStep:
        return BaseStep(moved=0.0, collided=self.collide)


def test_follow_gives_up_after_consecutive_collisions() -> None:
    result = DIFF.follow(BlockedWorld(collide=True), np.array([[1.0, 0.0], [2.0, 0.0]]), MAX_STEPS)
    assert result.reason == "collisions" and not result.reached
    assert result.steps == result.collisions == MAX_CONSECUTIVE_COLLISIONS
    assert result.last_feasible_index == -1


def test_follow_gives_up_without_progress() -> None:
    result = DIFF.follow(BlockedWorld(collide=False), np.array([[1.0, 0.0], [2.0, 0.0]]), MAX_STEPS)
    assert result.reason == "stalled" and result.steps == STALL_STEPS and result.collisions == 0


def test_invalid_drive_is_refused() -> None:
    with pytest.raises(ValueError):
        PathFollower("tracked", 0.6, 1.2)  # type: ignore[arg-type]
