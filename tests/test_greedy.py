"""Greedy: the objects it still means to visit are the ones a learner imitating it is shown."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from conftest import one_mapped_door
from himos_skills.envs.high_level import default_actions
from himos_skills.selectors.actions import FRONTIER_EXPLORATION, LOCAL_EXPLORATION
from himos_skills.selectors.greedy import Greedy
from himos_skills.sim.world import World
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.outcome import FailureReason, SkillOutcome, Status


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    worlds = WorldCache()
    yield worlds.get("seen_01", "tiago")
    worlds.close()


def test_considered_leaves_out_an_object_waiting_for_a_door_or_given_up(world: World) -> None:
    ctx, _, action, mask = one_mapped_door(world)
    greedy = Greedy(retries=0)
    actions = default_actions("train")
    greedy.reset(ctx, actions, np.random.default_rng(0))
    assert greedy.select(ctx, actions, mask) == action
    assert np.array_equal(greedy.considered(ctx, mask), mask)
    greedy.observe(action, SkillOutcome("open_instance", {}, Status.FAILURE, FailureReason.PLANNING, "no path"))
    assert greedy.select(ctx, actions, mask) in (LOCAL_EXPLORATION, FRONTIER_EXPLORATION)
    shown = greedy.considered(ctx, mask)
    assert not shown[action] and shown[LOCAL_EXPLORATION] and shown[FRONTIER_EXPLORATION]


@pytest.mark.parametrize("reason", [FailureReason.EXECUTION, FailureReason.TIMEOUT])
def test_an_object_whose_try_failed_or_ran_out_of_time_is_tried_again_up_to_retries_times(world: World, reason: FailureReason) -> None:
    """A failed opening, or an approach that did not arrive in its tick budget, keeps the object
    first for ``retries`` more tries; after that it is given up and Greedy explores."""
    ctx, _, action, mask = one_mapped_door(world)
    greedy = Greedy(retries=2)
    actions = default_actions("train")
    greedy.reset(ctx, actions, np.random.default_rng(0))
    for _ in range(3):
        assert greedy.select(ctx, actions, mask) == action
        greedy.observe(action, SkillOutcome("open_instance", {}, Status.FAILURE, reason, "failed"))
    assert greedy.select(ctx, actions, mask) in (LOCAL_EXPLORATION, FRONTIER_EXPLORATION)
