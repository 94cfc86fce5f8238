"""Shipping a trained policy: a smaller checkpoint that acts the same, with its card and curve."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.envs.local_search import DIRECTION_KEY, LocalSearchEnv
from himos_skills.errors import HimosError
from himos_skills.learning.config import LocalTrainConfig, load_config
from himos_skills.learning.checkpoint import load_model
from himos_skills.learning.local_policy import DirectionAwarePPO
from himos_skills.learning.shipping import ship
from himos_skills.learning.train_local import train_local_exploration

TINY = """\
env: {{scenes: [seen_01], max_steps: 8}}
ppo: {{n_steps: 8, n_minibatches: 2, n_epochs: 1}}
policy: {{net_arch: [16]}}
total_timesteps: 16
n_envs: 1
checkpoint_every: 8
out: {out}
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("ship")
    (folder / "tiny.yaml").write_text(TINY.format(out=folder / "run"))
    train_local_exploration(load_config(folder / "tiny.yaml", LocalTrainConfig), progress=False)
    return folder / "run"


def test_the_shipped_policy_is_smaller_and_acts_like_the_checkpoint(run: Path, tmp_path: Path) -> None:
    shipped = ship(run, tmp_path / "policy")
    checkpoint = run / (run / "latest").read_text().strip()
    assert shipped.stat().st_size < 0.5 * checkpoint.stat().st_size  # no Adam moments
    env = LocalSearchEnv(scenes="seen_01", max_steps=8)
    obs, _ = env.reset(seed=0)
    env.close()
    original = load_model(checkpoint, DirectionAwarePPO).predict(obs, deterministic=True)[0]
    copied = load_model(shipped, DirectionAwarePPO).predict(obs, deterministic=True)[0]
    np.testing.assert_array_equal(original, copied)
    assert DIRECTION_KEY in obs


def test_the_card_records_what_was_shipped_and_the_curve_plots(run: Path, tmp_path: Path) -> None:
    ship(run, tmp_path / "policy")
    card = json.loads((tmp_path / "policy" / "card.json").read_text())
    assert card["shipped"]["timesteps"] == 16 and card["shipped"]["from_checkpoint"] == "local_exploration_16_steps.zip"
    logged = (run / "logs" / "from_0" / "progress.csv").read_text().splitlines()
    elapsed = float(dict(zip(logged[0].split(","), logged[-1].split(",")))["time/time_elapsed"])
    assert card["shipped"]["training_seconds"] == elapsed and card["config"]["seed"] == 0
    assert card["algorithm"] == "himos_skills.learning.local_policy:DirectionAwarePPO"  # what loads it, not a guess
    assert (tmp_path / "policy" / "progress.csv").read_text().startswith(("rollout", "time", "train"))
    result = CliRunner().invoke(app, ["train", "curve", str(tmp_path / "policy"), "--out", str(tmp_path / "curve.png")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_a_folder_without_a_run_is_refused(tmp_path: Path) -> None:
    with pytest.raises(HimosError, match="has no card.json"):
        ship(tmp_path, tmp_path / "policy")


def test_a_card_naming_an_algorithm_we_do_not_train_is_refused_without_importing_it(run: Path, tmp_path: Path) -> None:
    """The card's 'algorithm' is looked up among ours, never imported: a card is a file too."""
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    card = json.loads((copy / "card.json").read_text())
    for named in ("himos_skills.learning.local_policy:NoSuchPPO", "json:JSONDecoder", "stable_baselines3:PPO"):
        card["algorithm"] = named
        (copy / "card.json").write_text(json.dumps(card))
        with pytest.raises(HimosError, match=rf"algorithm '{named}' is not one HIMOS trains; expected one of .*:AdaptiveMaskablePPO"):
            ship(copy, tmp_path / "policy")
