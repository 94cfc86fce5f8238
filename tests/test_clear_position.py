"""A moving part's clear position: opened that far, it cuts no way the navigation planner has with it wide open.

A physically opened door or cabinet stops where the arm stops. Left at the usual aim (the open
threshold plus 0.25 rad), room doors kept 5 of the 21 unseen doorways shut to TIAGo's planner
and a cabinet door at 1.24 rad closed a corridor in unseen_04; Greedy lost its k = 2 episodes
behind them. The physical opening therefore aims for :func:`clear_position` where the arm can
follow (tests/test_physical_opening.py checks an opening ends there).
"""

from __future__ import annotations

import pytest

from himos_skills.evaluation.episode import EpisodeSpec, start_episode
from himos_skills.paths import TREES_DIR
from himos_skills.sim.world import World
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.traversability import CLEAR_MARGIN, TraversabilityCache, clear_position, keeps_connections


@pytest.fixture(params=["tiago", "tiago_pro"])
def world(request, two_rooms):
    with World(two_rooms, robot=request.param) as w:
        yield w


def test_a_door_at_its_clear_position_keeps_the_doorway_open_and_short_of_it_not(world) -> None:
    cache = TraversabilityCache(world)
    door = world.doors[0]
    position = clear_position(cache, door)
    assert door.joint_position == 0.0  # put back
    assert door.open_threshold < position < door.magic_open_position
    for at, keeps in ((position, True), (door.magic_open_position, True), (position - CLEAR_MARGIN - 0.03, False), (0.0, False)):
        door.set_joint_position(at)
        assert keeps_connections(cache, door) is keeps, at
        assert door.joint_position == pytest.approx(at)  # put back


def test_a_cabinet_door_half_open_in_a_corridor_cuts_it_and_its_clear_position_does_not() -> None:
    """The case of unseen_04 (k = 2, seed 0): cabinet_1 pulled to 1.24 rad closed the way to the
    other two containers; at its magic 1.57 rad it did not."""
    spec = EpisodeSpec(tree=str(TREES_DIR / "greedy_physical.yaml"), split="unseen", scene="unseen_04", num_objects=2, episode=0, seed=0)
    worlds = WorldCache()
    try:
        ctx = start_episode(spec, worlds, mode="eval")
        cabinet = next(c for c in ctx.world.containers if ctx.world.body_name(c.body).endswith("cabinet_1"))
        cabinet.set_joint_position(1.24)
        assert not keeps_connections(ctx.traversability, cabinet)
        position = clear_position(ctx.traversability, cabinet)
        assert 1.24 < position < cabinet.magic_open_position and cabinet.joint_position == pytest.approx(1.24)
        cabinet.set_joint_position(position)
        assert keeps_connections(ctx.traversability, cabinet)
    finally:
        worlds.close()
