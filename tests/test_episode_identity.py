"""Which episode an apartment gives: seeded from its content, named by its declared name and split.

The same file at three paths, or reformatted, is the same apartment and gives the same
episodes; a changed file gives other ones. A file of one's own is evaluated in the split
it declares, and a copy of a shipped apartment is that apartment.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

from himos_skills.cli.evaluate import build_plan
from himos_skills.errors import HimosError
from himos_skills.evaluation.episode import EpisodeSpec, episode_layout_seed, resolve_scene
from himos_skills.evaluation.protocol import EvaluationPlan
from himos_skills.paths import APARTMENTS_DIR, TREES_DIR
from himos_skills.sim.apartment import load_apartment

GREEDY = TREES_DIR / "greedy.yaml"
runner = CliRunner()


def home(path: Path, name: str = "my_home", split: str = "unseen", change: Any = None, source: str = "seen_01") -> Path:
    """A shipped apartment saved as a file of one's own, renamed, in another split."""
    data = yaml.safe_load((APARTMENTS_DIR / f"{source}.yaml").read_text())
    data["name"], data["split"] = name, split
    if change is not None:
        change(data)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_the_same_file_at_three_paths_gives_the_same_episodes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    first = home(tmp_path / "a" / "my_home.yaml")
    second = tmp_path / "b" / "copy.yaml"
    second.parent.mkdir()
    shutil.copy(first, second)
    monkeypatch.chdir(tmp_path / "b")
    scenes = [resolve_scene(str(first)), resolve_scene("copy.yaml"), resolve_scene("../a/my_home.yaml")]
    assert len({s.digest for s in scenes}) == 1 and {s.name for s in scenes} == {"my_home"}
    specs = [EpisodeSpec.of("t", s, 3, 2, 1) for s in scenes]
    assert len({s.key for s in specs}) == 1 and specs[0].key == "unseen/my_home/k3/e2/s1"  # readable, path-free
    assert len({s.layout_seed for s in specs}) == 1


def test_comments_key_order_and_number_format_do_not_change_the_episodes(tmp_path: Path) -> None:
    original = home(tmp_path / "original.yaml")
    data = yaml.safe_load(original.read_text())
    corner = data["rooms"][0]["min"]
    data["rooms"][0]["min"] = [int(v) if float(v).is_integer() else v for v in corner]  # 0 and 0.0 are one coordinate
    reformatted = tmp_path / "reformatted.yaml"
    reformatted.write_text("# my own apartment, reformatted\n" + yaml.safe_dump(data, sort_keys=True, default_flow_style=False))
    assert resolve_scene(str(original)).digest == resolve_scene(str(reformatted)).digest


def test_a_changed_apartment_gives_other_episodes(tmp_path: Path) -> None:
    def move_the_first_wall(data: dict[str, Any]) -> None:
        data["walls"][0]["end"][0] = float(data["walls"][0]["end"][0]) + 0.01

    same, changed = resolve_scene(str(home(tmp_path / "same.yaml"))), resolve_scene(str(home(tmp_path / "changed.yaml", change=move_the_first_wall)))
    assert same.digest != changed.digest
    assert episode_layout_seed(same.digest, 1, 0, 0) != episode_layout_seed(changed.digest, 1, 0, 0)


def test_a_copy_of_a_shipped_apartment_is_that_apartment(tmp_path: Path) -> None:
    copy = tmp_path / "elsewhere" / "whatever.yaml"
    copy.parent.mkdir()
    shutil.copy(APARTMENTS_DIR / "seen_03.yaml", copy)
    scene = resolve_scene(str(copy))
    assert (scene.name, scene.split, scene.source) == ("seen_03", "seen", None)
    assert scene == resolve_scene("seen_03") == resolve_scene(str(APARTMENTS_DIR / "seen_03.yaml"))
    assert scene.digest == load_apartment(APARTMENTS_DIR / "seen_03.yaml").digest


def test_an_apartment_file_is_planned_in_the_split_it_declares(tmp_path: Path) -> None:
    path = str(home(tmp_path / "not_a_split_prefix.yaml", split="unseen"))
    assert build_plan(GREEDY, scenes=path).splits == ("unseen",)  # himos eval --scenes FILE without --split
    plan = EvaluationPlan(str(GREEDY), splits=("unseen",), ks=(1,), episodes=2, seeds=(0,), scenes=(path, "unseen_02"))
    assert [s.key for s in plan.specs()] == ["unseen/my_home/k1/e0/s0", "unseen/my_home/k1/e1/s0", "unseen/unseen_02/k1/e0/s0", "unseen/unseen_02/k1/e1/s0"]
    assert plan.specs()[0].source == str(Path(path).resolve())
    assert plan.to_json()["scenes"] == {"unseen": ["my_home", "unseen_02"]}
    with pytest.raises(HimosError, match=r"not_a_split_prefix\.yaml \(split unseen\) belong to no evaluated split \(seen\)"):
        EvaluationPlan(str(GREEDY), splits=("seen",), ks=(1,), episodes=1, seeds=(0,), scenes=(path,))


def test_two_apartments_of_one_name_are_refused(tmp_path: Path) -> None:
    a = str(home(tmp_path / "a.yaml"))
    b = str(home(tmp_path / "b.yaml", source="seen_02"))
    with pytest.raises(HimosError, match=r"several scenes share one: 'my_home' \(.*a\.yaml, .*b\.yaml\)"):
        EvaluationPlan(str(GREEDY), splits=("unseen",), ks=(1,), episodes=1, seeds=(0,), scenes=(a, b))


def test_the_plan_pins_the_apartments_content(tmp_path: Path) -> None:
    path = home(tmp_path / "mine.yaml")
    plan = EvaluationPlan(str(GREEDY), splits=("unseen",), ks=(1,), episodes=1, seeds=(0,), scenes=(str(path),))
    saved = plan.to_json()
    home(path, change=lambda data: data.update(wall_height=2.5))
    assert EvaluationPlan.differences(saved, plan.to_json()) == []  # a plan reads its files once
    again = EvaluationPlan(str(GREEDY), splits=("unseen",), ks=(1,), episodes=1, seeds=(0,), scenes=(str(path),))
    assert EvaluationPlan.differences(saved, again.to_json()) == ["apartments: the content of my_home changed since the folder was started"]


def test_himos_eval_runs_a_file_of_ones_own_and_its_table_shows_its_split(tmp_path: Path) -> None:
    from himos_skills.cli.main import app

    path = home(tmp_path / "homes" / "flat.yaml", name="flat", split="validation")
    out = tmp_path / "eval"
    result = runner.invoke(app, ["eval", str(GREEDY), "--scenes", str(path), "--objects", "1", "--episodes", "1", "--seeds", "0", "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "Validation 1-obj" in result.output and "Seen 1-obj" not in result.output
    (record,) = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert (record["key"], record["split"], record["scene"]) == ("validation/flat/k1/e0/s0", "validation", "flat")
    assert json.loads((out / "plan.json").read_text())["splits"] == ["validation"]
