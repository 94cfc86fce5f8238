"""A door's passable angle: open that far, the navigation planner goes through its doorway.

A physically opened door stops where the arm stops; left at the usual 1.35 rad aim, 5 of the
21 unseen doorways stayed shut to the planner's inflated robot, and Greedy lost its k = 2
episodes behind them. The physical opening therefore pushes a room door on to
:func:`passable_angle` where the arm can follow (tests/test_physical_opening.py checks that):
the planner's own threshold, or a conservative estimate from the leaf's geometry where furniture
beside the doorway leaves no way through even wide open.
"""

from __future__ import annotations

import numpy as np
import pytest

from himos_skills.sim.world import World
from himos_skills.skills.traversability import (
    BEYOND_THE_LEAF,
    PASSABLE_MARGIN,
    PAST_THE_WALL,
    TraversabilityCache,
    doorway_ends,
    doorway_passable,
    leaf_clear_angle,
    passable_angle,
)


@pytest.fixture(params=["tiago", "tiago_pro"])
def world(request, two_rooms):
    with World(two_rooms, robot=request.param) as w:
        yield w


def test_the_planner_passes_the_doorway_at_the_passable_angle_and_not_short_of_it(world) -> None:
    cache = TraversabilityCache(world)
    door = world.doors[0]
    angle = passable_angle(cache, door)
    assert door.joint_position == 0.0  # put back
    assert door.open_threshold < angle < door.magic_open_position
    for position, passes in ((angle, True), (door.magic_open_position, True), (angle - PASSABLE_MARGIN - 0.03, False), (0.0, False)):
        door.set_joint_position(position)
        assert doorway_passable(cache, door) is passes, position
    assert angle <= leaf_clear_angle(door.spec, cache.inflation) + 0.02  # the estimate is conservative


def test_the_passage_ends_lie_beyond_the_leaf_on_its_side_and_past_the_wall_on_the_other(world) -> None:
    cache = TraversabilityCache(world)
    door = world.doors[0]
    ends = doorway_ends(cache, door)
    assert ends is not None
    door.set_joint_position(door.magic_open_position)
    traversable, grid = cache.get()
    centre, normal = np.array(door.spec.center), np.array(door.spec.normal)
    swing, other = (np.array(grid.cell_to_world(*cell)) for cell in ends)
    assert (swing - centre) @ normal > 0 and np.linalg.norm(swing - centre) >= door.spec.width + BEYOND_THE_LEAF
    assert (other - centre) @ normal <= -PAST_THE_WALL
    assert traversable[ends[0]] and traversable[ends[1]]  # free with the door wide open


def test_a_doorway_with_no_way_through_even_wide_open_has_no_ends(world) -> None:
    cache = TraversabilityCache(world)
    door = world.doors[0]
    cache.get()
    blocked = TraversabilityCache(world, inflation=door.spec.width)  # a robot wider than the doorway
    assert doorway_ends(blocked, door) is None and doorway_passable(blocked, door) is None
    assert passable_angle(blocked, door) == leaf_clear_angle(door.spec, door.spec.width)


def test_a_wider_robot_or_a_narrower_door_needs_the_door_further_open(two_rooms) -> None:
    door = two_rooms.doors[0]
    narrow = door.model_copy(update={"width": 0.8})
    assert leaf_clear_angle(door, 0.35) > leaf_clear_angle(door, 0.30)
    assert leaf_clear_angle(narrow, 0.30) > leaf_clear_angle(door, 0.30)
    assert leaf_clear_angle(narrow, 0.9) == pytest.approx(np.pi)  # far narrower than the disk: no angle lets it through
