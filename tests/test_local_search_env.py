"""``himos/LocalSearch-v0``: the local explorer's pretraining task (open doors, no containers)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import himos_skills.envs  # noqa: F401  (registers the envs)
from himos_skills.envs.local_search import DIRECTION_BINS, DIRECTION_KEY, LocalSearchEnv, direction_bin
from himos_skills.skills.builtin.local_exploration import local_observation


@pytest.fixture(scope="module")
def env():
    environment = LocalSearchEnv(scenes="seen_01", max_steps=40)
    yield environment
    environment.close()


def test_it_passes_gymnasiums_checker() -> None:
    environment = gym.make("himos/LocalSearch-v0", scenes="seen_01", max_steps=10)
    check_env(environment.unwrapped, skip_render_check=True)
    environment.close()


def test_doors_are_open_no_container_is_placed_and_every_target_stands_in_the_open(env) -> None:
    for seed in range(3):
        env.reset(seed=seed)
        ctx = env.ctx
        assert ctx.layout.containers == [] and ctx.layout.targets
        assert all(t.container is None for t in ctx.layout.targets)
        assert all(door.is_open for door in ctx.world.doors if not door.locked)
        assert all(door.is_open is False for door in ctx.world.doors if door.locked)


def test_the_observation_is_what_the_skill_shows_the_policy_plus_the_label(env) -> None:
    obs, _ = env.reset(seed=4)
    shown = local_observation(env.ctx)
    assert set(obs) == set(shown) | {DIRECTION_KEY}
    for key, value in shown.items():
        np.testing.assert_array_equal(obs[key], value)
    assert 0 <= obs[DIRECTION_KEY][0] < DIRECTION_BINS


@pytest.mark.parametrize(
    "dx,dy,yaw,expected",
    [(1, 0, 0, 0), (0, 1, 0, 3), (-1, 0, 0, 6), (0, -1, 0, 9), (1, 0.2, 0, 0), (1, 0.3, 0, 1), (0, 1, math.pi / 2, 0), (1, 0, math.pi / 2, 9)],
)
def test_direction_bins_are_30_degrees_counter_clockwise_from_straight_ahead(dx: float, dy: float, yaw: float, expected: int) -> None:
    assert direction_bin(dx, dy, yaw) == expected


def test_the_label_points_at_the_nearest_target_not_yet_found(env) -> None:
    env.reset(seed=5)
    ctx = env.ctx
    pose = ctx.pose
    nearest = min(ctx.layout.targets, key=lambda t: math.hypot(t.x - pose.x, t.y - pose.y))
    assert env._nearest_direction() == direction_bin(nearest.x - pose.x, nearest.y - pose.y, pose.yaw)


def test_rewards_collision_penalty_and_newly_mapped_area(env) -> None:
    env.reset(seed=6)
    _, reward, _, _, info = env.step(np.array([0.0, 1.0], dtype=np.float32))  # turning in place reveals floor
    assert not info["collided"] and info["explored_m2"] > 0
    assert reward == pytest.approx(env.explored_reward * info["explored_m2"] + 10.0 * info["newly_found"])
    collisions = []
    for _ in range(40):  # drive straight until a wall stops the robot
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        if info["collided"]:
            collisions.append(reward - env.explored_reward * info["explored_m2"] - 10.0 * info["newly_found"])
        if terminated or truncated:
            break
    if collisions:
        assert collisions[0] == pytest.approx(-0.15)


def test_finding_every_target_ends_the_episode_with_its_summary(env) -> None:
    """The layouts carry no shortest path; a success must still end cleanly (no SPL)."""
    env.reset(seed=7)
    for status in env.ctx.task.targets:
        status.seen = status.found = True
    _, _, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    assert terminated and not truncated
    assert info["success"] and info["found"] == info["targets"] >= 1 and "spl" not in info


def test_the_crops_can_show_the_frontier_the_expert_heads_for() -> None:
    """frontier='nearest' draws the DAgger expert's frontier point, as a tree draws its
    frontier skill's; 'none' (the default) draws none."""
    from himos_skills.learning.privileged_expert import expert_frontier
    from himos_skills.mapping import palette

    def marked(obs: dict) -> bool:
        coarse = obs["coarse_map"].reshape(-1, 3)
        colours = {palette.FRONTIER, palette.FRONTIER_PROJECTED}
        return any(bool(np.all(coarse == np.array(c, dtype=np.uint8), axis=1).any()) for c in colours)

    drawn = LocalSearchEnv(scenes=["seen_01"], max_steps=20, frontier="nearest")
    plain = LocalSearchEnv(scenes=["seen_01"], max_steps=20)
    try:
        obs, _ = drawn.reset(seed=2, options={"episode_seed": 2})
        assert drawn.ctx is not None
        expected = expert_frontier(drawn.ctx)
        assert expected is not None and drawn.ctx.frontier is not None
        assert drawn.ctx.frontier.point == expected.point
        assert marked(obs)
        obs, _ = plain.reset(seed=2, options={"episode_seed": 2})
        assert not marked(obs)
    finally:
        drawn.close()
        plain.close()
    with pytest.raises(ValueError, match="frontier"):
        LocalSearchEnv(frontier="largest")  # type: ignore[arg-type]
