"""Training the selector for real, tiny: checkpoints, card, resume, config errors, encoders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.errors import HimosError, InputFileError
from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
from himos_skills.learning.checkpoint import load_model
from himos_skills.learning.config import load_config
from himos_skills.learning.encoders import SelectorExtractor
from himos_skills.learning.train_selector import CARD, LATEST, checkpoint_name, train_selector
from himos_skills.learning.training_run import ppo_arguments
from himos_skills.paths import POLICIES_DIR

TINY = """\
env:
  scenes: [seen_01]
  map_size: 64
ppo:
  n_steps: 8
  n_minibatches: 2
  n_epochs: 1
policy:
  net_arch: [16]
  features_dim: 32
total_timesteps: 16
n_envs: 1
seed: 5
checkpoint_every: 8
out: {out}
device: cpu
"""


def _write(tmp_path: Path, text: str, name: str = "tiny.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text.format(out=tmp_path / "run"))
    return path


def test_a_tiny_run_checkpoints_writes_a_card_and_resumes(tmp_path: Path) -> None:
    config_file = _write(tmp_path, TINY)
    result = train_selector(load_config(config_file), resume=False, progress=False)
    out = tmp_path / "run"
    assert result.num_timesteps == 16 and result.checkpoint == out / checkpoint_name(16)
    assert (out / checkpoint_name(8)).is_file() and (out / checkpoint_name(16)).is_file()  # every 8 + final
    assert (out / LATEST).read_text().strip() == checkpoint_name(16)
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporaries
    card = json.loads((out / CARD).read_text())
    assert card["seed"] == 5 and card["config"]["ppo"]["n_steps"] == 8 and card["latest"] == checkpoint_name(16)
    assert card["git"] is None or len(card["git"]["commit"]) == 40
    assert [(s["from"], s["to"]) for s in card["segments"]] == [(0, 16)]
    header = (out / "logs" / "from_0" / "progress.csv").read_text().splitlines()[0]
    assert "rollout/mean_skill_duration" in header  # to recalibrate n on our skills

    with pytest.raises(HimosError, match="--resume"):  # a fresh run does not overwrite
        train_selector(load_config(config_file), resume=False, progress=False)

    cli = CliRunner().invoke(app, ["train", "selector", "--config", str(config_file), "--resume", "--timesteps", "32", "--quiet"])
    assert cli.exit_code == 0, cli.output
    assert (out / LATEST).read_text().strip() == checkpoint_name(32)
    card = json.loads((out / CARD).read_text())
    assert [(s["from"], s["to"], s["seed"]) for s in card["segments"]] == [(0, 16, 5), (16, 32, 21)]
    model = load_model(out / checkpoint_name(32), AdaptiveMaskablePPO)
    assert model.num_timesteps == 32 and model.discount_n == 7.0 and model.batch_size == 4
    assert model.clip_range(1.0) == pytest.approx(0.1) and model.ent_coef == pytest.approx(0.005)

    again = CliRunner().invoke(app, ["train", "selector", "--config", str(config_file), "--resume", "--timesteps", "32", "--quiet"])
    assert again.exit_code == 0 and "32 timesteps" in again.output  # already there: nothing to do
    assert len(json.loads((out / CARD).read_text())["segments"]) == 2

    card = json.loads((out / CARD).read_text())
    del card["config"]["env"]["local_steps"]  # a run begun before that option existed resumes
    (out / CARD).write_text(json.dumps(card))
    older = CliRunner().invoke(app, ["train", "selector", "--config", str(config_file), "--resume", "--timesteps", "40", "--quiet"])
    assert older.exit_code == 0, older.output
    assert (out / LATEST).read_text().strip() == checkpoint_name(40)

    changed = _write(tmp_path, TINY.replace("n_epochs: 1", "n_epochs: 2"), "changed.yaml")
    with pytest.raises(HimosError, match=r"'ppo\.n_epochs' \(1 in the checkpoint's card, 2 now\)"):
        train_selector(load_config(changed), resume=True, progress=False)


def test_target_kl_reaches_ppo_and_defaults_to_no_limit(tmp_path: Path) -> None:
    """ppo.target_kl (ours, SB3's early stop of an update) is off unless the config sets it."""
    plain = load_config(_write(tmp_path, TINY))
    assert ppo_arguments(plain.ppo, plain.batch_size)["target_kl"] is None
    limited = load_config(_write(tmp_path, TINY.replace("  n_epochs: 1", "  n_epochs: 1\n  target_kl: 0.02"), "kl.yaml"))
    assert ppo_arguments(limited.ppo, limited.batch_size)["target_kl"] == 0.02


def test_resume_without_a_checkpoint_is_refused(tmp_path: Path) -> None:
    with pytest.raises(HimosError, match="nothing to resume"):
        train_selector(load_config(_write(tmp_path, TINY)), resume=True, progress=False)


def test_a_typo_key_names_the_file_line_and_key(tmp_path: Path) -> None:
    path = _write(tmp_path, TINY.replace("  n_epochs: 1", "  n_epoch: 1"))
    with pytest.raises(InputFileError) as error:
        load_config(path)
    assert f"{path}:7: key 'ppo.n_epoch'" in str(error.value) and "spelling" in str(error.value)
    result = CliRunner().invoke(app, ["train", "selector", "--config", str(path)])
    assert result.exit_code != 0


def test_minibatches_must_split_the_rollout(tmp_path: Path) -> None:
    with pytest.raises(InputFileError, match="n_minibatches"):
        load_config(_write(tmp_path, TINY.replace("n_minibatches: 2", "n_minibatches: 3")))


def test_the_shipped_config_loads_with_the_papers_hyperparameters() -> None:
    config = load_config(POLICIES_DIR / "configs" / "selector_small.yaml")
    assert (config.ppo.clip_range, config.ppo.n_epochs, config.ppo.ent_coef, config.ppo.learning_rate) == (0.1, 4, 0.005, 5e-4)
    assert config.discount_n == 7 and config.policy.encoder == "small_cnn" and config.batch_size >= 2
    no_local = config.model_copy(update={"ablation": config.ablation.model_copy(update={"no_local": True})})
    assert no_local.discount_n == 10  # supplementary: n = 10 without local exploration


@pytest.mark.parametrize("encoder", ["small_cnn", "resnet18"])
@pytest.mark.parametrize("channels_last", [True, False])
def test_encoders_take_the_dict_observation(encoder: str, channels_last: bool) -> None:
    shape = (64, 64, 3) if channels_last else (3, 64, 64)
    space = spaces.Dict(
        {
            "coarse_map": spaces.Box(0, 255, shape=shape, dtype=np.uint8),
            "goal": spaces.Box(0.0, 1.0, shape=(6,), dtype=np.float32),
            "valid": spaces.Box(0.0, 1.0, shape=(12,), dtype=np.float32),
            "robot_state": spaces.Box(-1.0, 1.0, shape=(22,), dtype=np.float32),
        }
    )
    extractor = SelectorExtractor(space, encoder=encoder, features_dim=32)  # type: ignore[arg-type]
    batch = {k: th.as_tensor(np.stack([s.sample() for _ in range(2)])).float() / (255.0 if k == "coarse_map" else 1.0) for k, s in space.spaces.items()}
    features = extractor(batch)
    assert features.shape == (2, 32) and th.isfinite(features).all()
    with pytest.raises(ValueError, match="unknown encoder"):
        SelectorExtractor(space, encoder="vgg")  # type: ignore[arg-type]


def test_two_envs_train_in_spawned_worker_processes(tmp_path: Path) -> None:
    """n_envs > 1: SubprocVecEnv (spawn); masks come from the workers through env_method."""
    text = TINY.replace("n_envs: 1", "n_envs: 2").replace("n_steps: 8", "n_steps: 2").replace("total_timesteps: 16", "total_timesteps: 4")
    result = train_selector(load_config(_write(tmp_path, text)), resume=False, progress=False)
    assert result.num_timesteps == 4 and result.checkpoint.is_file()


@pytest.mark.parametrize("ablation,key,value", [("no_masking", "ablation.masking", False), ("no_frontier", "ablation.no_frontier", True), ("no_local", "ablation.no_local", True)])
def test_each_shipped_ablation_config_changes_one_key_of_the_shipped_config(ablation: str, key: str, value: bool) -> None:
    from himos_skills.learning.config import config_differences

    configs = POLICIES_DIR / "configs"
    main = load_config(configs / "himos_selector_warm.yaml").identity()  # the shipped selector's config
    variant = load_config(configs / f"himos_selector_{ablation}.yaml").identity()
    assert config_differences(main, variant) == sorted([key, "out"])
    assert variant["ablation"][key.split(".")[1]] is value


def test_instance_features_train_into_the_checkpoints_observation_space(tmp_path: Path) -> None:
    """env.instance_features (ours): the env, the extractor and the saved checkpoint all carry
    the per-slot 'instances' vector, and it reaches the features (changing it changes them)."""
    config = load_config(_write(tmp_path, TINY.replace("  map_size: 64", "  map_size: 64\n  instance_features: true")))
    assert config.env_kwargs()["instance_features"] is True
    result = train_selector(config, resume=False, progress=False)
    model = load_model(result.checkpoint, AdaptiveMaskablePPO)
    assert model.observation_space["instances"].shape == (40,)
    extractor = model.policy.features_extractor
    assert extractor.vector_keys[-1] == "instances"
    batch = {k: th.zeros((1, *s.shape)) for k, s in model.observation_space.spaces.items()}
    shifted = {**batch, "instances": th.ones((1, 40))}
    with th.no_grad():
        assert not th.equal(extractor(batch), extractor(shifted))
    assert load_config(_write(tmp_path, TINY, "plain.yaml")).env_kwargs()["instance_features"] is False  # the paper's by default


@pytest.mark.parametrize("share", [True, False])
def test_actor_and_critic_share_one_extractor_unless_told_not_to(tmp_path: Path, share: bool) -> None:
    text = TINY if share else TINY.replace("  features_dim: 32", "  features_dim: 32\n  share_features_extractor: false")
    result = train_selector(load_config(_write(tmp_path, text)), resume=False, progress=False)
    policy = load_model(result.checkpoint, AdaptiveMaskablePPO).policy
    assert policy.share_features_extractor is share
    assert (policy.vf_features_extractor is policy.pi_features_extractor) is share
