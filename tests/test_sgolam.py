"""SGoLAM+: a door it has no path to yet is skipped until another door opens, never given up.

Found in evaluation (seen_06, k = 2): three 0-step "no path" failures at a door behind another
closed door counted as its three attempts, so SGoLAM+ never opened it once it was reachable.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from conftest import one_mapped_door
from himos_skills.envs.high_level import default_actions
from himos_skills.selectors.actions import FRONTIER_EXPLORATION, LOCAL_EXPLORATION
from himos_skills.selectors.sgolam import SGoLAM
from himos_skills.sim.world import World
from himos_skills.sim.world_cache import WorldCache
from himos_skills.skills.outcome import FailureReason, SkillOutcome, Status


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    worlds = WorldCache()
    yield worlds.get("seen_01", "tiago")  # several doors
    worlds.close()


def failure(reason: FailureReason) -> SkillOutcome:
    return SkillOutcome(skill="open_instance", arguments={}, status=Status.FAILURE, reason=reason)


def test_no_path_skips_a_door_until_another_opens_but_failed_openings_count(world: World) -> None:
    ctx, door, action, mask = one_mapped_door(world)
    sgolam = SGoLAM(door_radius=100.0, retries=1)
    actions = default_actions("train")
    sgolam.reset(ctx, actions, np.random.default_rng(0))
    assert sgolam.select(ctx, actions, mask) == action
    for _ in range(3):  # no path, again and again: skipped, not given up
        sgolam.observe(action, failure(FailureReason.PLANNING))
        assert sgolam.select(ctx, actions, mask) == FRONTIER_EXPLORATION
    other = next(d for i, d in enumerate(world.doors) if i != door.index and not d.locked)
    other.set_joint_position(other.magic_open_position)  # a way opened: try it again
    try:
        assert sgolam.select(ctx, actions, mask) == action
        for _ in range(2):  # openings that fail do count: retries = 1 gives up after two
            sgolam.observe(action, failure(FailureReason.EXECUTION))
        assert sgolam.select(ctx, actions, mask) == FRONTIER_EXPLORATION
    finally:
        other.set_joint_position(0.0)


def test_the_mask_it_considers_leaves_out_what_its_memory_rules_out(world: World) -> None:
    """considered(): what a learner imitating SGoLAM+ is shown (imitation.teacher_mask): the
    valid actions less a door with no path (until another opens) and a door given up."""
    ctx, door, action, mask = one_mapped_door(world)
    sgolam = SGoLAM(door_radius=100.0, retries=0)
    actions = default_actions("train")
    sgolam.reset(ctx, actions, np.random.default_rng(0))
    sgolam.select(ctx, actions, mask)
    assert np.array_equal(sgolam.considered(ctx, mask), mask)  # nothing known against it yet
    sgolam.observe(action, failure(FailureReason.PLANNING))
    sgolam.select(ctx, actions, mask)
    shown = sgolam.considered(ctx, mask)
    assert not shown[action] and shown[LOCAL_EXPLORATION] and shown[FRONTIER_EXPLORATION]
    other = next(d for i, d in enumerate(world.doors) if i != door.index and not d.locked)
    other.set_joint_position(other.magic_open_position)
    try:
        sgolam.select(ctx, actions, mask)
        assert sgolam.considered(ctx, mask)[action]  # a way opened: considered again
        sgolam.observe(action, failure(FailureReason.EXECUTION))  # retries = 0: given up
        sgolam.select(ctx, actions, mask)
        assert not sgolam.considered(ctx, mask)[action]
    finally:
        other.set_joint_position(0.0)
