"""himos/HighLevel-v0: 12 actions, masks from preconditions, durations, check_env."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import himos_skills.envs  # noqa: F401
from himos_skills.envs.high_level import INVALID_ACTION_PENALTY, HighLevelEnv
from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, FRONTIER_EXPLORATION, LOCAL_EXPLORATION


@pytest.fixture()
def env():
    e = HighLevelEnv(scenes="seen_01", map_size=64)
    yield e
    e.close()


def test_passes_gymnasium_env_checker(env) -> None:
    check_env(env, skip_render_check=True)


def test_spaces_match_the_paper() -> None:
    e = gym.make("himos/HighLevel-v0", scenes="seen_01")
    assert e.action_space.n == 12
    obs, _ = e.reset(seed=0)
    assert obs["coarse_map"].shape == (224, 224, 3) and obs["robot_state"].shape == (22,)
    assert obs["goal"].shape == (6,) and obs["valid"].shape == (12,)
    e.close()


def test_mask_reflects_preconditions_and_steps_report_duration(env) -> None:
    obs, _ = env.reset(seed=3)
    mask = env.action_masks()
    assert mask[LOCAL_EXPLORATION]  # always possible
    assert np.array_equal(obs["valid"].astype(bool), mask)
    for slot in range(10):  # only mapped instances are valid
        assert mask[FIRST_INSTANCE_ACTION + slot] == (env.ctx.instance(slot) is not None and mask[FIRST_INSTANCE_ACTION + slot])
    _, reward, _, _, info = env.step(LOCAL_EXPLORATION)
    assert info["duration"] == 4  # training mode: four local steps
    assert reward == pytest.approx(sum(info["rewards"].values()))
    if env.action_masks()[FRONTIER_EXPLORATION]:
        _, _, _, _, info = env.step(FRONTIER_EXPLORATION)
        assert info["duration"] >= 1 and info["skill"] == "frontier_exploration()"


def test_local_steps_sets_the_length_of_a_local_exploration_in_training() -> None:
    """env.local_steps: train with local exploration at its evaluation length (20) instead of 4."""
    e = HighLevelEnv(scenes="seen_01", map_size=64, local_steps=20)
    e.reset(seed=3)
    _, _, _, _, info = e.step(LOCAL_EXPLORATION)
    assert info["duration"] == 20
    e.close()


def test_without_masking_an_invalid_choice_costs_two_and_a_half(env) -> None:
    e = HighLevelEnv(scenes="seen_01", map_size=64, masking=False)
    e.reset(seed=1)
    empty = next(a for a in range(FIRST_INSTANCE_ACTION, 12) if e.ctx.instance(a - FIRST_INSTANCE_ACTION) is None)
    assert e.action_masks().all()
    _, reward, _, _, info = e.step(empty)
    assert reward == INVALID_ACTION_PENALTY and info["status"] == "invalid" and info["duration"] == 1
    e.close()


def test_ablations_remove_actions() -> None:
    e = HighLevelEnv(scenes="seen_01", map_size=64, no_frontier=True, no_local=True)
    e.reset(seed=0)
    mask = e.action_masks()
    assert not mask[LOCAL_EXPLORATION] and not mask[FRONTIER_EXPLORATION]
    e.close()


def test_an_episode_ends(env) -> None:
    env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(400):
        action = int(rng.choice(np.flatnonzero(env.action_masks())))
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            assert "spl" in info
            return
    pytest.fail("no end within 400 decisions")


def test_instance_features_give_each_slots_kind_and_distance() -> None:
    """env.instance_features (ours): per slot a kind one-hot (target, container, door) and the
    straight-line distance from the robot over 15 m; empty slots are all zero."""
    from himos_skills.envs.high_level_observation import DISTANCE_SCALE, INSTANCE_FEATURES, INSTANCE_KINDS

    e = HighLevelEnv(scenes="seen_01", map_size=64, instance_features=True)
    assert e.observation_space["instances"].shape == (10 * INSTANCE_FEATURES,)
    obs, _ = e.reset(seed=3)
    for _ in range(12):  # explore until instances are mapped
        if any(e.ctx.instance(slot) is not None for slot in range(10)):
            break
        obs, *_ = e.step(FRONTIER_EXPLORATION if e.action_masks()[FRONTIER_EXPLORATION] else LOCAL_EXPLORATION)
    assert e.observation_space.contains(obs)
    features = obs["instances"].reshape(10, INSTANCE_FEATURES)
    ctx = e.ctx
    mapped = 0
    for slot in range(10):
        instance = ctx.instance(slot)
        if instance is None:
            assert not features[slot].any()
            continue
        mapped += 1
        assert features[slot, : len(INSTANCE_KINDS)].tolist() == [float(instance.kind == kind) for kind in INSTANCE_KINDS]
        x, y = ctx.registry.position(instance)[:2]
        expected = min(np.hypot(x - ctx.pose.x, y - ctx.pose.y) / DISTANCE_SCALE, 1.0)
        assert features[slot, -1] == pytest.approx(expected, abs=1e-6)
    assert mapped, "exploring seen_01 maps a door, container or target"
    e.close()
    plain, _ = HighLevelEnv(scenes="seen_01", map_size=64).reset(seed=3)
    assert "instances" not in plain  # the paper's observation by default
