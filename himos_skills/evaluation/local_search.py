"""How well a local exploration policy searches on its own (its pretraining task, any split).

The paper reports the local explorer only inside HIMOS; to choose between a trained policy
and the rule-based stand-in, and to put numbers on a policy's card, this runs it alone on
``himos/LocalSearch-v0`` (open doors, no containers) for a fixed set of seeded episodes and
counts what matters to the selector that will call it: the share of targets found, the
episodes completed, collisions and the area mapped per 100 steps.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from himos_skills.envs.local_search import DIRECTION_KEY, LocalSearchEnv
from himos_skills.evaluation.summary import mean_and_standard_error
from himos_skills.skills.builtin.local_exploration import load_object


@dataclass(frozen=True)
class LocalSearchScore:
    """Averages over the episodes of one policy."""

    policy: str
    split: str
    episodes: int
    steps_per_episode: int
    targets_found: float  # share of all targets
    success: float  # share of episodes with every target found
    collisions_per_100_steps: float
    mapped_m2_per_100_steps: float
    per_episode: list[dict[str, Any]] = field(default_factory=list)  # found, targets, steps, collisions, mapped_m2

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class PairedDifference:
    """``policy`` minus ``baseline`` over the same episodes: mean and standard error."""

    policy: str
    baseline: str
    episodes: int
    found_per_episode: tuple[float, float]
    collisions_per_100_steps: tuple[float, float]
    mapped_m2_per_100_steps: tuple[float, float]


def _mean_and_error(values: list[float]) -> tuple[float, float]:
    """:func:`mean_and_standard_error` with NaN where it is undefined (one episode)."""
    mean, error = mean_and_standard_error(values)
    return (math.nan if mean is None else mean), (math.nan if error is None else error)


def paired_difference(policy: LocalSearchScore, baseline: LocalSearchScore) -> PairedDifference:
    """Per-episode differences of two scores of the same seeded episodes (:func:`score_local_policy`)."""
    if len(policy.per_episode) != len(baseline.per_episode) or policy.split != baseline.split:
        raise ValueError("a paired difference needs the same episodes for both policies")

    def per_100(record: dict[str, Any], key: str) -> float:
        return 100.0 * record[key] / max(1, record["steps"])

    pairs = list(zip(policy.per_episode, baseline.per_episode))
    return PairedDifference(
        policy.policy,
        baseline.policy,
        len(pairs),
        _mean_and_error([a["found"] - b["found"] for a, b in pairs]),
        _mean_and_error([per_100(a, "collisions") - per_100(b, "collisions") for a, b in pairs]),
        _mean_and_error([per_100(a, "mapped_m2") - per_100(b, "mapped_m2") for a, b in pairs]),
    )


def score_local_policy(policy: str, split: str = "unseen", episodes: int = 14, max_steps: int = 300, seed: int = 0, scenes: list[str] | None = None) -> LocalSearchScore:
    """Run ``policy`` (``module:Name`` or a checkpoint .zip) on ``episodes`` seeded episodes, cycling through the split's apartments.

    A policy with ``action(ctx)`` instead of ``predict(observation)`` is privileged (it reads
    the episode itself: :class:`~himos_skills.learning.privileged_expert.PrivilegedExpert`,
    the DAgger teacher); it is scored the same way, which puts the teacher's own numbers
    beside the policies that learn from it.
    """
    env = LocalSearchEnv(scenes=scenes, split=split, max_steps=max_steps)  # type: ignore[arg-type]
    found = targets = completed = collisions = steps = 0
    mapped = 0.0
    records: list[dict[str, Any]] = []
    try:
        # a checkpoint is read without unpickling (learning/checkpoint.py); a refused one still closes the env
        agent = load_object(policy)
        privileged = callable(getattr(agent, "action", None)) and not callable(getattr(agent, "predict", None))
        for episode in range(episodes):
            scene = env.scenes[episode % len(env.scenes)]
            obs, _ = env.reset(seed=seed + episode, options={"scene": scene, "episode_seed": seed * 100_003 + episode})
            reset = getattr(agent, "reset", None)
            if callable(reset):
                reset()
            episode_mapped = 0.0
            while True:
                if privileged:
                    action = agent.action(env.ctx)
                else:
                    shown = {k: v for k, v in obs.items() if k != DIRECTION_KEY}
                    action = agent.predict(shown)
                if isinstance(action, tuple):
                    action = action[0]
                obs, _, terminated, truncated, info = env.step(np.asarray(action, dtype=np.float32))
                steps += 1
                collisions += int(info["collided"])
                mapped += float(info["explored_m2"])
                episode_mapped += float(info["explored_m2"])
                if terminated or truncated:
                    records.append({"scene": scene, "found": int(info["found"]), "targets": int(info["targets"]), "steps": int(info["steps"]), "collisions": int(info["collisions"]), "mapped_m2": round(episode_mapped, 3)})
                    found += int(info["found"])  # the task summary: targets found in the episode
                    targets += int(info["targets"])
                    completed += int(terminated)
                    break
    finally:
        env.close()
    return LocalSearchScore(
        policy=policy,
        split=split,
        episodes=episodes,
        steps_per_episode=max_steps,
        targets_found=found / max(1, targets),
        success=completed / max(1, episodes),
        collisions_per_100_steps=100.0 * collisions / max(1, steps),
        mapped_m2_per_100_steps=100.0 * mapped / max(1, steps),
        per_episode=records,
    )
