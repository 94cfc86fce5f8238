"""Warm-starting the selector from a rule-based one: returns, demonstrations, fit, resumable cache."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from himos_skills.learning.config import load_config
from himos_skills.learning.selector_imitation import DEMONSTRATIONS, OBSERVATION_KEYS, collect_selector_demonstrations, discounted_returns, load_demonstrations
from himos_skills.learning.train_selector import IMITATION_FILE, WARM_START_FILE, train_selector
from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION, LOCAL_EXPLORATION
from himos_skills.selectors.sgolam import SGoLAM

WARM = """\
env:
  scenes: [seen_01]
  map_size: 64
ppo:
  n_steps: 8
  n_minibatches: 1
  n_epochs: 1
policy:
  net_arch: [16]
  features_dim: 32
imitation:
  teacher: sgolam
  decisions: 24
  epochs: 12
  learning_rate: 0.003
total_timesteps: 8
n_envs: 1
seed: 3
checkpoint_every: 8
out: {out}
device: cpu
"""


def _majority_share(*files: Path) -> float:
    """The share of the most common teacher choice in demonstration files: the agreement a
    learner gets by always making it."""
    actions = np.concatenate([np.load(f)["action"] for f in files])
    return float(np.bincount(actions).max() / len(actions))


def test_returns_use_the_adaptive_discount_and_stop_at_episode_ends() -> None:
    rewards = np.array([1.0, 2.0, 4.0, 8.0])
    durations = np.array([7, 14, 7, 7])
    ends = np.array([False, False, True, True])
    returns = discounted_returns(rewards, durations, ends, gamma=0.5, n=7)
    # gamma ** (d / n): a decision of 7 steps discounts by 0.5, of 14 steps by 0.25
    assert returns[3] == pytest.approx(8.0)  # an episode of its own
    assert returns[2] == pytest.approx(4.0)  # the last decision of the first episode: nothing follows
    assert returns[1] == pytest.approx(2.0 + 0.25 * 4.0)
    assert returns[0] == pytest.approx(1.0 + 0.5 * (2.0 + 0.25 * 4.0))


@pytest.fixture(scope="module")
def demonstrations() -> dict[str, np.ndarray]:
    return collect_selector_demonstrations({"scenes": ["seen_01"], "map_size": 64}, "sgolam", {}, decisions=10, workers=1, seed=0)


def test_demonstrations_are_whole_episodes_of_valid_teacher_choices(demonstrations: dict[str, np.ndarray]) -> None:
    data = demonstrations
    n = len(data["action"])
    assert n >= 10 and data["end"][-1]  # at least what was asked, and the last episode complete
    assert all(len(data[key]) == n for key in (*OBSERVATION_KEYS, "mask", "reward", "duration", "end"))
    assert data["mask"][np.arange(n), data["action"]].all()  # the teacher only chose valid actions
    assert (data["valid"] == data["mask"]).all()  # the observation's valid vector is the mask
    assert (data["action"] >= FIRST_INSTANCE_ACTION).any()  # it went for mapped instances, not only exploration
    assert (data["duration"] >= 1).all()


def test_a_warm_started_run_repeats_its_teacher_and_reuses_saved_demonstrations(tmp_path: Path) -> None:
    config_file = tmp_path / "warm.yaml"
    config_file.write_text(WARM.format(out=tmp_path / "run"))
    config = load_config(config_file)
    train_selector(config, progress=False)
    out = tmp_path / "run"
    record = json.loads((out / IMITATION_FILE).read_text())
    assert record["teacher"] == "sgolam" and record["decisions"] >= 24
    assert record["cross_entropy_last"] < record["cross_entropy_first"]
    # it learned more than the teacher's most common choice (frontier exploration, 56 % here);
    # not all of it: SGoLAM+ keeps memory (failed objects, no-path doors) the map does not show
    assert record["agreement_last"] > _majority_share(out / DEMONSTRATIONS)
    assert (out / WARM_START_FILE).is_file()  # the warm start alone, to evaluate before PPO
    # the demonstrations are kept with what they were collected with, and found again
    meta = {"env": config.env_kwargs(), "teacher": "sgolam", "teacher_config": {}, "decisions": 24, "seed": 3, "workers": 1, "teacher_mask": False}
    assert load_demonstrations(out / DEMONSTRATIONS, meta) is not None
    assert load_demonstrations(out / DEMONSTRATIONS, {**meta, "teacher": "greedy"}) is None


@pytest.mark.parametrize("from_returns", [True, False])
def test_the_critic_can_start_at_the_demonstrations_mean_return(demonstrations: dict[str, np.ndarray], from_returns: bool) -> None:
    """imitation.value_bias_from_returns: the critic's output starts at the mean return (a
    fit at a vanishing learning rate leaves it there), else at SB3's 0."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from himos_skills.envs.high_level import HighLevelEnv
    from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
    from himos_skills.learning.encoders import SelectorExtractor
    from himos_skills.learning.selector_imitation import imitate_selector

    env = DummyVecEnv([lambda: HighLevelEnv(scenes=["seen_01"], map_size=64)])
    kwargs = {"features_extractor_class": SelectorExtractor, "features_extractor_kwargs": {"features_dim": 32}, "net_arch": {"pi": [16], "vf": [16]}}
    model = AdaptiveMaskablePPO("MultiInputPolicy", env, n_steps=8, batch_size=8, policy_kwargs=kwargs, seed=0, device="cpu")
    imitate_selector(model, demonstrations, epochs=1, batch_size=8, learning_rate=1e-12, gamma=0.99, discount_n=7.0, value_bias_from_returns=from_returns)
    returns = discounted_returns(demonstrations["reward"], demonstrations["duration"], demonstrations["end"], 0.99, 7.0)
    expected = float(returns.mean()) if from_returns else 0.0
    assert float(model.policy.value_net.bias.detach()) == pytest.approx(expected, abs=1e-6)
    assert abs(float(returns.mean())) > 1.0  # the two cases differ
    env.close()


class SGoLAMHidingLocal(SGoLAM):
    """SGoLAM+ whose considered mask leaves out local exploration: makes the recorded mask
    tell the two collection modes apart whatever the episodes hold."""

    name = "sgolam_hiding_local"

    def considered(self, ctx, mask):  # type: ignore[no-untyped-def]
        shown = super().considered(ctx, mask)
        shown[LOCAL_EXPLORATION] = False
        return shown


def test_with_teacher_mask_the_learner_is_shown_what_the_teacher_chose_among(monkeypatch: pytest.MonkeyPatch) -> None:
    """imitation.teacher_mask: the recorded valid vector and mask are the teacher's considered
    actions (plus its choice); without it, the env's."""
    monkeypatch.setenv("HIMOS_ALLOWED_MODULES", __name__)  # the teacher is this test module's class
    teacher = f"{__name__}:SGoLAMHidingLocal"
    env = {"scenes": ["seen_01"], "map_size": 64}
    shown = collect_selector_demonstrations(env, teacher, {}, decisions=20, workers=1, seed=0, teacher_mask=True)
    masks = shown["mask"].astype(bool)
    assert np.array_equal(shown["valid"].astype(bool), masks)
    assert masks[np.arange(len(masks)), shown["action"]].all()  # its choice is among them
    assert np.array_equal(masks[:, LOCAL_EXPLORATION], shown["action"] == LOCAL_EXPLORATION)
    plain = collect_selector_demonstrations(env, teacher, {}, decisions=20, workers=1, seed=0)
    assert np.array_equal(plain["action"], shown["action"])  # the teacher acts the same; only the record differs
    assert plain["mask"][:, LOCAL_EXPLORATION].all()  # the env's: local exploration is always valid


def test_dagger_lets_the_learner_drive_while_the_teacher_labels(tmp_path: Path, demonstrations: dict[str, np.ndarray]) -> None:
    """imitation.dagger_rounds: with a learner checkpoint its argmax runs, the teacher's choice
    on each state it reaches is the label."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from himos_skills.envs.high_level import HighLevelEnv
    from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
    from himos_skills.learning.encoders import SelectorExtractor

    env_kwargs = {"scenes": ["seen_01"], "map_size": 64}
    env = DummyVecEnv([lambda: HighLevelEnv(**env_kwargs)])
    kwargs = {"features_extractor_class": SelectorExtractor, "features_extractor_kwargs": {"features_dim": 32}, "net_arch": {"pi": [16], "vf": [16]}}
    learner = AdaptiveMaskablePPO("MultiInputPolicy", env, n_steps=8, batch_size=8, policy_kwargs=kwargs, seed=0, device="cpu")  # untrained: not SGoLAM+
    learner.save(tmp_path / "learner.zip")
    env.close()
    data = collect_selector_demonstrations(env_kwargs, "sgolam", {}, decisions=10, workers=1, seed=0, learner=str(tmp_path / "learner.zip"))
    n = len(data["action"])
    assert n >= 10 and data["end"][-1]
    masks = data["mask"].astype(bool)
    assert masks[np.arange(n), data["action"]].all() and masks[np.arange(n), data["driven"]].all()
    for i in range(n):  # what ran is the learner's argmax on what it was shown
        obs = {key: data[key][i] for key in OBSERVATION_KEYS}
        assert data["driven"][i] == int(learner.predict(obs, action_masks=masks[i], deterministic=True)[0])
    assert (data["driven"] != data["action"]).any()  # the labels are the teacher's, not the learner's
    assert (demonstrations["driven"] == demonstrations["action"]).all()  # without a learner the teacher drives


def test_a_dagger_round_refits_on_the_learners_episodes_and_keeps_them(tmp_path: Path) -> None:
    config_file = tmp_path / "dagger.yaml"
    config_file.write_text(WARM.format(out=tmp_path / "run").replace("  epochs: 12\n", "  epochs: 12\n  dagger_rounds: 1\n"))
    config = load_config(config_file)
    train_selector(config, progress=False)
    out = tmp_path / "run"
    record = json.loads((out / IMITATION_FILE).read_text())
    (round_,) = record["dagger"]
    assert round_["round"] == 1 and round_["decisions"] >= 24 and 0.0 <= round_["learner_agreement"] <= 1.0
    assert record["decisions"] >= 48  # the fit ran on both collections
    assert record["agreement_last"] > _majority_share(out / DEMONSTRATIONS, out / "dagger_1.npz")
    assert (out / "dagger_1.npz").is_file() and not list(out.glob(".dagger_learner_*"))  # the round's data kept, its learner not
    with np.load(out / DEMONSTRATIONS) as teacher:  # the teacher's return is of its own episodes, not the learner's
        assert record["teacher_return"] == pytest.approx(teacher["reward"].sum() / teacher["end"].sum(), abs=1e-3)
