"""The learned selector backend: the env's observation, valid choices in a tree, clear errors.

A tiny untrained AdaptiveMaskablePPO (36 px map, the two-room test apartment) stands in for
the shipped weights: what is tested is the plumbing, not what the policy learned.
"""

from __future__ import annotations

import dataclasses
import itertools
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from himos_skills.envs.high_level import HighLevelEnv
from himos_skills.envs.high_level_observation import HISTORY
from himos_skills.errors import HimosError, InputFileError
from himos_skills.evaluation.episode import EpisodeResult, EpisodeSpec, run_episode
from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
from himos_skills.learning.encoders import SelectorExtractor
from himos_skills.paths import TREES_DIR
from himos_skills import paths
from himos_skills.selectors.actions import NUM_ACTIONS, ActionSet
from himos_skills.selectors.learned import LearnedSelector
from himos_skills.skills.context import SkillContext
from himos_skills.tree import registry
from himos_skills.tree.loader import load_tree

MAP_SIZE = 36  # the smallest map the small CNN takes (kernels 8, 4, 3; strides 4, 2, 1)
TINY_POLICY = {
    "features_extractor_class": SelectorExtractor,
    "features_extractor_kwargs": {"encoder": "small_cnn", "features_dim": 32},
    "net_arch": {"pi": [16], "vf": [16]},
}


@pytest.fixture(scope="session")
def scene() -> str:
    return str(Path(__file__).parent / "data" / "two_rooms.yaml")


@pytest.fixture(scope="session")
def checkpoint(tmp_path_factory: pytest.TempPathFactory, scene: str) -> Path:
    """An untrained selector saved as 'himos train selector' saves one (SB3 zip, channel-first map space)."""
    env = DummyVecEnv([lambda: HighLevelEnv(scenes=scene, map_size=MAP_SIZE)])
    model = AdaptiveMaskablePPO("MultiInputPolicy", env, n_steps=8, batch_size=8, policy_kwargs=TINY_POLICY, seed=0, device="cpu")
    path = tmp_path_factory.mktemp("policy") / "selector_0_steps.zip"
    model.save(path)
    env.close()
    return path


@pytest.fixture()
def env(scene: str):
    e = HighLevelEnv(scenes=scene, map_size=MAP_SIZE)
    yield e
    e.close()


def assert_same_observation(got: dict[str, np.ndarray], expected: dict[str, np.ndarray]) -> None:
    assert got.keys() == expected.keys()
    for key in expected:
        assert got[key].dtype == expected[key].dtype and got[key].shape == expected[key].shape, key
        np.testing.assert_array_equal(got[key], expected[key], err_msg=key)


def test_learned_is_a_registered_backend() -> None:
    assert registry.selector_class("learned") is LearnedSelector


def test_the_backend_sees_exactly_what_the_env_gives(env: HighLevelEnv, checkpoint: Path) -> None:
    backend = LearnedSelector(policy=str(checkpoint))
    assert backend.observation.map_size == MAP_SIZE  # read from the checkpoint's (channel-first) space
    obs, _ = env.reset(seed=0)
    backend.reset(env.ctx, env.actions, np.random.default_rng(0))
    chosen = []
    for _ in range(6):
        mask = env.action_masks()
        assert_same_observation(backend.observe_now(env.ctx, mask), obs)
        action = backend.select(env.ctx, env.actions, mask)
        assert mask[action]
        chosen.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    assert_same_observation(backend.observe_now(env.ctx, env.action_masks()), obs)  # the history agrees too
    history = obs["robot_state"][-HISTORY:]
    np.testing.assert_allclose(history[-len(chosen) :], np.array(chosen, dtype=np.float32) / (NUM_ACTIONS - 1))
    backend.reset(env.ctx, env.actions, np.random.default_rng(0))  # a new episode forgets the history
    assert (backend.observe_now(env.ctx, env.action_masks())["robot_state"][-HISTORY:] == -1.0).all()


def test_backends_of_one_file_share_the_loaded_policy(checkpoint: Path) -> None:
    assert LearnedSelector(policy=str(checkpoint)).model is LearnedSelector(policy=str(checkpoint), deterministic=False).model


def test_sampled_choices_are_valid_and_seeded_by_the_episode(env: HighLevelEnv, checkpoint: Path) -> None:
    env.reset(seed=1)
    mask = env.action_masks()
    backend = LearnedSelector(policy=str(checkpoint), deterministic=False)

    def choices(seed: int) -> list[int]:
        backend.reset(env.ctx, env.actions, np.random.default_rng(seed))
        return [backend.select(env.ctx, env.actions, mask) for _ in range(12)]

    first = choices(3)
    assert all(mask[a] for a in first) and first == choices(3)


def test_the_himos_tree_runs_an_episode_choosing_only_valid_actions(checkpoint: Path, scene: str, monkeypatch: pytest.MonkeyPatch) -> None:
    tree = load_tree(TREES_DIR / "himos.yaml", {"root.selector_node.config.policy": str(checkpoint)})
    backend = tree.root.backend
    assert isinstance(backend, LearnedSelector) and tree.name == "himos"
    greedy = load_tree(TREES_DIR / "greedy.yaml").root.actions
    for kind in ("local_exploration", "frontier_exploration", "navigate", "open"):  # the baselines' skills
        assert getattr(tree.root.actions, kind).config == getattr(greedy, kind).config, kind

    decisions: list[tuple[int, np.ndarray]] = []
    select = backend.select

    def spy(ctx: SkillContext, actions: ActionSet, mask: np.ndarray) -> int:  # what the node offered, what it got
        action = select(ctx, actions, mask)
        decisions.append((action, mask.copy()))
        return action

    monkeypatch.setattr(backend, "select", spy)
    result = run_episode(EpisodeSpec(tree="himos", split="seen", scene=scene, num_objects=1, episode=0), tree=tree)
    assert decisions and all(mask[action] for action, mask in decisions)
    recorded = [d.action for d in tree.runtime.statistics.decisions]  # finished skills; the last may be cut by the end
    assert recorded and recorded == [a for a, _ in decisions][: len(recorded)]
    assert 0 < result.steps <= 1000 and result.success == (result.found == 1)


def test_a_missing_policy_is_a_load_error_naming_the_file(tmp_path: Path) -> None:
    missing = tmp_path / "nowhere" / "policy.zip"
    tree = tmp_path / "mine.yaml"
    tree.write_text((TREES_DIR / "himos.yaml").read_text().replace("policies/himos_selector_dagger/policy.zip", str(missing)))
    with pytest.raises(InputFileError) as error:
        load_tree(tree)
    message = str(error.value)
    line = next(i for i, text in enumerate(tree.read_text().splitlines(), start=1) if str(missing) in text)
    assert f"{tree}:{line}: key 'root.selector_node.config'" in message
    assert str(missing) in message and "not found" in message and "checkpoint .zip" in message


def test_files_that_are_not_selector_checkpoints_are_refused(tmp_path: Path) -> None:
    text = tmp_path / "notes.zip"
    text.write_text("not a zip")
    with pytest.raises(HimosError, match=rf"{text} is not a zip file; expected an SB3 checkpoint"):
        LearnedSelector(policy=str(text))
    other = tmp_path / "other.zip"
    with zipfile.ZipFile(other, "w") as archive:
        archive.writestr("readme.txt", "hello")
    with pytest.raises(HimosError, match=rf"{other} is a zip without data and policy.pth"):
        LearnedSelector(policy=str(other))
    cartpole = tmp_path / "cartpole.zip"
    AdaptiveMaskablePPO("MlpPolicy", DummyVecEnv([lambda: gym.make("CartPole-v1")]), n_steps=8, batch_size=8, device="cpu").save(cartpole)
    with pytest.raises(HimosError, match=rf"{cartpole} has action space Discrete\(2\); a selector's is Discrete\(12\)"):
        LearnedSelector(policy=str(cartpole))


def test_a_folder_stands_for_its_latest_checkpoint_or_its_policy_zip(tmp_path: Path, checkpoint: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / checkpoint.name).write_bytes(checkpoint.read_bytes())
    (run / "latest").write_text(checkpoint.name + "\n")
    assert LearnedSelector(policy=str(run)).path == (run / checkpoint.name).resolve()
    shipped = tmp_path / "policies" / "himos_selector"
    shipped.mkdir(parents=True)
    (shipped / "policy.zip").write_bytes(checkpoint.read_bytes())
    monkeypatch.setattr(paths, "DATA_ROOT", tmp_path)  # relative paths: the repository root when not in the working directory
    monkeypatch.chdir(run)
    assert LearnedSelector(policy="policies/himos_selector").path == (shipped / "policy.zip").resolve()
    monkeypatch.setattr(paths, "DATA_ROOT", tmp_path / "elsewhere")
    monkeypatch.chdir(tmp_path)  # the working directory first
    assert LearnedSelector(policy="run").path == (run / checkpoint.name).resolve()
    own = tmp_path / "mine" / "policies" / "himos_selector"  # a user's own copy beside the shipped one
    own.mkdir(parents=True)
    (own / "policy.zip").write_bytes(checkpoint.read_bytes())
    monkeypatch.setattr(paths, "DATA_ROOT", tmp_path)
    monkeypatch.chdir(tmp_path / "mine")
    assert LearnedSelector(policy="policies/himos_selector").path == (own / "policy.zip").resolve()
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(HimosError, match=r"holds neither a 'latest' pointer nor a policy.zip"):
        LearnedSelector(policy=str(empty))
    (run / "latest").write_text("selector_99_steps.zip\n")
    with pytest.raises(HimosError, match=r"names selector_99_steps.zip, which does not exist"):
        LearnedSelector(policy=str(run))


@pytest.mark.parametrize("remember", [True, False])
def test_an_instance_without_a_path_is_masked_until_a_door_opens(env: HighLevelEnv, checkpoint: Path, remember: bool) -> None:
    from himos_skills.selectors.actions import FIRST_INSTANCE_ACTION
    from himos_skills.skills.outcome import FailureReason, SkillOutcome, Status

    env.reset(seed=0)
    for _ in range(30):  # explore until an instance is mapped
        mask = env.action_masks()
        instance_actions = np.flatnonzero(mask[FIRST_INSTANCE_ACTION:]) + FIRST_INSTANCE_ACTION
        if len(instance_actions):
            break
        env.step(1 if mask[1] else 0)
    assert len(instance_actions), "exploring the two rooms maps the door or a target"
    backend = LearnedSelector(policy=str(checkpoint), remember_no_path=remember, skip_idle_repeats=False)  # the no-path memory alone
    backend.reset(env.ctx, env.actions, np.random.default_rng(0))
    action = int(instance_actions[0])
    backend.observe(action, SkillOutcome("navigate_to_instance", {"slot": action - FIRST_INSTANCE_ACTION}, Status.FAILURE, FailureReason.PLANNING, "no path"))
    chosen = {backend.select(env.ctx, env.actions, mask) for _ in range(20)}
    seen_valid = backend.observation.build(env.ctx, backend._considered(env.ctx, mask))["valid"]
    assert (action not in chosen and seen_valid[action] == 0.0) if remember else seen_valid[action] == 1.0
    door = env.ctx.world.doors[0]
    env.ctx.world.set_open(door)  # another door opens: paths may exist now
    assert backend._considered(env.ctx, mask)[action]


@pytest.mark.parametrize("skip", [True, False])
def test_an_action_that_took_no_step_is_not_chosen_again_until_one_takes_a_step(env: HighLevelEnv, checkpoint: Path, skip: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """A skill run that took no step changed nothing, so an argmax policy would choose it on the
    same observation again and again (on a validation episode 50 navigations to where the robot
    stood, then the node ended the episode stalled). The backend passes over it until a skill
    takes a step; with skip_idle_repeats off it is offered again."""
    from himos_skills.skills.outcome import SkillOutcome, Status

    env.reset(seed=0)
    backend = LearnedSelector(policy=str(checkpoint), skip_idle_repeats=skip)
    backend.reset(env.ctx, env.actions, np.random.default_rng(0))
    mask = env.valid_actions()
    offered: list[np.ndarray] = []
    monkeypatch.setattr(backend, "_predict", lambda obs, allowed: offered.append(allowed.copy()) or int(np.flatnonzero(allowed)[0]))
    idle = backend.select(env.ctx, env.actions, mask)
    backend.observe(idle, SkillOutcome("frontier_exploration", {}, Status.SUCCESS, None, "already there", duration=0))
    again = backend.select(env.ctx, env.actions, mask)
    assert (again != idle and not offered[-1][idle]) if skip else (again == idle and offered[-1][idle])
    backend.observe(again, SkillOutcome("local_exploration", {}, Status.SUCCESS, None, "", duration=4))
    assert backend.select(env.ctx, env.actions, mask) == idle  # a step was taken: the world may have changed
    only = np.zeros_like(mask)
    only[idle] = True
    backend.observe(idle, SkillOutcome("frontier_exploration", {}, Status.SUCCESS, None, "already there", duration=0))
    assert backend.select(env.ctx, env.actions, only) == idle  # never an empty mask: the idle action stays if it is the only one


@pytest.mark.parametrize("masking", [True, False])
def test_without_masking_the_policy_is_offered_every_action(env: HighLevelEnv, checkpoint: Path, masking: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """The "w/o IAM" ablation: the policy sees the valid actions in its observation but may
    choose any, as in its training env (whose action_masks() is all True then)."""
    backend = LearnedSelector(policy=str(checkpoint), masking=masking)
    assert backend.chooses_invalid is (not masking)
    offered: list[np.ndarray] = []
    predict = backend.model.predict

    def spy(obs: dict[str, np.ndarray], action_masks: np.ndarray, deterministic: bool) -> tuple[np.ndarray, None]:
        offered.append(np.asarray(action_masks).copy())
        return predict(obs, action_masks=action_masks, deterministic=deterministic)

    monkeypatch.setattr(backend.model, "predict", spy)
    env.reset(seed=0)
    backend.reset(env.ctx, env.actions, np.random.default_rng(0))
    mask = env.valid_actions()
    assert not mask.all()  # empty instance slots at the start
    obs = backend.observe_now(env.ctx, mask)
    backend.select(env.ctx, env.actions, mask)
    np.testing.assert_array_equal(offered[0], mask if masking else np.ones(NUM_ACTIONS, dtype=bool))
    np.testing.assert_array_equal(obs["valid"], mask.astype(np.float32))  # the observation shows the true mask either way


@pytest.mark.parametrize("period", [1, 2])
def test_an_unmasked_argmax_policy_in_a_cycle_of_invalid_choices_ends_the_episode_stalled(
    checkpoint: Path, scene: str, monkeypatch: pytest.MonkeyPatch, period: int
) -> None:
    """Invalid choices that come round to an observation already seen would cycle until the
    step limit (only idle steps pass): the episode stops there, stalled, with the same
    success, targets found and path as when it idles on to the limit."""
    overrides = {"root.selector_node.config.policy": str(checkpoint), "root.selector_node.config.masking": False}
    limit = 120
    spec = EpisodeSpec(tree="himos_no_masking", split="seen", scene=scene, num_objects=1, episode=0)

    def short(ctx: SkillContext) -> None:  # a 120-step limit keeps the idling run short
        ctx.task.config = dataclasses.replace(ctx.task.config, max_steps=limit)

    def run() -> EpisodeResult:
        tree = load_tree(TREES_DIR / "himos.yaml", overrides)
        turn = itertools.count()

        def invalid(obs: dict[str, np.ndarray], offered: np.ndarray) -> int:  # the last empty slots, in turn
            return int(np.flatnonzero(obs["valid"] < 0.5)[-1 - next(turn) % period])

        monkeypatch.setattr(tree.root.backend, "_predict", invalid)
        return run_episode(spec, tree=tree, on_context=short)

    stopped = run()
    assert stopped.stalled and not stopped.success and stopped.steps < 50  # the history fills in 16 decisions
    assert stopped.skills["invalid_choice"]["calls"] == stopped.steps
    monkeypatch.setattr(LearnedSelector, "repeats_forever", property(lambda self: False))
    idled = run()
    assert not idled.stalled and idled.steps == limit and idled.skills["invalid_choice"]["calls"] >= limit - 1  # the last cut by the end
    assert (idled.success, idled.found, idled.path_length, idled.spl) == (stopped.success, stopped.found, stopped.path_length, stopped.spl)


def test_a_checkpoint_trained_with_instance_features_is_given_them(tmp_path: Path, scene: str) -> None:
    """The backend reads from the checkpoint's space whether it was trained with per-slot
    instance features (env.instance_features) and builds the env's observation either way."""
    env_features = HighLevelEnv(scenes=scene, map_size=MAP_SIZE, instance_features=True)
    vec = DummyVecEnv([lambda: env_features])
    model = AdaptiveMaskablePPO("MultiInputPolicy", vec, n_steps=8, batch_size=8, policy_kwargs=TINY_POLICY, seed=0, device="cpu")
    path = tmp_path / "selector_0_steps.zip"
    model.save(path)
    backend = LearnedSelector(policy=str(path))
    assert backend.observation.instance_features
    obs, _ = env_features.reset(seed=0)
    backend.reset(env_features.ctx, env_features.actions, np.random.default_rng(0))
    for _ in range(4):
        mask = env_features.action_masks()
        assert_same_observation(backend.observe_now(env_features.ctx, mask), obs)
        action = backend.select(env_features.ctx, env_features.actions, mask)
        assert mask[action]
        obs, _, terminated, truncated, _ = env_features.step(action)
        if terminated or truncated:
            break
    vec.close()


def test_a_checkpoint_with_misshapen_instance_features_is_refused(tmp_path: Path, scene: str) -> None:
    from gymnasium import spaces

    from himos_skills.envs.high_level_observation import map_size_of, observation_space

    space = observation_space(MAP_SIZE, instance_features=True)
    space.spaces["instances"] = spaces.Box(0.0, 1.0, shape=(7,), dtype=np.float32)
    with pytest.raises(ValueError, match=r"observation 'instances' has shape \(7,\); a selector's has \(40,\)"):
        map_size_of(space)
