"""Gymnasium environments under the ``himos/`` namespace.

Importing this package registers them::

    import gymnasium as gym
    import himos_skills.envs  # noqa: F401
    env = gym.make("himos/InteractiveSearch-v0", split="seen")
"""

from gymnasium.envs.registration import register, registry

ENV_IDS = {
    "himos/InteractiveSearch-v0": "himos_skills.envs.interactive_search:InteractiveSearchEnv",
    "himos/HighLevel-v0": "himos_skills.envs.high_level:HighLevelEnv",
    "himos/LocalSearch-v0": "himos_skills.envs.local_search:LocalSearchEnv",
}

for env_id, entry_point in ENV_IDS.items():
    if env_id not in registry:
        register(id=env_id, entry_point=entry_point)
