"""Train the HIMOS selector: AdaptiveMaskablePPO on ``himos/HighLevel-v0``, checkpointed and resumable.

The run's files and its resume rules are :mod:`~himos_skills.learning.training_run`'s; a
fresh run may first warm-start from a rule-based selector
(:mod:`~himos_skills.learning.selector_imitation`).
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

from stable_baselines3.common.vec_env import VecEnv

from himos_skills.learning import training_run
from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
from himos_skills.learning.config import TrainConfig
from himos_skills.learning.encoders import SelectorExtractor
from himos_skills.learning.training_run import CARD, IMITATION_FILE, LATEST, Recipe, TrainResult, _atomic_write, latest_checkpoint

CHECKPOINT_PREFIX = "selector_"
WARM_START_FILE = "warm_start.zip"  # the model right after the warm start, before any PPO update
log = logging.getLogger(__name__)

__all__ = ["CARD", "IMITATION_FILE", "LATEST", "TrainResult", "WARM_START_FILE", "checkpoint_name", "latest_checkpoint", "make_env", "train_selector"]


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
    """A fresh model, warm-started from a rule-based selector when ``config.imitation.decisions`` > 0."""
    model = _fresh_model(config, env)
    if config.imitation.decisions > 0:
        _warm_start(config, model)
    return model


def _warm_start(config: TrainConfig, model: AdaptiveMaskablePPO) -> None:
    from himos_skills.learning.selector_imitation import DEMONSTRATIONS, collect_selector_demonstrations, imitate_selector, load_demonstrations, save_demonstrations

    options = config.imitation
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    meta = {
        "env": config.env_kwargs(),
        "teacher": options.teacher,
        "teacher_config": options.teacher_config,
        "decisions": options.decisions,
        "seed": config.seed,
        "workers": config.n_envs,
        "teacher_mask": options.teacher_mask,
    }
    data = load_demonstrations(out / DEMONSTRATIONS, meta)
    if data is None:
        log.info("collecting %d decisions of %s", options.decisions, options.teacher)
        data = collect_selector_demonstrations(
            config.env_kwargs(), options.teacher, options.teacher_config, options.decisions, config.n_envs, config.seed, teacher_mask=options.teacher_mask
        )
        save_demonstrations(out / DEMONSTRATIONS, data, meta)
    collected = time.perf_counter() - started
    result = imitate_selector(
        model, data, options.epochs, config.batch_size, options.learning_rate, config.ppo.gamma, config.discount_n, value_bias_from_returns=options.value_bias_from_returns
    )
    record = {**result.as_dict(), "teacher": options.teacher, "teacher_config": options.teacher_config, "collect_seconds": round(collected, 1), "seconds": round(time.perf_counter() - started, 1)}
    log.info("imitation: %s", record)
    _atomic_write(out / WARM_START_FILE, lambda handle: model.save(handle))  # type: ignore[arg-type]  # to evaluate the warm start alone
    training_run.write_imitation_record(out, record)


def _fresh_model(config: TrainConfig, env: VecEnv) -> AdaptiveMaskablePPO:
    return AdaptiveMaskablePPO(
        "MultiInputPolicy",
        env,
        discount_n=config.discount_n,
        **training_run.ppo_arguments(config.ppo, config.batch_size),
        policy_kwargs={
            "features_extractor_class": SelectorExtractor,
            "features_extractor_kwargs": {"encoder": config.policy.encoder, "features_dim": config.policy.features_dim},
            "net_arch": {"pi": list(config.policy.net_arch), "vf": list(config.policy.net_arch)},
            "share_features_extractor": config.policy.share_features_extractor,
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
