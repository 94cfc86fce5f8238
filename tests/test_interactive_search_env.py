"""himos/InteractiveSearch-v0: passes gymnasium's checker, seeded, several per process."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import himos_skills.envs  # noqa: F401  (registers the ids)
from himos_skills.envs.interactive_search import InteractiveSearchEnv


@pytest.fixture()
def env(two_rooms_path):
    e = InteractiveSearchEnv(scenes=str(two_rooms_path))
    yield e
    e.close()


def test_passes_gymnasium_env_checker(env) -> None:
    check_env(env, skip_render_check=True)


def test_registered_under_the_himos_namespace(two_rooms_path) -> None:
    e = gym.make("himos/InteractiveSearch-v0", scenes=str(two_rooms_path))
    obs, _ = e.reset(seed=0)
    assert set(obs) == {"rgb", "depth", "semantic", "robot_state", "pose", "goal"}
    e.close()


def test_reset_with_a_seed_is_deterministic(env) -> None:
    a, info_a = env.reset(seed=11)
    steps_a = [env.step(np.array([0.8, 0.2]))[0] for _ in range(5)]
    b, info_b = env.reset(seed=11)
    steps_b = [env.step(np.array([0.8, 0.2]))[0] for _ in range(5)]
    assert info_a == info_b
    for x, y in zip([a, *steps_a], [b, *steps_b]):
        for key in x:
            np.testing.assert_array_equal(x[key], y[key])


def test_two_envs_in_one_process_do_not_share_state(two_rooms_path) -> None:
    a = InteractiveSearchEnv(scenes=str(two_rooms_path))
    b = InteractiveSearchEnv(scenes=str(two_rooms_path))
    try:
        a.reset(seed=1)
        b.reset(seed=1)
        for _ in range(10):
            a.step(np.array([1.0, 0.0]))
        assert b.world.robot.pose == b.world.robot.pose.__class__(*b.layout.start)
        assert a.world.client._client != b.world.client._client
    finally:
        a.close()
        b.close()


def test_collisions_are_penalised_and_counted(env) -> None:
    env.reset(seed=2)
    env.world.robot.set_pose(env.world.robot.pose.__class__(0.5, 2.0, np.pi))
    rewards = [env.step(np.array([1.0, 0.0]))[1] for _ in range(15)]
    obs, *_ = env.step(np.array([1.0, 0.0]))
    assert min(rewards) == pytest.approx(-0.1)
    assert obs["robot_state"][-1] == 1.0 and obs["robot_state"][-2] > 0


def test_evaluation_mode_draws_exactly_k_and_ends_at_1000_steps(two_rooms_path) -> None:
    e = InteractiveSearchEnv(scenes=str(two_rooms_path), mode="eval", num_objects=2)
    _, info = e.reset(seed=3)
    assert info["targets"] == 2
    assert e.task.max_steps == 1000
    e.close()
