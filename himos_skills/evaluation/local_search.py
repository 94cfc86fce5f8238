"""How well a local exploration policy searches on its own (its pretraining task, any split).

The paper reports the local explorer only inside HIMOS; to choose between a trained policy
and the rule-based stand-in, and to put numbers on a policy's card, this runs it alone on
``himos/LocalSearch-v0`` (open doors, no containers) for a fixed set of seeded episodes and
counts what matters to the selector that will call it: the share of targets found, the
episodes completed, collisions and the area mapped per 100 steps.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from himos_skills.envs.local_search import DIRECTION_KEY, LocalSearchEnv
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

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def score_local_policy(policy: str, split: str = "unseen", episodes: int = 14, max_steps: int = 300, seed: int = 0, scenes: list[str] | None = None) -> LocalSearchScore:
    """Run ``policy`` (``module:Name`` or a checkpoint .zip) on ``episodes`` seeded episodes, cycling through the split's apartments."""
    env = LocalSearchEnv(scenes=scenes, split=split, max_steps=max_steps)  # type: ignore[arg-type]
    found = targets = completed = collisions = steps = 0
    mapped = 0.0
    try:
        # a checkpoint is read without unpickling (learning/checkpoint.py); a refused one still closes the env
        agent = load_object(policy)
        for episode in range(episodes):
            scene = env.scenes[episode % len(env.scenes)]
            obs, _ = env.reset(seed=seed + episode, options={"scene": scene, "episode_seed": seed * 100_003 + episode})
            reset = getattr(agent, "reset", None)
            if callable(reset):
                reset()
            while True:
                shown = {k: v for k, v in obs.items() if k != DIRECTION_KEY}
                action = agent.predict(shown)
                if isinstance(action, tuple):
                    action = action[0]
                obs, _, terminated, truncated, info = env.step(np.asarray(action, dtype=np.float32))
                steps += 1
                collisions += int(info["collided"])
                mapped += float(info["explored_m2"])
                if terminated or truncated:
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
    )
