"""Train the HIMOS selector: AdaptiveMaskablePPO on ``himos/HighLevel-v0``, checkpointed and resumable.

The run's files and its resume rules are :mod:`~himos_skills.learning.training_run`'s; a
fresh run may first warm-start from a rule-based selector
(:mod:`~himos_skills.learning.selector_imitation`).
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from stable_baselines3.common.vec_env import VecEnv

from himos_skills.learning import training_run
from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
from himos_skills.learning.config import TrainConfig
from himos_skills.learning.encoders import SelectorExtractor
from himos_skills.learning.training_run import CARD, IMITATION_FILE, LATEST, Recipe, TrainResult, _atomic_write, latest_checkpoint

if TYPE_CHECKING:
    from himos_skills.learning.selector_imitation import SelectorImitationResult

CHECKPOINT_PREFIX = "selector_"
WARM_START_FILE = "warm_start.zip"  # the model right after the warm start, before any PPO update
DAGGER_SEED_STRIDE = 7919  # a DAgger round's episodes: seeds apart from the first collection's (seed + 1000 per worker)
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
    """Fit the fresh model to the teacher's decisions, then run ``imitation.dagger_rounds``
    DAgger rounds: the fitted policy drives, the teacher labels, the fit goes on over all.

    Every collection is saved in the run folder with what made it, so a run killed during the
    warm start collects nothing twice (the fits are deterministic on the same data)."""
    from himos_skills.learning.selector_imitation import (
        DEMONSTRATIONS,
        collect_selector_demonstrations,
        concatenate_demonstrations,
        dagger_file,
        imitate_selector,
        load_demonstrations,
        save_demonstrations,
    )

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

    def collected(path: Path, what: dict[str, Any], learner: str | None, seed: int) -> dict[str, np.ndarray]:
        data = load_demonstrations(path, what)
        if data is None:
            log.info("collecting %d decisions of %s%s", options.decisions, options.teacher, f" on {learner}'s states" if learner else "")
            data = collect_selector_demonstrations(
                config.env_kwargs(), options.teacher, options.teacher_config, options.decisions, config.n_envs, seed, teacher_mask=options.teacher_mask, learner=learner
            )
            save_demonstrations(path, data, what)
        return data

    def fit(data: dict[str, np.ndarray], first: bool) -> SelectorImitationResult:
        return imitate_selector(
            model, data, options.epochs, config.batch_size, options.learning_rate, config.ppo.gamma, config.discount_n,
            value_bias_from_returns=options.value_bias_from_returns and first,
        )

    parts = [collected(out / DEMONSTRATIONS, meta, None, config.seed)]
    collect_seconds = time.perf_counter() - started
    result = fit(parts[0], first=True)
    teacher_return = result.teacher_return  # of the teacher's own episodes; later parts are the learner's
    rounds = []
    for round_ in range(1, options.dagger_rounds + 1):
        learner = out / f".dagger_learner_{round_}.zip"
        _atomic_write(learner, lambda handle: model.save(handle))  # type: ignore[arg-type]
        began = time.perf_counter()
        # what the learner of this round is follows from the fits' options and the network
        what = {**meta, "dagger_round": round_, "imitation": options.model_dump(mode="json", exclude={"dagger_rounds"}), "policy": config.policy.model_dump(mode="json")}
        part = collected(dagger_file(out, round_), what, str(learner), config.seed + DAGGER_SEED_STRIDE * round_)
        collect_seconds += time.perf_counter() - began
        learner.unlink(missing_ok=True)
        parts.append(part)
        result = fit(concatenate_demonstrations(parts), first=False)
        rounds.append(_dagger_round_record(round_, part, result))
    record = {**result.as_dict(), "teacher_return": round(teacher_return, 4), "teacher": options.teacher, "teacher_config": options.teacher_config, "collect_seconds": round(collect_seconds, 1), "seconds": round(time.perf_counter() - started, 1)}
    if rounds:
        record["dagger"] = rounds
    log.info("imitation: %s", record)
    _atomic_write(out / WARM_START_FILE, lambda handle: model.save(handle))  # type: ignore[arg-type]  # to evaluate the warm start alone
    training_run.write_imitation_record(out, record)


def _dagger_round_record(round_: int, part: dict[str, np.ndarray], result: SelectorImitationResult) -> dict[str, float | int]:
    """How the learner did on its own episodes (its agreement with the teacher's labels, its
    return) and how the fit on the aggregate ended."""
    ends = part["end"].astype(bool)
    return {
        "round": round_,
        "decisions": int(len(part["action"])),
        "episodes": int(ends.sum()),
        "learner_agreement": round(float((part["driven"] == part["action"]).mean()), 4),
        "learner_return": round(float(part["reward"].sum() / max(1, ends.sum())), 4),
        "agreement_after_fit": round(result.agreement_last, 4),
    }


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


SELECTOR = Recipe("himos selector (AdaptiveMaskablePPO)", CHECKPOINT_PREFIX, AdaptiveMaskablePPO, make_env, _new_model, _fresh_model)


def train_selector(config: TrainConfig, resume: bool = False, progress: bool = True) -> TrainResult:
    """Train (or, with ``resume``, continue training) the selector until ``config.total_timesteps``.

    A fresh run refuses an ``out`` that already holds checkpoints (pass ``resume``); a resumed
    run refuses a config that differs from the card's in anything but the stopping point and
    checkpoint interval, naming the key.
    """
    return training_run.run_training(config, SELECTOR, resume=resume, progress=progress)
