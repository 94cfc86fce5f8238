"""Train the HIMOS selector: AdaptiveMaskablePPO on ``himos/HighLevel-v0``, checkpointed and resumable.

The run's files and its resume rules are :mod:`~himos_skills.learning.training_run`'s.
"""

from __future__ import annotations

from stable_baselines3.common.vec_env import VecEnv

from himos_skills.learning import training_run
from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
from himos_skills.learning.config import TrainConfig
from himos_skills.learning.encoders import SelectorExtractor
from himos_skills.learning.training_run import CARD, LATEST, Recipe, TrainResult, latest_checkpoint

CHECKPOINT_PREFIX = "selector_"

__all__ = ["CARD", "LATEST", "TrainResult", "checkpoint_name", "latest_checkpoint", "make_env", "train_selector"]


def checkpoint_name(timesteps: int) -> str:
    return training_run.checkpoint_name(CHECKPOINT_PREFIX, timesteps)


def make_env(config: TrainConfig, seed: int) -> VecEnv:
    """``n_envs`` HighLevelEnvs with Monitor (worker processes unless n_envs is 1).

    No ActionMasker is needed: MaskablePPO asks the VecEnv for ``env_method("action_masks")``,
    which reaches ``HighLevelEnv.action_masks`` through the Monitor wrapper in each worker.
    """
    from himos_skills.envs.high_level import HighLevelEnv

    return training_run.vectorised(HighLevelEnv, config.n_envs, seed, config.env_kwargs())


def _new_model(config: TrainConfig, env: VecEnv) -> AdaptiveMaskablePPO:
    return AdaptiveMaskablePPO(
        "MultiInputPolicy",
        env,
        discount_n=config.discount_n,
        **training_run.ppo_arguments(config.ppo, config.batch_size),
        policy_kwargs={
            "features_extractor_class": SelectorExtractor,
            "features_extractor_kwargs": {"encoder": config.policy.encoder, "features_dim": config.policy.features_dim},
            "net_arch": {"pi": list(config.policy.net_arch), "vf": list(config.policy.net_arch)},
        },
        seed=config.seed,
        device=config.device,
        verbose=0,
    )


SELECTOR = Recipe("himos selector (AdaptiveMaskablePPO)", CHECKPOINT_PREFIX, AdaptiveMaskablePPO, make_env, _new_model)


def train_selector(config: TrainConfig, resume: bool = False, progress: bool = True) -> TrainResult:
    """Train (or, with ``resume``, continue training) the selector until ``config.total_timesteps``.

    A fresh run refuses an ``out`` that already holds checkpoints (pass ``resume``); a resumed
    run refuses a config that differs from the card's in anything but the stopping point and
    checkpoint interval, naming the key.
    """
    return training_run.run_training(config, SELECTOR, resume=resume, progress=progress)
