"""Adaptive discounting: gamma_t = gamma ** (duration / n) in GAE and in the truncation bootstrap."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from sb3_contrib import MaskablePPO
from sb3_contrib.common.maskable.buffers import MaskableDictRolloutBuffer
from stable_baselines3.common.vec_env import DummyVecEnv

from himos_skills.learning.adaptive_discount import (
    DISCOUNT_N,
    AdaptiveMaskableDictRolloutBuffer,
    AdaptiveMaskablePPO,
    AdaptiveMaskableRolloutBuffer,
    adaptive_gae,
    default_discount_n,
    step_discounts,
)

GAMMA, LAM, N = 0.99, 0.9, 7
OBS_SPACE = spaces.Dict({"x": spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)})
ACTION_SPACE = spaces.Discrete(3)


def test_step_discounts_follow_the_paper() -> None:
    g = step_discounts([1, 7, 14, 0], GAMMA, N)
    assert g == pytest.approx([0.99 ** (1 / 7), 0.99, 0.99**2, 1.0], rel=1e-6)
    assert default_discount_n(no_local=False) == 7 and default_discount_n(no_local=True) == 10
    with pytest.raises(ValueError):
        step_discounts([-1], GAMMA, N)


def _hand_example() -> tuple[np.ndarray, ...]:
    """3 decisions of 1, 7 and 14 low-level steps; the episode goes on after the last."""
    rewards = np.array([[1.0], [0.0], [10.0]], dtype=np.float32)
    values = np.array([[0.5], [1.0], [2.0]], dtype=np.float32)
    starts = np.array([[1.0], [0.0], [0.0]], dtype=np.float32)
    durations = np.array([[1], [7], [14]])
    return rewards, values, starts, durations


# Worked by hand (gamma 0.99, n 7, lambda 0.9): g0 = 0.99^(1/7) = 0.9985653, g1 = 0.99,
# g2 = 0.99^2 = 0.9801, V(s3) = 3
#   A2 = 10 + 0.9801 * 3 - 2                                   = 10.9403
#   A1 = (0 + 0.99 * 2 - 1)   + 0.99 * 0.9 * A2 = 0.98 + 9.7478073      = 10.7278073
#   A0 = (1 + g0 * 1 - 0.5)   + g0 * 0.9 * A1   = 1.4985653 + 9.6411742 = 11.1397395
# returns = advantages + values
HAND_ADVANTAGES = [11.1397395, 10.7278073, 10.9403]
HAND_RETURNS = [11.6397395, 11.7278073, 12.9403]


def test_gae_matches_the_hand_computed_example() -> None:
    rewards, values, starts, durations = _hand_example()
    gammas = step_discounts(durations, GAMMA, N)
    adv, ret = adaptive_gae(rewards, values, starts, gammas, np.array([3.0], dtype=np.float32), np.array([False]), LAM)
    assert adv[:, 0] == pytest.approx(HAND_ADVANTAGES, abs=5e-6)
    assert ret[:, 0] == pytest.approx(HAND_RETURNS, abs=5e-6)


def test_an_episode_end_cuts_the_recursion() -> None:
    rewards, values, starts, durations = _hand_example()
    starts[2] = 1.0  # a new episode begins at step 2: no bootstrap from it into step 1
    gammas = step_discounts(durations, GAMMA, N)
    adv, _ = adaptive_gae(rewards, values, starts, gammas, np.array([3.0], dtype=np.float32), np.array([True]), LAM)
    assert adv[2, 0] == pytest.approx(10.0 - 2.0)  # done after the last step: no V(s3)
    assert adv[1, 0] == pytest.approx(0.0 - 1.0)
    assert adv[0, 0] == pytest.approx(1.0 + 0.99 ** (1 / 7) * 1.0 - 0.5 + 0.99 ** (1 / 7) * LAM * -1.0, abs=1e-6)


def _fill(buffer: Any, rewards: np.ndarray, values: np.ndarray, starts: np.ndarray, gammas: np.ndarray | None) -> None:
    for t in range(rewards.shape[0]):
        kwargs = {} if gammas is None else {"gammas": gammas[t]}
        obs = {"x": np.zeros((buffer.n_envs, 3), dtype=np.float32)} if isinstance(buffer, MaskableDictRolloutBuffer) else np.zeros((buffer.n_envs, 3), dtype=np.float32)
        buffer.add(obs, np.zeros((buffer.n_envs, 1)), rewards[t], starts[t], th.tensor(values[t]), th.zeros(buffer.n_envs), action_masks=np.ones((buffer.n_envs, 3)), **kwargs)


def test_the_dict_buffer_stores_gammas_and_computes_the_hand_example() -> None:
    rewards, values, starts, durations = _hand_example()
    buffer = AdaptiveMaskableDictRolloutBuffer(3, OBS_SPACE, ACTION_SPACE, "cpu", gae_lambda=LAM, gamma=GAMMA, n_envs=1)
    gammas = step_discounts(durations, GAMMA, N)
    _fill(buffer, rewards, values, starts, gammas)
    assert buffer.gammas[:, 0] == pytest.approx(gammas[:, 0])
    buffer.compute_returns_and_advantage(th.tensor([[3.0]]), np.array([False]))
    assert buffer.advantages[:, 0] == pytest.approx(HAND_ADVANTAGES, abs=5e-6)
    assert buffer.returns[:, 0] == pytest.approx(HAND_RETURNS, abs=5e-6)
    batch = next(buffer.get(3))  # the samples PPO trains on carry these advantages
    assert sorted(batch.advantages.tolist()) == pytest.approx(sorted(HAND_ADVANTAGES), abs=5e-6)


@pytest.mark.parametrize("dict_obs", [True, False])
def test_durations_equal_to_n_reduce_to_the_standard_computation(dict_obs: bool) -> None:
    rng = np.random.default_rng(0)
    steps, envs = 9, 2
    rewards = rng.normal(size=(steps, envs)).astype(np.float32)
    values = rng.normal(size=(steps, envs)).astype(np.float32)
    starts = (rng.random((steps, envs)) < 0.3).astype(np.float32)
    last, dones = th.tensor(rng.normal(size=(envs, 1)), dtype=th.float32), np.array([True, False])
    space = OBS_SPACE if dict_obs else OBS_SPACE["x"]
    ours_cls = AdaptiveMaskableDictRolloutBuffer if dict_obs else AdaptiveMaskableRolloutBuffer
    upstream_cls = MaskableDictRolloutBuffer if dict_obs else ours_cls.__mro__[2]  # MaskableRolloutBuffer
    ours = ours_cls(steps, space, ACTION_SPACE, "cpu", gae_lambda=0.95, gamma=GAMMA, n_envs=envs)
    upstream = upstream_cls(steps, space, ACTION_SPACE, "cpu", gae_lambda=0.95, gamma=GAMMA, n_envs=envs)
    _fill(ours, rewards, values, starts, step_discounts(np.full((steps, envs), N), GAMMA, N))
    _fill(upstream, rewards, values, starts, None)
    ours.compute_returns_and_advantage(last, dones)
    upstream.compute_returns_and_advantage(last, dones)
    np.testing.assert_allclose(ours.advantages, upstream.advantages, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(ours.returns, upstream.returns, rtol=1e-5, atol=1e-5)


class _SkillEnv(gym.Env):
    """A stand-in for HighLevel-v0: Dict obs, action masks, ``info["duration"]``, truncation after 5."""

    observation_space = OBS_SPACE
    action_space = ACTION_SPACE

    def __init__(self, durations: tuple[int, ...] = (N,), with_duration: bool = True) -> None:
        self.durations, self.with_duration = durations, with_duration
        self.t = 0
        self.log: list[tuple[float, bool, np.ndarray]] = []  # reward, truncated, next observation

    def _obs(self) -> dict[str, np.ndarray]:
        return {"x": self.np_random.uniform(-1, 1, size=3).astype(np.float32)}

    def action_masks(self) -> np.ndarray:
        return np.array([True, True, self.t % 2 == 0])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {}

    def step(self, action: int) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        self.t += 1
        reward = float(action) - 0.5
        obs = self._obs()
        truncated = self.t == 5
        info = {"duration": self.durations[self.t % len(self.durations)]} if self.with_duration else {}
        self.log.append((reward, truncated, obs))
        return obs, reward, False, truncated, info


def _rollout(cls: type[MaskablePPO], env: _SkillEnv, n_steps: int = 12, **kwargs: Any) -> MaskablePPO:
    vec = DummyVecEnv([lambda: env])
    vec.seed(3)
    model = cls("MultiInputPolicy", vec, n_steps=n_steps, batch_size=4, gamma=GAMMA, gae_lambda=0.95, seed=0, device="cpu", policy_kwargs={"net_arch": [8]}, **kwargs)
    _, callback = model._setup_learn(n_steps, callback=None)
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, n_steps)
    return model


def test_collect_rollouts_with_durations_n_fills_the_buffer_as_upstream_does() -> None:
    """Guards the copied loop: upstream MaskablePPO and ours agree when every duration is n."""
    ours = _rollout(AdaptiveMaskablePPO, _SkillEnv((N,)), discount_n=N)
    upstream = _rollout(MaskablePPO, _SkillEnv((N,)))
    for name in ("actions", "rewards", "values", "log_probs", "action_masks", "advantages", "returns"):
        np.testing.assert_allclose(getattr(ours.rollout_buffer, name), getattr(upstream.rollout_buffer, name), rtol=1e-5, atol=1e-6, err_msg=name)
    assert ours.rollout_buffer.gammas == pytest.approx(GAMMA)


def test_collect_rollouts_discounts_by_duration_and_bootstraps_truncation_with_gamma_t() -> None:
    durations = (14, 1, 7, 3)  # the truncating 5th step of each episode lasts 1 step
    env = _SkillEnv(durations)
    model = _rollout(AdaptiveMaskablePPO, env, discount_n=N)
    buffer = model.rollout_buffer
    expected = step_discounts([durations[t % len(durations)] for t in range(1, 6)] * 3, GAMMA, N)[:12]
    assert buffer.gammas[:, 0] == pytest.approx(expected)
    truncations = [i for i, (_, truncated, _) in enumerate(env.log) if truncated]
    assert truncations == [4, 9]
    for i in truncations:
        reward, _, terminal = env.log[i]
        with th.no_grad():
            v = model.policy.predict_values(model.policy.obs_to_tensor(terminal)[0]).item()
        assert buffer.rewards[i, 0] == pytest.approx(reward + expected[i] * v, abs=1e-5)
    assert expected[4] != pytest.approx(GAMMA)  # the bootstrap really used gamma_t, not gamma


def test_missing_duration_is_an_error_not_a_silent_fallback() -> None:
    with pytest.raises(KeyError, match="duration"):
        _rollout(AdaptiveMaskablePPO, _SkillEnv(with_duration=False), discount_n=N)
