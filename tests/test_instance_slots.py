"""Instance slots: what the selector's ten instance actions point at, and when they change.

The paper addresses at most ten instances through fixed slot colours. Apartments here often
have more doors, containers and targets than that, so a slot is given back once its instance
is done; a user relies on (1) a waiting instance getting a slot at the next decision, (2)
slots never changing while a skill runs, and (3) the baselines following instances, not slot
numbers, across a reuse.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from conftest import make_context

from himos_skills.envs.high_level import default_actions
from himos_skills.mapping import palette
from himos_skills.mapping.config import MapConfig
from himos_skills.mapping.instances import InstanceRegistry
from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, NUM_ACTIONS
from himos_skills.selectors.greedy import Greedy
from himos_skills.sim.apartment import Apartment
from himos_skills.sim.episode import sample_episode
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World
from himos_skills.skills.context import SkillContext


@pytest.fixture(scope="module")
def world(two_rooms: Apartment) -> Iterator[World]:
    w = World(two_rooms, robot="tiago")
    yield w
    w.close()


def start(world: World, seed: int = 1) -> SkillContext:
    layout = sample_episode(world.apartment, world.catalog, 3, world.robot.spec.base_radius)
    return SkillContext.start(world, layout, "train", seed)


def labels_of(world: World, kind: SemanticClass) -> list[int]:
    return [i.label for i in world.semantics.instances_of(kind)]


def counts_for(labels: list[int]) -> np.ndarray:
    counts = np.zeros(256, dtype=np.int64)
    counts[labels] = 100
    return counts


def test_more_instances_than_slots_wait_and_take_freed_slots_at_the_next_decision(world: World) -> None:
    ctx = start(world)
    targets = labels_of(world, SemanticClass.TARGET)
    containers = labels_of(world, SemanticClass.CONTAINER)
    assert len(targets) >= 2 and containers
    registry = InstanceRegistry(world, np.random.default_rng(0), MapConfig(max_instances=2))
    registry.update(ctx.semantic_map, step=5, counts=counts_for(targets[:2]))
    registry.update(ctx.semantic_map, step=7, counts=counts_for(targets[:2] + containers[:1]))
    assert sorted(m.label for m in registry.mapped()) == sorted(targets[:2])
    assert registry.waiting == [(containers[0], 7)]  # no slot free: it waits
    # the first target is found; nothing changes until the decision...
    freed = registry.by_label[targets[0]].slot
    registry.update(ctx.semantic_map, step=8, counts=counts_for(targets[:2] + containers[:1]))
    assert registry.in_slot(freed).label == targets[0]
    # ...where its slot goes to the instance that waited, mapped at the step it was first seen
    given = registry.recycle(found={targets[0]})
    assert [m.label for m in given] == [containers[0]] and registry.waiting == []
    newcomer = given[0]
    assert newcomer.slot == freed and newcomer.first_mapped_step == 7
    assert newcomer.colour == palette.SLOT_COLOURS[freed]
    assert registry.by_label[targets[0]].released


def test_opened_door_gives_its_slot_back_and_is_drawn_opened(world: World) -> None:
    ctx = start(world)
    door_label = labels_of(world, SemanticClass.DOOR)[0]
    ctx.registry.update(ctx.semantic_map, ctx.steps, counts_for([door_label]))
    mapped = ctx.registry.by_label[door_label]
    slot = mapped.slot
    r, c = ctx.semantic_map.world_to_cell(1.0, 1.0)
    ctx.semantic_map.label[int(r) - 2 : int(r) + 3, int(c) - 2 : int(c) + 3] = door_label
    door = world.doors[mapped.index]
    door.set_joint_position(door.magic_open_position)
    try:
        assert ctx.instance(slot) is mapped  # open, but slots change only between decisions
        ctx.prepare_decision()
        assert ctx.instance(slot) is None and mapped.released
        assert tuple(ctx.map_rgb()[int(r), int(c)]) == palette.OPENED
    finally:
        door.set_joint_position(0.0)


def test_greedy_follows_an_instance_not_its_slot_number(world: World) -> None:
    ctx = start(world)
    ctx.registry = InstanceRegistry(world, np.random.default_rng(0), MapConfig(max_instances=1))  # one slot: reuse is certain
    targets = labels_of(world, SemanticClass.TARGET)
    greedy = Greedy()
    actions = default_actions("train")
    greedy.reset(ctx, actions, np.random.default_rng(0))
    ctx.registry.update(ctx.semantic_map, ctx.steps, counts_for(targets[:1]))
    first = ctx.registry.by_label[targets[0]]
    mask = np.zeros(NUM_ACTIONS, dtype=bool)
    mask[[0, 1, FIRST_INSTANCE_ACTION + first.slot]] = True
    assert greedy.select(ctx, actions, mask) == FIRST_INSTANCE_ACTION + first.slot
    # the target is found and its slot reused by another instance: Greedy queues the newcomer
    ctx.task.targets[[t.label for t in ctx.task.targets].index(targets[0])].found = True
    ctx.registry.recycle(ctx.found_labels())
    other = labels_of(world, SemanticClass.CONTAINER)[0]
    ctx.registry.update(ctx.semantic_map, ctx.steps, counts_for([other]))
    newcomer = ctx.registry.by_label[other]
    assert newcomer.slot == first.slot
    mask[:] = False
    mask[[0, 1, FIRST_INSTANCE_ACTION + newcomer.slot]] = True
    assert greedy.select(ctx, actions, mask) == FIRST_INSTANCE_ACTION + newcomer.slot


@pytest.mark.parametrize("offered", [True, False])
def test_a_locked_door_is_offered_unless_the_map_says_as_the_authors(two_rooms: Apartment, offered: bool) -> None:
    data = two_rooms.model_dump()
    data["doors"][0]["locked"] = True
    with World(type(two_rooms).model_validate(data), robot="tiago") as world:
        ctx = make_context(world, start=(1.5, 2.0, 0.0))  # no layout can be sampled: the locked door shuts one room off
        ctx.registry = InstanceRegistry(world, np.random.default_rng(0), MapConfig(offer_locked_doors=offered))
        door_label = labels_of(world, SemanticClass.DOOR)[0]
        ctx.registry.update(ctx.semantic_map, ctx.steps, counts_for([door_label]))
        mapped = ctx.registry.by_label[door_label]
        assert (mapped.slot >= 0) == offered and mapped.given_up != offered
        if not offered:  # never a slot, drawn as a wall would be: an obstacle to the policy
            r, c = ctx.semantic_map.world_to_cell(1.0, 1.0)
            ctx.semantic_map.label[int(r) - 2 : int(r) + 3, int(c) - 2 : int(c) + 3] = door_label
            assert tuple(ctx.map_rgb()[int(r), int(c)]) == palette.OBSTACLE
            ctx.prepare_decision()
            assert all(m is None or m.label != door_label for m in ctx.registry.slots)
