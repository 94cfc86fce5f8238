"""Adaptive discounting for the selector's SMDP (paper Sec. IV-C and supplementary "Training Details").

The high-level policy decides at irregular intervals: a frontier exploration can run for one
low-level step or for fifty. A fixed per-decision discount would make a long skill as cheap
in time as a short one, so HIMOS discounts each decision by the time it took::

    gamma_t = gamma ** (d_t / n)

with ``d_t`` the chosen skill's duration in low-level steps (``info["duration"]`` of
``himos/HighLevel-v0``) and ``n`` the average skill duration, calibrated so that an average
decision is discounted by ``gamma`` = 0.99 (n = 7 for HIMOS and "w/o frontier", 10 for
"w/o expl"). With every ``d_t == n`` everything here reduces to sb3-contrib's MaskablePPO.

Two pieces:

* :class:`AdaptiveMaskableRolloutBuffer` / :class:`AdaptiveMaskableDictRolloutBuffer` store one
  discount per step and environment (``gammas``) and compute GAE with it:
  ``delta_t = r_t + gamma_t V(s_{t+1}) (1 - done) - V(s_t)`` and
  ``A_t = delta_t + gamma_t lambda (1 - done) A_{t+1}``.
* :class:`AdaptiveMaskablePPO` fills ``gammas`` from the step infos while it collects rollouts,
  and bootstraps truncated episodes with ``gamma_t V(s_terminal)`` instead of ``gamma V``.

Why an overridden ``collect_rollouts`` and not a callback: a callback's ``on_step`` runs after
``env.step`` but *before* ``rollout_buffer.add``, so it could write ``gammas[buffer.pos]`` only by
relying on that ordering, and it cannot reach the truncation bootstrap at all (sb3-contrib adds
``self.gamma * V(terminal)`` to the reward after the callback has run; a callback would have to
undo it by evaluating the value network a second time). The override is the upstream loop of
sb3-contrib 2.9.2 (pinned in pyproject.toml) with two marked changes, and
``tests/test_adaptive_discount.py`` checks that with every duration equal to ``n`` it fills the
buffer exactly as the upstream ``MaskablePPO`` does, so an upstream change of the loop fails
a test instead of drifting silently.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import MaskablePPO
from sb3_contrib.common.maskable.buffers import MaskableDictRolloutBuffer, MaskableRolloutBuffer
from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

from himos_skills.learning.checkpoint import PlainCheckpoint

GAMMA = 0.99  # Supp. "Training Details": gamma_adaptive^n = 0.99, the mean per-decision discount
DISCOUNT_N = 7  # Supp. "Training Details": mean skill duration, HIMOS and "w/o frontier"
DISCOUNT_N_WITHOUT_LOCAL = 10  # Supp. "Training Details": mean skill duration, "w/o expl"
DURATION_KEY = "duration"  # himos/HighLevel-v0: skill duration in low-level steps


def default_discount_n(no_local: bool) -> int:
    """The paper's ``n``: skills last longer on average without local exploration's 4-step bursts."""
    return DISCOUNT_N_WITHOUT_LOCAL if no_local else DISCOUNT_N


def step_discounts(durations: np.ndarray | list[float], gamma: float = GAMMA, n: float = DISCOUNT_N) -> np.ndarray:
    """``gamma ** (d / n)`` per duration; a decision that took ``n`` low-level steps costs ``gamma``."""
    d = np.asarray(durations, dtype=np.float64)
    if np.any(d < 0):
        raise ValueError(f"skill durations must be >= 0, got {d.tolist()}")
    if n <= 0:
        raise ValueError(f"n (mean skill duration) must be > 0, got {n}")
    return (gamma ** (d / n)).astype(np.float32)


def adaptive_gae(
    rewards: np.ndarray,
    values: np.ndarray,
    episode_starts: np.ndarray,
    gammas: np.ndarray,
    last_values: np.ndarray,
    dones: np.ndarray,
    gae_lambda: float,
) -> tuple[np.ndarray, np.ndarray]:
    """GAE(lambda) with one discount per step: returns ``(advantages, returns)``.

    Arrays are ``(n_steps, n_envs)``; ``gammas[t]`` discounts the transition from step ``t`` to
    step ``t + 1`` (the time the decision at ``t`` took). ``episode_starts[t + 1]`` (or ``dones``
    after the last step) cuts the recursion at episode ends, as in SB3's RolloutBuffer.
    """
    n_steps = rewards.shape[0]
    advantages = np.zeros_like(rewards, dtype=np.float32)
    last_gae_lam = np.zeros(rewards.shape[1:], dtype=np.float32)
    for step in reversed(range(n_steps)):
        if step == n_steps - 1:
            next_non_terminal = 1.0 - dones.astype(np.float32)
            next_values = last_values
        else:
            next_non_terminal = 1.0 - episode_starts[step + 1]
            next_values = values[step + 1]
        gamma_t = gammas[step]
        delta = rewards[step] + gamma_t * next_values * next_non_terminal - values[step]
        last_gae_lam = delta + gamma_t * gae_lambda * next_non_terminal * last_gae_lam
        advantages[step] = last_gae_lam
    return advantages, advantages + values


class _AdaptiveDiscountMixin:
    """Per-step discounts for a MaskableRolloutBuffer: stored by ``add(gammas=...)``, used by GAE.

    ``gammas`` defaults to the buffer's fixed ``gamma`` so a step added without durations is
    discounted exactly as upstream does.
    """

    buffer_size: int
    n_envs: int
    pos: int
    gamma: float
    gae_lambda: float
    rewards: np.ndarray
    values: np.ndarray
    episode_starts: np.ndarray
    advantages: np.ndarray
    returns: np.ndarray
    gammas: np.ndarray

    def reset(self) -> None:
        super().reset()  # type: ignore[misc]
        self.gammas = np.full((self.buffer_size, self.n_envs), self.gamma, dtype=np.float32)

    def add(self, *args: Any, gammas: np.ndarray | None = None, **kwargs: Any) -> None:
        """Like the parent's ``add``; ``gammas`` (one per env) is this step's adaptive discount."""
        if gammas is not None:
            self.gammas[self.pos] = np.asarray(gammas, dtype=np.float32).reshape(self.n_envs)
        super().add(*args, **kwargs)  # type: ignore[misc]

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        """GAE with ``self.gammas`` instead of the scalar ``gamma`` (see :func:`adaptive_gae`)."""
        last = last_values.clone().cpu().numpy().flatten()  # type: ignore[assignment]
        self.advantages, self.returns = adaptive_gae(
            self.rewards, self.values, self.episode_starts, self.gammas, last, np.asarray(dones), self.gae_lambda
        )


class AdaptiveMaskableRolloutBuffer(_AdaptiveDiscountMixin, MaskableRolloutBuffer):
    """MaskableRolloutBuffer (array observations) with per-step adaptive discounts."""


class AdaptiveMaskableDictRolloutBuffer(_AdaptiveDiscountMixin, MaskableDictRolloutBuffer):
    """MaskableDictRolloutBuffer (Dict observations, as himos/HighLevel-v0's) with adaptive discounts."""


class AdaptiveMaskablePPO(PlainCheckpoint, MaskablePPO):
    """MaskablePPO whose discount per decision is ``gamma ** (info["duration"] / discount_n)``.

    ``gamma`` keeps its meaning (the discount of an average-length decision); ``discount_n`` is
    the paper's ``n``. Every step's info must carry ``"duration"``: a missing one is an error,
    because silently falling back to ``gamma`` would train a different objective.
    """

    def __init__(self, policy: Any, env: Any, *, discount_n: float = DISCOUNT_N, **kwargs: Any) -> None:
        if discount_n <= 0:
            raise ValueError(f"discount_n must be > 0, got {discount_n}")
        self.discount_n = float(discount_n)
        super().__init__(policy, env, **kwargs)

    def _setup_model(self) -> None:
        if self.rollout_buffer_class is None:
            dict_obs = isinstance(self.observation_space, spaces.Dict)
            self.rollout_buffer_class = AdaptiveMaskableDictRolloutBuffer if dict_obs else AdaptiveMaskableRolloutBuffer
        if not issubclass(self.rollout_buffer_class, _AdaptiveDiscountMixin):
            raise TypeError(f"{self.rollout_buffer_class.__name__} does not store adaptive discounts")
        super()._setup_model()

    def step_discounts(self, infos: list[dict[str, Any]]) -> np.ndarray:
        """This step's discount per environment, from ``info["duration"]``."""
        try:
            durations = [float(info[DURATION_KEY]) for info in infos]
        except KeyError:
            raise KeyError(f"AdaptiveMaskablePPO needs info['{DURATION_KEY}'] (skill duration in low-level steps) from every step") from None
        return step_discounts(durations, self.gamma, self.discount_n)

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
        use_masking: bool = True,
    ) -> bool:
        """sb3-contrib 2.9.2's loop; changes marked ``adaptive:`` (discounts stored, bootstrap)."""
        assert isinstance(rollout_buffer, _AdaptiveDiscountMixin), "rollout buffer does not store adaptive discounts"
        assert isinstance(rollout_buffer, (MaskableRolloutBuffer, MaskableDictRolloutBuffer)), "RolloutBuffer doesn't support action masking"
        assert self._last_obs is not None, "No previous observation was provided"
        self.policy.set_training_mode(False)
        n_steps = 0
        action_masks = None
        rollout_buffer.reset()

        if use_masking and not is_masking_supported(env):
            raise ValueError("Environment does not support action masking. Consider using ActionMasker wrapper")

        callback.on_rollout_start()
        durations: list[float] = []  # adaptive: logged so that n can be recalibrated

        while n_steps < n_rollout_steps:
            with th.no_grad():
                obs_tensor = obs_as_tensor(self._last_obs, self.device)  # type: ignore[arg-type]
                if use_masking:
                    action_masks = get_action_masks(env)
                actions, values, log_probs = self.policy(obs_tensor, action_masks=action_masks)

            actions = actions.cpu().numpy()
            new_obs, rewards, dones, infos = env.step(actions)
            gammas = self.step_discounts(infos)  # adaptive: the time each decision took
            durations.extend(float(info[DURATION_KEY]) for info in infos)

            self.num_timesteps += env.num_envs

            callback.update_locals(locals())
            if not callback.on_step():
                return False

            self._update_info_buffer(infos, dones)
            n_steps += 1

            if isinstance(self.action_space, spaces.Discrete):
                actions = actions.reshape(-1, 1)

            # Truncated episodes bootstrap with the value of the last state (SB3 issue #633),
            # discounted by the time the last decision took.
            for idx, done in enumerate(dones):
                if done and infos[idx].get("terminal_observation") is not None and infos[idx].get("TimeLimit.truncated", False):
                    terminal_obs = self.policy.obs_to_tensor(infos[idx]["terminal_observation"])[0]
                    with th.no_grad():
                        terminal_value = self.policy.predict_values(terminal_obs)[0]
                    rewards[idx] += float(gammas[idx]) * terminal_value  # adaptive: gamma_t, not gamma

            rollout_buffer.add(
                self._last_obs,  # type: ignore[arg-type]
                actions,
                rewards,
                self._last_episode_starts,  # type: ignore[arg-type]
                values,
                log_probs,
                action_masks=action_masks,
                gammas=gammas,  # adaptive: stored for GAE
            )
            self._last_obs = new_obs  # type: ignore[assignment]
            self._last_episode_starts = dones

        with th.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))  # type: ignore[arg-type]

        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        # the paper sets n to the mean skill duration of a training run: this is ours
        self.logger.record("rollout/mean_skill_duration", float(np.mean(durations)))

        callback.on_rollout_end()

        return True
