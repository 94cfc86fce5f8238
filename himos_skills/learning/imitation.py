"""Warm-starting the local explorer by imitation, before PPO (ours, for a 2-core CPU budget).

PPO from random weights on pixels needs millions of steps to learn to drive through an
apartment; on this machine a run affords about 10^5, and a run of 29k steps from scratch
learned nothing measurable (docs/local_exploration.md). So a fresh run may first collect
demonstrations from a teacher policy (the rule-based ``ReactiveExplorer`` by default) on
the same task, and fit the Gaussian actor to them by maximum likelihood together with the
direction head's cross-entropy (its labels come free with the demonstrations); PPO then
fine-tunes from there on the task's own reward. The critic is left to PPO.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch as th
from stable_baselines3.common.vec_env import VecEnv

from himos_skills.envs.local_search import DIRECTION_KEY
from himos_skills.learning.local_policy import DirectionAwarePolicy, DirectionAwarePPO, actor_parameters
from himos_skills.skills.builtin.local_exploration import load_object


@dataclass(frozen=True)
class ImitationResult:
    """What the warm start did: demonstrations, epochs, and the losses before and after."""

    steps: int
    epochs: int
    nll_first: float
    nll_last: float
    direction_accuracy_last: float

    def as_dict(self) -> dict[str, float | int]:
        return {"steps": self.steps, "epochs": self.epochs, "nll_first": self.nll_first, "nll_last": self.nll_last, "direction_accuracy_last": self.direction_accuracy_last}


def collect_demonstrations(env: VecEnv, teacher_path: str, steps: int) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Drive ``env`` (all its sub-envs) with the teacher for ``steps`` transitions in total."""
    teachers = [load_object(teacher_path) for _ in range(env.num_envs)]
    for teacher in teachers:
        reset = getattr(teacher, "reset", None)
        if callable(reset):
            reset()
    observations: dict[str, list[np.ndarray]] = {}
    actions: list[np.ndarray] = []
    obs = env.reset()
    assert isinstance(obs, dict)
    while len(actions) < steps:
        batch = []
        for i, teacher in enumerate(teachers):
            shown = {k: v[i] for k, v in obs.items() if k != DIRECTION_KEY}
            action = teacher.predict(shown)
            batch.append(np.asarray(action[0] if isinstance(action, tuple) else action, dtype=np.float32))
        for i in range(env.num_envs):
            for key, value in obs.items():
                observations.setdefault(key, []).append(value[i])
            actions.append(batch[i])
        obs, _, dones, _ = env.step(np.stack(batch))
        for i, done in enumerate(dones):
            reset = getattr(teachers[i], "reset", None)
            if done and callable(reset):
                reset()
    return {k: np.stack(v[:steps]) for k, v in observations.items()}, np.stack(actions[:steps])


def imitate(model: DirectionAwarePPO, observations: dict[str, np.ndarray], actions: np.ndarray, epochs: int, batch_size: int = 64, learning_rate: float = 3e-4) -> ImitationResult:
    """Fit the actor (mean and std) and the direction head to the demonstrations."""
    policy = model.policy
    assert isinstance(policy, DirectionAwarePolicy)
    parameters = actor_parameters(policy)
    optimiser = th.optim.Adam(parameters, lr=learning_rate)
    generator = np.random.default_rng(model.seed or 0)
    n = len(actions)
    policy.set_training_mode(True)
    history: list[tuple[float, float]] = []
    for _ in range(epochs):
        order = generator.permutation(n)
        losses: list[float] = []
        for start in range(0, n, batch_size):
            index = order[start : start + batch_size]
            batch = {k: v[index] for k, v in observations.items()}
            obs_tensor, _ = policy.obs_to_tensor(batch)
            target = th.as_tensor(np.clip(actions[index], -1.0, 1.0), device=policy.device)
            distribution = policy.get_distribution(obs_tensor)
            nll = -distribution.log_prob(target).mean()
            direction = policy.direction_loss(obs_tensor)  # the same forward pass's head logits
            loss = nll + policy.aux_weight * direction
            optimiser.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(parameters, model.max_grad_norm)
            optimiser.step()
            losses.append(float(nll.detach()))
        accuracies = policy.aux_accuracies[-len(losses) :]
        history.append((float(np.mean(losses)), float(np.mean(accuracies)) if accuracies else 0.0))
    policy.aux_accuracies.clear()
    policy.set_training_mode(False)
    return ImitationResult(steps=n, epochs=epochs, nll_first=history[0][0], nll_last=history[-1][0], direction_accuracy_last=history[-1][1])
