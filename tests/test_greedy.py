"""Greedy: the objects it still means to visit are the ones a learner imitating it is shown."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from himos_skills.envs.high_level import default_actions
from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, FRONTIER_EXPLORATION, LOCAL_EXPLORATION, NUM_ACTIONS
from himos_skills.selectors.greedy import Greedy
from himos_skills.sim.episode import sample_episode
from himos_skills.sim.semantics import SemanticClass
from himos_skills.sim.world import World
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.context import SkillContext
from himos_skills.skills.outcome import FailureReason, SkillOutcome, Status


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    worlds = WorldCache()
    yield worlds.get("seen_01", "tiago")
    worlds.close()


def test_considered_leaves_out_an_object_waiting_for_a_door_or_given_up(world: World) -> None:
    layout = sample_episode(world.apartment, world.catalog, 3, world.robot.spec.base_radius)
    ctx = SkillContext.start(world, layout, "train", 1)
    door_label = next(i.label for i in world.semantics.instances.values() if i.kind == SemanticClass.DOOR)
    counts = np.zeros(256, dtype=np.int64)
    counts[door_label] = 100
    ctx.registry.update(ctx.semantic_map, ctx.steps, counts)
    door = ctx.registry.by_label[door_label]
    action = FIRST_INSTANCE_ACTION + door.slot
    mask = np.zeros(NUM_ACTIONS, dtype=bool)
    mask[[LOCAL_EXPLORATION, FRONTIER_EXPLORATION, action]] = True
    greedy = Greedy(retries=0)
    actions = default_actions("train")
    greedy.reset(ctx, actions, np.random.default_rng(0))
    assert greedy.select(ctx, actions, mask) == action
    assert np.array_equal(greedy.considered(ctx, mask), mask)
    greedy.observe(action, SkillOutcome("open_instance", {}, Status.FAILURE, FailureReason.PLANNING, "no path"))
    assert greedy.select(ctx, actions, mask) in (LOCAL_EXPLORATION, FRONTIER_EXPLORATION)
    shown = greedy.considered(ctx, mask)
    assert not shown[action] and shown[LOCAL_EXPLORATION] and shown[FRONTIER_EXPLORATION]
