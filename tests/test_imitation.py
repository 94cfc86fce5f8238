"""The local explorer's warm start: demonstrations from a teacher, then a likelihood fit."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from himos_skills.envs.local_search import DIRECTION_KEY
from himos_skills.learning.config import LocalTrainConfig, load_config
from himos_skills.learning.imitation import collect_demonstrations, imitate
from himos_skills.learning.train_local import IMITATION_FILE, _fresh_model, make_env, train_local_exploration

TINY = """\
env: {{scenes: [seen_01], max_steps: 30}}
imitation: {{steps: {steps}, epochs: 2}}
ppo: {{n_steps: 16, n_minibatches: 2, n_epochs: 1}}
policy: {{net_arch: [16]}}
total_timesteps: 16
n_envs: 1
checkpoint_every: 16
out: {out}
"""


def _config(tmp_path: Path, steps: int) -> LocalTrainConfig:
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY.format(steps=steps, out=tmp_path / "run"))
    return load_config(path, LocalTrainConfig)


def test_demonstrations_are_the_teachers_actions_on_the_tasks_observations(tmp_path: Path) -> None:
    config = _config(tmp_path, 0)
    env = make_env(config, seed=0)
    observations, actions = collect_demonstrations(env, config.imitation.teacher, 40)
    env.close()
    assert actions.shape == (40, 2) and np.all(np.abs(actions) <= 1.0)
    assert observations["coarse_map"].shape == (40, 224, 224, 3) and DIRECTION_KEY in observations
    assert np.abs(actions).sum() > 0  # the teacher drives


def test_the_fit_makes_the_teachers_actions_more_likely(tmp_path: Path) -> None:
    config = _config(tmp_path, 0)
    env = make_env(config, seed=1)
    observations, actions = collect_demonstrations(env, config.imitation.teacher, 48)
    model = _fresh_model(config, env)
    result = imitate(model, observations, actions, epochs=15, batch_size=16, learning_rate=1e-3)
    env.close()
    assert result.nll_last < result.nll_first


def test_a_fresh_run_with_imitation_records_the_warm_start(tmp_path: Path) -> None:
    train_local_exploration(_config(tmp_path, 24), progress=False)
    record = json.loads((tmp_path / "run" / IMITATION_FILE).read_text())
    assert record["steps"] == 24 and record["teacher"].endswith("ReactiveExplorer")
