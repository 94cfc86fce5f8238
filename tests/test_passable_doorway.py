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

from himos_skills.planning.grid_planner import CostField
from himos_skills.sim.world import World
from himos_skills.skills.traversability import PASSABLE_MARGIN, TraversabilityCache, leaf_clear_angle, passable_angle


@pytest.fixture(params=["tiago", "tiago_pro"])
def world(request, two_rooms):
    with World(two_rooms, robot=request.param) as w:
        yield w


def _through(world: World, cache: TraversabilityCache, angle: float) -> bool:
    """Whether the planner finds a way from 0.7 m before the doorway to 0.7 m behind it with the leaf at ``angle``."""
    door = world.doors[0]
    door.set_joint_position(angle)
    traversable, grid = cache.get()
    centre, normal = np.array(door.spec.center), np.array(door.spec.normal)
    return bool(np.isfinite(CostField(traversable, grid, centre + 0.7 * normal).distance_to(centre - 0.7 * normal)))


def test_the_planner_passes_the_doorway_at_the_passable_angle_and_not_short_of_it(world) -> None:
    cache = TraversabilityCache(world)
    door = world.doors[0]
    angle = passable_angle(cache, door)
    assert door.joint_position == 0.0  # put back
    assert door.open_threshold < angle < door.magic_open_position
    assert _through(world, cache, angle)
    assert not _through(world, cache, angle - PASSABLE_MARGIN - 0.03)  # the bisection's answer is tight
    assert angle <= leaf_clear_angle(door.spec, cache.inflation) + 0.02  # the estimate is conservative


def test_a_wider_robot_or_a_narrower_door_needs_the_door_further_open(two_rooms) -> None:
    door = two_rooms.doors[0]
    narrow = door.model_copy(update={"width": 0.8})
    assert leaf_clear_angle(door, 0.35) > leaf_clear_angle(door, 0.30)
    assert leaf_clear_angle(narrow, 0.30) > leaf_clear_angle(door, 0.30)
    assert leaf_clear_angle(narrow, 0.9) == pytest.approx(np.pi)  # far narrower than the disk: no angle lets it through
