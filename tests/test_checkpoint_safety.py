"""Untrusted checkpoints never run code (issue #17): every way a policy.zip is read refuses a pickle.

A crafted SB3 zip carries, in its ``data`` entry, a pickle whose ``__reduce__`` creates a marker
directory; SB3's own loader runs it (the first test shows the payload is real). Every entry
point of himos-skills must refuse the file with its name and the entry, and the marker must
never appear. The shipped policies must still load and act exactly as before.
"""

from __future__ import annotations

import base64
import io
import json
import os
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.vec_env import DummyVecEnv
from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.envs.high_level import HighLevelEnv
from himos_skills.envs.local_search import LocalSearchEnv
from himos_skills.errors import HimosError, InputFileError
from himos_skills.evaluation.local_search import score_local_policy
from himos_skills.learning.adaptive_discount import AdaptiveMaskablePPO
from himos_skills.learning.checkpoint import DATA, ENTRY, OPTIMIZER, POLICY, CheckpointError, load_model, read_checkpoint, restore_training_state
from himos_skills.learning.config import LocalTrainConfig
from himos_skills.learning.encoders import SelectorExtractor
from himos_skills.learning.local_policy import DirectionAwarePolicy, DirectionAwarePPO, LearnedLocalPolicy, LocalExplorerExtractor
from himos_skills.learning.shipping import ship
from himos_skills.learning.train_local import LOCAL_EXPLORATION, checkpoint_name, train_local_exploration
from himos_skills.paths import POLICIES_DIR, TREES_DIR
from himos_skills.selectors.learned import LearnedSelector, available_devices
from himos_skills.skills.builtin import LocalExploration
from himos_skills.tree.loader import load_tree

MAP_SIZE = 36  # the smallest map the selector's CNN takes
TWO_ROOMS = str(Path(__file__).parent / "data" / "two_rooms.yaml")


class Payload:
    """What an attacker pickles: unpickling it calls os.mkdir(marker)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return os.mkdir, (str(self.marker),)


def _entries(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def _write_zip(path: Path, entries: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in entries.items():
            archive.writestr(name, content)
    return path


def pickled_data(source: Path, out: Path, marker: Path, key: str = "observation_space", keep_description: bool = False) -> Path:
    """``source`` with ``data[key]`` replaced by the payload as SB3 stores a pickle, and (as a
    zip from outside himos-skills would be) without our plain entry unless ``keep_description``."""
    entries = _entries(source)
    data = json.loads(entries[DATA])
    data[key] = {":type:": "<class 'gymnasium.spaces.dict.Dict'>", ":serialized:": base64.b64encode(pickle.dumps(Payload(marker))).decode()}
    entries[DATA] = json.dumps(data).encode()
    if not keep_description:
        del entries[ENTRY]
    return _write_zip(out, entries)


def pickled_tensors(source: Path, out: Path, marker: Path, entry: str = POLICY) -> Path:
    """``source`` with torch entry ``entry`` replaced by ``torch.save`` of the payload."""
    entries = _entries(source)
    buffer = io.BytesIO()
    th.save(Payload(marker), buffer)
    entries[entry] = buffer.getvalue()
    return _write_zip(out, entries)


@pytest.fixture(scope="module")
def selector_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An untrained selector saved as training saves one."""
    env = DummyVecEnv([lambda: HighLevelEnv(scenes=TWO_ROOMS, map_size=MAP_SIZE)])
    policy = {"features_extractor_class": SelectorExtractor, "features_extractor_kwargs": {"features_dim": 16}, "net_arch": {"pi": [8], "vf": [8]}}
    model = AdaptiveMaskablePPO("MultiInputPolicy", env, n_steps=8, batch_size=8, policy_kwargs=policy, seed=0, device="cpu")
    path = tmp_path_factory.mktemp("selector") / "selector.zip"
    model.save(path)
    env.close()
    return path


TINY_LOCAL = {"env": {"scenes": ["seen_01"], "max_steps": 8}, "ppo": {"n_steps": 8, "n_minibatches": 2, "n_epochs": 1}, "policy": {"net_arch": [8]}}


def _local_config(out: Path) -> LocalTrainConfig:
    return LocalTrainConfig.model_validate({**TINY_LOCAL, "total_timesteps": 16, "checkpoint_every": 8, "out": str(out)})


@pytest.fixture(scope="module")
def local_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An untrained local explorer saved as training saves one (the recipe's own model)."""
    config = _local_config(tmp_path_factory.mktemp("local") / "run")
    env = LOCAL_EXPLORATION.make_env(config, 0)
    model = LOCAL_EXPLORATION.fresh_model(config, env)
    path = Path(config.out).parent / "local.zip"
    model.save(path)
    env.close()
    return path


def tree_check_error(tree: Path) -> str:
    """``himos tree check TREE`` through the CLI: it must fail with a located error (main()
    prints it without a traceback and exits 2); returns the message."""
    result = CliRunner().invoke(app, ["tree", "check", str(tree)])
    assert result.exit_code != 0 and isinstance(result.exception, InputFileError), result.output
    return str(result.exception)


@pytest.fixture()
def marker(tmp_path: Path) -> Path:
    return tmp_path / "payload_ran"


def test_the_crafted_zip_is_real_sb3s_own_loader_runs_its_payload(selector_zip: Path, tmp_path: Path, marker: Path) -> None:
    from stable_baselines3.common.save_util import load_from_zip_file

    crafted = pickled_data(selector_zip, tmp_path / "crafted.zip", marker)
    assert not marker.exists()
    data, _, _ = load_from_zip_file(crafted, device="cpu")  # what AdaptiveMaskablePPO.load does first
    assert marker.is_dir() and data is not None and data["observation_space"] is None  # os.mkdir ran and returned None


def test_the_learned_backend_refuses_it_through_himos_tree_check(selector_zip: Path, tmp_path: Path, marker: Path) -> None:
    crafted = pickled_data(selector_zip, tmp_path / "crafted.zip", marker)
    tree = tmp_path / "mine.yaml"
    tree.write_text((TREES_DIR / "himos.yaml").read_text().replace("policies/himos_selector_dagger/policy.zip", str(crafted)))
    message = tree_check_error(tree)
    assert f"{tree}:15: key 'root.selector_node.config'" in message
    assert str(crafted) in message and "observation_space, action_space exist only as pickles in entry 'data'" in message
    with pytest.raises(InputFileError, match=r"key 'root.selector_node.config'"):
        load_tree(tree)
    assert not marker.exists()


def test_a_pickle_under_a_key_we_do_not_rebuild_is_refused_by_name(selector_zip: Path, tmp_path: Path, marker: Path) -> None:
    crafted = pickled_data(selector_zip, tmp_path / "crafted.zip", marker, key="n_epochs", keep_description=True)
    with pytest.raises(HimosError, match=rf"{crafted}: entry 'data' holds 'n_epochs' only as a pickle"):
        LearnedSelector(policy=str(crafted))
    assert not marker.exists()


def test_a_pickle_in_a_rebuilt_key_is_never_read(selector_zip: Path, tmp_path: Path, marker: Path) -> None:
    """Beside our plain entry, SB3's pickle of the space is ignored: the file loads from plain data."""
    crafted = pickled_data(selector_zip, tmp_path / "crafted.zip", marker, keep_description=True)
    assert LearnedSelector(policy=str(crafted)).observation.map_size == MAP_SIZE
    assert not marker.exists()


def test_a_pickled_policy_pth_is_refused(selector_zip: Path, local_zip: Path, tmp_path: Path, marker: Path) -> None:
    crafted = pickled_tensors(selector_zip, tmp_path / "crafted.zip", marker)
    with pytest.raises(HimosError, match=rf"{crafted}: entry 'policy.pth' is not plain tensors: torch.load\(weights_only=True\) refused it"):
        LearnedSelector(policy=str(crafted))
    local = pickled_tensors(local_zip, tmp_path / "local.zip", marker)
    with pytest.raises(HimosError, match=r"is not a local exploration checkpoint .*entry 'policy.pth' is not plain tensors"):
        LearnedLocalPolicy.load(local)
    assert not marker.exists()


def test_the_local_explorer_refuses_it_as_a_skill_and_in_eval_local(local_zip: Path, tmp_path: Path, marker: Path) -> None:
    crafted = pickled_data(local_zip, tmp_path / "crafted.zip", marker, key="policy_kwargs")
    with pytest.raises(HimosError, match=rf"'{crafted}' is not a local exploration checkpoint .*no '{ENTRY}' entry, so its .*policy_kwargs"):
        LocalExploration(policy=str(crafted))
    with pytest.raises(HimosError, match=r"is not a local exploration checkpoint"):
        score_local_policy(str(crafted), split="seen", episodes=1, max_steps=4, scenes=["seen_01"])
    tree = tmp_path / "mine.yaml"
    text = (TREES_DIR / "himos.yaml").read_text()
    assert "local_exploration: {skill: local_exploration, steps_eval: 20}" in text
    tree.write_text(text.replace("local_exploration: {skill: local_exploration, steps_eval: 20}", f"local_exploration: {{skill: local_exploration, steps_eval: 20, policy: {crafted}}}"))
    assert "is not a local exploration checkpoint" in tree_check_error(tree)
    assert not marker.exists()


def test_shipping_refuses_a_runs_crafted_checkpoint(local_zip: Path, tmp_path: Path, marker: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    pickled_data(local_zip, run / checkpoint_name(8), marker)
    (run / "latest").write_text(checkpoint_name(8) + "\n")
    (run / "card.json").write_text(json.dumps({"model": LOCAL_EXPLORATION.model, "algorithm": "himos_skills.learning.local_policy:DirectionAwarePPO"}))
    with pytest.raises(HimosError, match=rf"cannot ship {run / checkpoint_name(8)}: .*no '{ENTRY}' entry"):
        ship(run, tmp_path / "shipped")
    assert not marker.exists() and not (tmp_path / "shipped" / "policy.zip").exists()


def test_resume_refuses_a_crafted_latest_checkpoint(local_zip: Path, tmp_path: Path, marker: Path) -> None:
    config = _local_config(tmp_path / "run")
    out = Path(config.out)
    out.mkdir()
    pickled_tensors(local_zip, out / checkpoint_name(8), marker, entry=OPTIMIZER)  # weights fine, Adam state a pickle
    (out / "latest").write_text(checkpoint_name(8) + "\n")
    (out / "card.json").write_text(json.dumps({"config": config.identity(), "segments": []}))
    with pytest.raises(HimosError, match=rf"cannot resume {out}: .*entry 'policy.optimizer.pth' is not plain tensors"):
        train_local_exploration(config, resume=True, progress=False)
    assert not marker.exists()


def test_resume_restores_weights_adam_state_and_counters_into_the_configs_model(tmp_path: Path) -> None:
    config = _local_config(tmp_path / "run")
    env = LOCAL_EXPLORATION.make_env(config, 1)
    try:
        trained = LOCAL_EXPLORATION.fresh_model(config, env)
        loss = sum(p.square().sum() for p in trained.policy.parameters())  # one Adam step: moments to restore
        loss.backward()
        trained.policy.optimizer.step()
        trained.num_timesteps, trained._n_updates = 16, 2
        trained.save(tmp_path / "trained.zip")
        model = LOCAL_EXPLORATION.fresh_model(config, env)
        restore_training_state(model, tmp_path / "trained.zip")
        other = config.model_copy(update={"policy": config.policy.model_copy(update={"net_arch": [4]})})
        with pytest.raises(CheckpointError, match=r"key 'policy_kwargs' is .*the run's config builds"):
            restore_training_state(LOCAL_EXPLORATION.fresh_model(other, env), tmp_path / "trained.zip")
    finally:
        env.close()
    expected, got = trained.policy.state_dict(), model.policy.state_dict()
    assert expected.keys() == got.keys() and all(th.equal(expected[k], got[k]) for k in expected)
    adam, restored = trained.policy.optimizer.state_dict()["state"], model.policy.optimizer.state_dict()["state"]
    assert adam and adam.keys() == restored.keys()
    assert all(th.equal(adam[i]["exp_avg_sq"], restored[i]["exp_avg_sq"]) for i in adam)
    assert model.num_timesteps == 16 and model._n_updates == 2


def test_a_checkpoint_naming_a_class_we_do_not_know_is_refused(selector_zip: Path, tmp_path: Path) -> None:
    entries = _entries(selector_zip)
    description = json.loads(entries[ENTRY])
    description["policy_kwargs"]["features_extractor_class"] = {":class:": "Popen"}
    entries[ENTRY] = json.dumps(description).encode()
    crafted = _write_zip(tmp_path / "crafted.zip", entries)
    with pytest.raises(CheckpointError, match=r"'Popen' is not a class HIMOS checkpoints may name"):
        load_model(crafted, AdaptiveMaskablePPO)


def test_a_selector_is_not_loaded_as_a_local_explorer(selector_zip: Path) -> None:
    with pytest.raises(HimosError, match=r"holds a AdaptiveMaskablePPO checkpoint; expected a DirectionAwarePPO one"):
        LearnedLocalPolicy.load(selector_zip)


SHIPPED = sorted(POLICIES_DIR.glob("*/policy.zip"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.parent.name for p in SHIPPED])
def test_every_shipped_checkpoint_reads_without_a_pickle(path: Path) -> None:
    checkpoint = read_checkpoint(path)
    assert checkpoint.description["algorithm"] in ("AdaptiveMaskablePPO", "DirectionAwarePPO")


def test_the_main_selector_acts_as_it_did_under_sb3s_loader() -> None:
    """Deterministic actions on six observations sampled from its space (seed 123), recorded with
    AdaptiveMaskablePPO.load before the safe loader replaced it."""
    model = load_model(POLICIES_DIR / "himos_selector_dagger" / "policy.zip", AdaptiveMaskablePPO)
    space = model.observation_space
    space.seed(123)
    actions = []
    for i in range(6):
        obs = space.sample()
        mask = np.random.default_rng(i).random(12) < 0.6
        mask[0] = True
        actions.append(int(model.predict(obs, action_masks=mask, deterministic=True)[0]))
    assert actions == [3, 9, 8, 7, 9, 8]


def test_the_shipped_local_explorer_acts_as_it_did_under_sb3s_loader() -> None:
    policy = LearnedLocalPolicy.load(POLICIES_DIR / "local_exploration" / "policy.zip")
    assert isinstance(policy.model.policy, DirectionAwarePolicy)
    assert isinstance(policy.model.policy.features_extractor, LocalExplorerExtractor)
    space = policy.model.observation_space
    space.seed(123)
    action = policy.predict(space.sample())
    # recorded with DirectionAwarePPO.load; the same to a few float32 ulps (an AMD EPYC machine
    # gave 0bc60f3f9d2cc23e where the one that recorded it gave these bytes: torch's kernels
    # round differently per CPU), far closer than another model's action would be
    recorded = np.frombuffer(bytes.fromhex("0cc60f3f9b2cc23e"), dtype=action.dtype)
    np.testing.assert_allclose(action, recorded, rtol=1e-5, atol=1e-6)


def test_a_device_this_machine_lacks_is_a_load_error_naming_the_key(selector_zip: Path, tmp_path: Path) -> None:
    available = available_devices()
    if "cuda:7" in available:  # pragma: no cover - a machine with eight GPUs
        pytest.skip("this machine has a cuda:7")
    with pytest.raises(HimosError, match=rf"'device': .*device 'cuda:7' is not available on this machine; available: auto, {', '.join(available)}"):
        LearnedSelector(policy=str(selector_zip), device="cuda:7")
    tree = tmp_path / "mine.yaml"
    text = (TREES_DIR / "himos.yaml").read_text()
    tree.write_text(text.replace("{policy: policies/himos_selector_dagger/policy.zip}", f"{{policy: {selector_zip}, device: 'cuda:7'}}"))
    message = tree_check_error(tree)
    assert f"{tree}:15: key 'root.selector_node.config.device'" in message and f"available: auto, {', '.join(available)}" in message
    for device in ("cpu", "auto"):
        assert LearnedSelector(policy=str(selector_zip), device=device).model.device.type in ("cpu", "cuda")
