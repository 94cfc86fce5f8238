"""The selectors' shared memory of objects without a path: kept until a door opens or closes."""

from __future__ import annotations

from conftest import make_context

from himos_skills.selectors.no_path_memory import NoPathMemory, OpenDoorWatch


def test_objects_without_a_path_are_remembered_until_a_door_opens(two_rooms_world) -> None:
    ctx = make_context(two_rooms_world)
    door = two_rooms_world.doors[0]
    assert not door.is_open
    memory, watch = NoPathMemory(ctx), OpenDoorWatch(ctx)
    memory.remember(7)
    assert 7 in memory and 8 not in memory and memory
    assert not memory.refresh(ctx) and 7 in memory  # nothing changed: still no path
    assert not watch.changed(ctx)
    two_rooms_world.set_open(door, door.magic_open_position)
    assert memory.refresh(ctx) and 7 not in memory and not memory  # a new way: try again
    assert watch.changed(ctx) and not watch.changed(ctx)  # said once per change
    memory.remember(7)
    two_rooms_world.set_open(door, 0.0)
    assert memory.refresh(ctx) and 7 not in memory  # closed again: the ways changed too
