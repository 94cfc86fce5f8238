"""The learned local explorer: direction head trained jointly with PPO, checkpoints, use in the skill."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch as th
from torch.nn import functional as F

from himos_skills.envs.local_search import DIRECTION_KEY, LocalSearchEnv
from himos_skills.errors import HimosError, InputFileError
from himos_skills.learning.config import LocalTrainConfig, load_config
from himos_skills.learning.local_policy import DirectionAwarePolicy, LearnedLocalPolicy, LocalExplorerExtractor
from himos_skills.learning.train_local import checkpoint_name, train_local_exploration
from himos_skills.skills.builtin import LocalExploration

TINY = """\
env: {{scenes: [seen_01], max_steps: 12}}
ppo: {{n_steps: 8, n_minibatches: 2, n_epochs: 1}}
policy: {{net_arch: [16]}}
total_timesteps: 16
n_envs: 1
seed: 3
checkpoint_every: 8
out: {out}
"""


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("local")
    config = folder / "tiny.yaml"
    config.write_text(TINY.format(out=folder / "run"))
    result = train_local_exploration(load_config(config, LocalTrainConfig), progress=False)
    assert result.num_timesteps == 16
    return result.checkpoint


def test_training_checkpoints_logs_the_direction_loss_and_resumes(trained: Path, tmp_path: Path) -> None:
    out = trained.parent
    assert trained.name == checkpoint_name(16) and (out / checkpoint_name(8)).is_file()
    card = json.loads((out / "card.json").read_text())
    assert card["seed"] == 3 and card["config"]["policy"]["aux_weight"] == 0.1
    header = (out / "logs" / "from_0" / "progress.csv").read_text().splitlines()[0].split(",")
    assert "train/direction_loss" in header and "train/direction_accuracy" in header
    config = load_config(out.parent / "tiny.yaml", LocalTrainConfig).model_copy(update={"total_timesteps": 24})
    resumed = train_local_exploration(config, resume=True, progress=False)
    assert resumed.num_timesteps == 24
    assert [(s["from"], s["to"]) for s in json.loads((out / "card.json").read_text())["segments"]] == [(0, 16), (16, 24)]


def test_the_direction_loss_enters_ppos_loss_with_its_weight(trained: Path) -> None:
    """PPO's loss has ent_coef * -mean(entropy); the policy's entropy carries weight * CE through it."""
    policy = LearnedLocalPolicy.load(trained).model.policy
    assert isinstance(policy, DirectionAwarePolicy) and policy.ent_coef > 0
    env = LocalSearchEnv(scenes="seen_01", max_steps=12)
    obs, _ = env.reset(seed=0)
    env.close()
    tensors, _ = policy.obs_to_tensor(obs)
    actions = th.zeros(1, 2)
    _, _, entropy = policy.evaluate_actions(tensors, actions)
    extractor = policy.features_extractor
    assert isinstance(extractor, LocalExplorerExtractor)
    ce = F.cross_entropy(extractor.direction_logits, tensors[DIRECTION_KEY].long().view(-1))
    plain = policy.get_distribution(tensors).entropy()
    injected = policy.ent_coef * -entropy.mean()
    assert float(injected.detach()) == pytest.approx(float((policy.ent_coef * -plain.mean() + policy.aux_weight * ce).detach()), rel=1e-5)
    policy.zero_grad()
    injected.backward()
    assert float(extractor.direction_head.weight.grad.abs().sum()) > 0  # the head learns from the label


def test_the_skill_runs_a_checkpoint_and_never_needs_the_label(trained: Path) -> None:
    env = LocalSearchEnv(scenes="seen_01", max_steps=50)
    env.reset(seed=1)
    skill = LocalExploration(policy=str(trained))
    outcome = skill.run(env.ctx)
    env.close()
    assert outcome.succeeded and outcome.duration == 4  # training mode: 4 steps per invocation
    assert isinstance(skill.policy, LearnedLocalPolicy) and 0 <= skill.policy.last_direction < 12


def test_the_same_observation_gives_the_same_action(trained: Path) -> None:
    env = LocalSearchEnv(scenes="seen_01", max_steps=12)
    obs, _ = env.reset(seed=2)
    env.close()
    del obs[DIRECTION_KEY]
    policy = LearnedLocalPolicy.load(trained)
    np.testing.assert_array_equal(policy.predict(obs), policy.predict(obs))


def test_a_missing_or_foreign_checkpoint_is_named(tmp_path: Path) -> None:
    with pytest.raises(HimosError, match="nothing.zip' does not exist"):
        LearnedLocalPolicy.load(tmp_path / "nothing.zip")
    foreign = tmp_path / "foreign.zip"
    foreign.write_bytes(b"not a zip")
    with pytest.raises(HimosError, match="foreign.zip' is not a local exploration checkpoint"):
        LearnedLocalPolicy.load(foreign)


def test_config_errors_name_file_and_key(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("env: {collision_penalty: 0.5}\ntotal_timesteps: 10\ncheckpoint_every: 5\nout: x\n")
    with pytest.raises(InputFileError, match=r"bad.yaml.*collision_penalty"):
        load_config(bad, LocalTrainConfig)
