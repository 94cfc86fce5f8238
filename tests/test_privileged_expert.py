"""The local explorer's DAgger teacher: stateless, collision-checked, heading for what it should."""

from __future__ import annotations

import math

import numpy as np
import pytest

from himos_skills.envs.local_search import LocalSearchEnv
from himos_skills.learning.privileged_expert import PrivilegedExpert, recoveries
from himos_skills.skills.builtin.local_exploration import to_base_command


@pytest.fixture(scope="module")
def env() -> LocalSearchEnv:
    environment = LocalSearchEnv(scenes=["seen_01"], max_steps=200)
    yield environment
    environment.close()


def test_recoveries_start_with_the_wanted_command_and_back_away_before_turning_the_other_way() -> None:
    options = recoveries(np.array([0.0, 1.0], dtype=np.float32))
    assert np.allclose(options[0], [0.0, 1.0])
    backing = [i for i, o in enumerate(options) if o[0] < 0]
    reversed_turn = [i for i, o in enumerate(options) if o[1] < 0]
    assert backing and reversed_turn and max(backing) < min(reversed_turn)


def test_the_same_state_gives_the_same_action(env: LocalSearchEnv) -> None:
    """A stateless expert: two experts (or one asked twice) agree, so a state has one label."""
    env.reset(seed=3, options={"scene": "seen_01", "episode_seed": 3})
    assert env.ctx is not None
    first, second = PrivilegedExpert().action(env.ctx), PrivilegedExpert().action(env.ctx)
    assert np.array_equal(first, second)
    assert first.shape == (2,) and np.all(np.abs(first) <= 1.0)


def test_its_commands_do_not_collide_and_it_explores(env: LocalSearchEnv) -> None:
    env.reset(seed=1, options={"scene": "seen_01", "episode_seed": 1})
    ctx = env.ctx
    assert ctx is not None
    expert = PrivilegedExpert()
    start = ctx.pose
    collisions, farthest = 0, 0.0
    for _ in range(80):
        _, _, terminated, truncated, info = env.step(expert.action(ctx))
        collisions += int(info["collided"])
        farthest = max(farthest, math.hypot(ctx.pose.x - start.x, ctx.pose.y - start.y))
        if terminated or truncated:
            break
    assert collisions == 0
    assert farthest > 0.5  # it drives off to frontiers, not only turns on the spot


def test_a_seen_target_is_the_goal_and_its_command_is_taken_when_free(env: LocalSearchEnv) -> None:
    env.reset(seed=5, options={"scene": "seen_01", "episode_seed": 5})
    ctx = env.ctx
    assert ctx is not None
    status = ctx.task.targets[0]
    status.seen, status.found = True, False  # as if the camera had just seen it
    goal = PrivilegedExpert().goal(ctx)
    assert goal is not None and goal[2] == "target"
    target = ctx.layout.targets[0]
    assert goal[0] == pytest.approx((target.x, target.y))
    wanted = PrivilegedExpert().wanted(ctx)
    taken = PrivilegedExpert().action(ctx)
    if not ctx.world.base_move_collides(to_base_command(wanted, ctx.world.robot.spec.action_dim)):
        assert np.array_equal(wanted, taken)
