"""Warm-starting the HIMOS selector from a rule-based selector, before PPO (ours, for a CPU budget).

The paper trains the selector with PPO from random weights for millions of decisions on
GPUs; this 2-core machine affords a few ten thousand in the 3 hours the issue allows, and a
run of 22k decisions from scratch stayed at the return of its random start
(docs/learning.md). So a fresh run may first watch a rule-based selector (Greedy by default,
any registered backend or ``module:Class``) decide on the same ``himos/HighLevel-v0``
episodes, fit the masked actor to its choices by cross-entropy and the critic to the
adaptively discounted returns that followed, and only then start PPO, which fine-tunes on
the task's reward. A warm start is where the policy begins, not what it ends as: PPO's
updates may move it anywhere the reward leads.

Demonstrations are collected in worker processes (one per env, as training uses them) and
saved in the run folder (``demonstrations.npz``), so a run killed during the fit starts the
fit again without collecting anew.
"""

from __future__ import annotations

import json
import multiprocessing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from himos_skills.envs.high_level_observation import OBSERVATION_SHAPES
from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO, step_discounts

DEMONSTRATIONS = "demonstrations.npz"
DAGGER_DEMONSTRATIONS = "dagger_{round}.npz"  # a DAgger round's labelled decisions on the learner's episodes
OBSERVATION_KEYS = ("coarse_map", *OBSERVATION_SHAPES)  # the paper's entries; "instances" too where the env has them


@dataclass(frozen=True)
class SelectorImitationResult:
    """What the warm start did: decisions, episodes, epochs, and the fit before and after."""

    decisions: int
    episodes: int
    epochs: int
    cross_entropy_first: float
    cross_entropy_last: float
    agreement_last: float  # share of the teacher's choices the policy's argmax repeats
    value_loss_last: float
    teacher_return: float  # mean undiscounted episode return of the teacher

    def as_dict(self) -> dict[str, float | int]:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


def _collect_worker(
    env_kwargs: dict[str, Any],
    teacher: str,
    teacher_config: dict[str, Any],
    decisions: int,
    seed: int,
    teacher_mask: bool = False,
    learner: str | None = None,
) -> dict[str, np.ndarray]:
    """One process: run fresh episodes until ``decisions`` are recorded and the episode in
    progress has ended (so every decision's return is complete), the teacher labelling each.

    Without ``learner`` the teacher's choice is also what runs. With ``learner`` (a checkpoint
    file, DAgger) that policy's argmax runs instead, as the learned backend would choose, and
    the teacher, which observes every outcome, labels the states the learner reaches: the
    ones an imitator's own mistakes lead to, which the teacher's episodes never show. With
    ``teacher_mask`` the recorded valid vector and mask are those the teacher chose among
    (:meth:`~himos_skills.selectors.backend.SelectorBackend.considered`); the learner is given
    the same. ``driven`` records what ran."""
    from himos_skills.envs.high_level import HighLevelEnv
    from himos_skills.selectors.learned import load_selector_policy
    from himos_skills.tree.registry import selector_class

    env = HighLevelEnv(**env_kwargs)
    backend = selector_class(teacher)(**teacher_config)
    policy = None if learner is None else load_selector_policy(Path(learner))  # checked as the learned backend checks it
    observation_keys = tuple(env.observation_space.spaces)
    records: dict[str, list[Any]] = {key: [] for key in (*observation_keys, "mask", "action", "driven", "reward", "duration", "end")}
    obs, _ = env.reset(seed=seed)
    episode = 0
    try:
        while True:
            ctx = env.ctx
            assert ctx is not None
            if not records["end"] or records["end"][-1]:
                backend.reset(ctx, env.actions, np.random.default_rng([seed, episode]))
            mask = env.action_masks()
            valid = env.valid_actions()  # what is valid, even without masking
            action = int(backend.select(ctx, env.actions, valid))
            if teacher_mask:
                shown = backend.considered(ctx, valid)
                shown[action] = True  # what it chose it considered
                obs = {**obs, "valid": shown.astype(np.float32)}
                mask = shown if env.masking else mask
            for key in observation_keys:
                records[key].append(obs[key])
            records["mask"].append(mask)
            records["action"].append(action)
            driven = action if policy is None else int(policy.predict(obs, action_masks=mask, deterministic=True)[0])
            records["driven"].append(driven)
            obs, reward, terminated, truncated, info = env.step(driven)
            if env.last_outcome is not None:
                backend.observe(driven, env.last_outcome)
            records["reward"].append(reward)
            records["duration"].append(info["duration"])
            records["end"].append(terminated or truncated)
            if terminated or truncated:
                episode += 1
                if len(records["action"]) >= decisions:
                    break
                obs, _ = env.reset()
    finally:
        env.close()
    return {key: np.asarray(values) for key, values in records.items()}


def collect_selector_demonstrations(
    env_kwargs: dict[str, Any],
    teacher: str,
    teacher_config: dict[str, Any],
    decisions: int,
    workers: int,
    seed: int,
    teacher_mask: bool = False,
    learner: str | None = None,
) -> dict[str, np.ndarray]:
    """About ``decisions`` labelled decisions over ``workers`` processes, whole episodes only;
    the teacher drives, or ``learner`` (a checkpoint file) does and the teacher labels."""
    per_worker = -(-decisions // workers)
    arguments = [(env_kwargs, teacher, teacher_config, per_worker, seed + 1000 * i, teacher_mask, learner) for i in range(workers)]
    if workers == 1:
        parts = [_collect_worker(*arguments[0])]
    else:
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            parts = pool.starmap(_collect_worker, arguments)
    return concatenate_demonstrations(parts)


def concatenate_demonstrations(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Several collections as one (DAgger's aggregate); episodes stay whole, as each part's are.

    A part collected before ``driven`` was recorded was driven by its teacher."""
    filled = [{**part, "driven": part.get("driven", part["action"])} for part in parts]
    return {key: np.concatenate([part[key] for part in filled]) for key in filled[0]}


def discounted_returns(rewards: np.ndarray, durations: np.ndarray, ends: np.ndarray, gamma: float, n: float) -> np.ndarray:
    """Each decision's return with the adaptive discount ``gamma ** (d / n)`` (paper Sec. IV-C),
    episodes separated by ``ends`` (the value after an episode's last decision counts 0)."""
    discounts = step_discounts(durations, gamma, n)
    returns = np.zeros(len(rewards), dtype=np.float32)
    following = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        if ends[t]:
            following = 0.0
        following = float(rewards[t]) + float(discounts[t]) * following
        returns[t] = following
    return returns


def dagger_file(out: Path, round_: int) -> Path:
    return out / DAGGER_DEMONSTRATIONS.format(round=round_)


def save_demonstrations(path: Path, data: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
    tmp = path.with_name(f".{path.name}.tmp.npz")
    np.savez_compressed(tmp, meta=np.array(json.dumps(meta, sort_keys=True)), **data)
    tmp.replace(path)


def load_demonstrations(path: Path, meta: dict[str, Any]) -> dict[str, np.ndarray] | None:
    """The saved demonstrations if they were collected with the same ``meta``, else None."""
    if not path.is_file():
        return None
    with np.load(path) as stored:
        if json.loads(str(stored["meta"])) != json.loads(json.dumps(meta, sort_keys=True)):
            return None
        return {key: stored[key] for key in stored.files if key != "meta"}


def _channel_first(model: AdaptiveMaskablePPO, coarse: np.ndarray) -> np.ndarray:
    """The maps as the model's (possibly transposed, VecTransposeImage) observation space holds them."""
    shape = model.observation_space["coarse_map"].shape  # type: ignore[index]
    return coarse if coarse.shape[1:] == shape else coarse.transpose(0, 3, 1, 2)


def imitate_selector(
    model: AdaptiveMaskablePPO,
    data: dict[str, np.ndarray],
    epochs: int,
    batch_size: int,
    learning_rate: float,
    gamma: float,
    discount_n: float,
    value_bias_from_returns: bool = False,
) -> SelectorImitationResult:
    """Fit the masked actor to the teacher's choices and the critic to the returns that followed.

    ``value_bias_from_returns`` starts the critic's output bias at the returns' mean. The
    returns average about 20 and the critic's last layer moves by about the learning rate a
    step, so from 0 its fastest way up is to drive its tanh layers into saturation, where its
    output no longer depends on the input and stays there (seen: a fit whose critic output
    had a spread of 0 within 100 steps, value error stuck at the returns' variance).
    """
    policy = model.policy
    returns = discounted_returns(data["reward"], data["duration"], data["end"], gamma, discount_n)
    observations = {key: data[key] for key in model.observation_space.spaces}  # type: ignore[attr-defined]
    observations["coarse_map"] = _channel_first(model, observations["coarse_map"])
    masks, actions = data["mask"].astype(bool), data["action"].astype(np.int64)
    if value_bias_from_returns:
        with th.no_grad():
            policy.value_net.bias.fill_(float(returns.mean()))
    optimiser = th.optim.Adam(policy.parameters(), lr=learning_rate)
    generator = np.random.default_rng(model.seed or 0)
    n = len(actions)
    policy.set_training_mode(True)
    history: list[tuple[float, float, float]] = []
    for _ in range(epochs):
        order = generator.permutation(n)
        ce_sum = agree_sum = value_sum = 0.0
        for start in range(0, n, batch_size):
            index = order[start : start + batch_size]
            obs_tensor, _ = policy.obs_to_tensor({k: v[index] for k, v in observations.items()})
            action_tensor = th.as_tensor(actions[index], device=policy.device)
            values, log_prob, _ = policy.evaluate_actions(obs_tensor, action_tensor, action_masks=th.as_tensor(masks[index], device=policy.device))
            cross_entropy = -log_prob.mean()
            value_loss = th.nn.functional.mse_loss(values.flatten(), th.as_tensor(returns[index], device=policy.device))
            loss = cross_entropy + model.vf_coef * value_loss
            optimiser.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(policy.parameters(), model.max_grad_norm)
            optimiser.step()
            with th.no_grad():
                chosen = policy.get_distribution(obs_tensor, action_masks=masks[index]).get_actions(deterministic=True)
            ce_sum += float(cross_entropy.detach()) * len(index)
            value_sum += float(value_loss.detach()) * len(index)
            agree_sum += float((chosen == action_tensor).float().sum())
        history.append((ce_sum / n, agree_sum / n, value_sum / n))
    policy.set_training_mode(False)
    episode_returns = _episode_returns(data["reward"], data["end"])
    return SelectorImitationResult(
        decisions=n,
        episodes=len(episode_returns),
        epochs=epochs,
        cross_entropy_first=history[0][0],
        cross_entropy_last=history[-1][0],
        agreement_last=history[-1][1],
        value_loss_last=history[-1][2],
        teacher_return=float(np.mean(episode_returns)) if episode_returns else 0.0,
    )


def _episode_returns(rewards: np.ndarray, ends: np.ndarray) -> list[float]:
    totals, running = [], 0.0
    for reward, end in zip(rewards, ends):
        running += float(reward)
        if end:
            totals.append(running)
            running = 0.0
    return totals

