"""The evaluation protocol: planned episodes, resumable JSONL, plan pinning, workers and Ray.

Episodes are deterministic, so a resumed or parallel run must give exactly the lines an
uninterrupted single-process run gives (wall time aside). The plan is kept tiny (seen_01,
k = 1 and 2, one episode, one seed) because each episode runs the full simulator.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from himos_skills.errors import HimosError
from himos_skills.evaluation.protocol import PLAN_FILE, EvaluationPlan, evaluate, scene_split
from himos_skills.evaluation.summary import EPISODES_FILE, read_episodes

REPO = Path(__file__).resolve().parents[1]
GREEDY = REPO / "trees" / "greedy.yaml"
TINY = dict(splits=("seen",), ks=(1, 2), episodes=1, seeds=(1,), scenes=("seen_01",))
runner = CliRunner()


def tiny_plan(**changes: Any) -> EvaluationPlan:
    return EvaluationPlan(str(GREEDY), **{**TINY, **changes})


def comparable(records: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Lines by key without the wall time (the only field that may differ between runs)."""
    return {r["key"]: {k: v for k, v in r.items() if k != "wall_time"} for r in records}


def lines(folder: Path) -> list[dict[str, Any]]:
    records, truncated = read_episodes(folder / EPISODES_FILE)
    assert not truncated
    return records


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One uninterrupted single-process run of the tiny plan."""
    out = tmp_path_factory.mktemp("reference")
    evaluate(tiny_plan(), out, workers=1, progress=False)
    return out


def test_plan_names_every_episode_once() -> None:
    plan = EvaluationPlan(str(GREEDY), splits=("seen", "unseen"), ks=(1, 3), episodes=2, seeds=(0, 1))
    specs = plan.specs()
    scenes = len(plan.scenes_of("seen")) + len(plan.scenes_of("unseen"))
    assert len(specs) == scenes * 2 * 2 * 2
    assert len({s.key for s in specs}) == len(specs)
    assert all(scene_split(s.scene) == s.split for s in specs)
    assert EvaluationPlan(str(GREEDY)).episodes == 25 and EvaluationPlan(str(GREEDY)).seeds == (0, 1, 2)


def test_the_validation_split_is_planned_only_when_asked_for() -> None:
    assert EvaluationPlan(str(GREEDY)).splits == ("seen", "unseen")  # the paper's protocol by default
    plan = EvaluationPlan(str(GREEDY), splits=("validation",), ks=(1,), episodes=1, seeds=(0,))
    assert [s.scene for s in plan.specs()] == [f"validation_{i:02d}" for i in range(1, 8)]
    assert {scene_split(s.scene) for s in plan.specs()} == {"validation"}


@pytest.mark.parametrize(
    "changes, words",
    [({"ks": (7,)}, "k must be in 1..6"), ({"splits": ("train",)}, "splits must be"), ({"scenes": ("unseen_01",)}, "unseen_01"), ({"episodes": 0}, "at least 1")],
)
def test_bad_plans_are_refused(changes: dict[str, Any], words: str) -> None:
    with pytest.raises(HimosError, match=words):
        tiny_plan(**changes)


def test_run_writes_exactly_the_planned_keys_and_a_matching_summary(reference: Path) -> None:
    records = lines(reference)
    assert sorted(r["key"] for r in records) == sorted(s.key for s in tiny_plan().specs())
    summary = json.loads((reference / "summary.json").read_text())
    for k in (1, 2):
        (record,) = [r for r in records if r["num_objects"] == k]
        cell = summary["splits"]["seen"][str(k)]
        assert cell["episodes"] == 1
        assert cell["success"] == float(record["success"]) and cell["spl"] == pytest.approx(record["spl"])
    assert summary["splits"]["seen"]["avg"]["spl"] == pytest.approx(sum(r["spl"] for r in records) / 2)
    assert set(summary["skills"]) == {name for r in records for name in r["skills"]}
    assert (reference / "table.md").read_text().startswith("|")
    assert (reference / "plot.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((reference / PLAN_FILE).read_text())["tree_sha256"]


def test_resume_after_a_kill_runs_each_episode_once_with_the_same_results(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "killed"
    shutil.copytree(reference, out)
    first, second = (reference / EPISODES_FILE).read_bytes().splitlines(keepends=True)[:2]
    (out / EPISODES_FILE).write_bytes(first + second[: len(second) // 2])  # killed while writing line 2
    evaluate(tiny_plan(), out, workers=1, progress=False)
    resumed = lines(out)
    assert len(resumed) == len({r["key"] for r in resumed}) == 2
    assert comparable(resumed) == comparable(lines(reference))
    evaluate(tiny_plan(), out, workers=1, progress=False)  # complete: nothing runs, nothing is added
    assert len(lines(out)) == 2


def test_resuming_into_a_folder_of_another_plan_names_the_difference(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "other"
    shutil.copytree(reference, out)
    with pytest.raises(HimosError, match=r"episodes: 1 -> 2"):
        evaluate(tiny_plan(episodes=2), out, progress=False)
    other_tree = tmp_path / "greedy.yaml"
    other_tree.write_text(GREEDY.read_text() + "\n# edited\n")
    with pytest.raises(HimosError, match="content of .* changed"):
        evaluate(EvaluationPlan(str(other_tree), **TINY), out, progress=False)


def test_a_corrupt_line_that_is_not_the_last_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / EPISODES_FILE
    path.write_text('{"key": "a"}\n{"key": \n{"key": "b"}\n')
    with pytest.raises(HimosError, match=":2:"):
        read_episodes(path)


def test_two_workers_give_the_same_lines_as_one(reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "parallel"
    evaluate(tiny_plan(), out, workers=2, progress=False)
    assert comparable(lines(out)) == comparable(lines(reference))


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray is an optional dependency and is not installed (pip install ray==2.60.0)")
def test_ray_backend_gives_the_same_lines(reference: Path, tmp_path: Path) -> None:
    import ray

    out = tmp_path / "ray"
    try:
        evaluate(tiny_plan(), out, workers=2, backend="ray", progress=False)
    finally:
        ray.shutdown()
    assert comparable(lines(out)) == comparable(lines(reference))


@pytest.mark.skipif(importlib.util.find_spec("ray") is not None, reason="ray is installed")
def test_ray_backend_without_ray_says_how_to_install_it(tmp_path: Path) -> None:
    with pytest.raises(HimosError, match=r"pip install ray==2\.60\.0"):
        evaluate(tiny_plan(), tmp_path / "ray", backend="ray", progress=False)
    assert not (tmp_path / "ray").exists()


def test_cli_eval_and_eval_table(reference: Path, tmp_path: Path) -> None:
    from himos_skills.cli.main import app

    out = tmp_path / "cli"
    args = ["eval", str(GREEDY), "--out", str(out), "--split", "seen", "--objects", "1", "--episodes", "1", "--seeds", "1", "--scenes", "seen_01", "--quiet"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "Seen Avg 1-6" in result.output and "Episodes per cell" in result.output
    assert comparable(lines(out)) == {k: v for k, v in comparable(lines(reference)).items() if "/k1/" in k}
    table = tmp_path / "table.md"
    result = runner.invoke(app, ["eval-table", str(reference), str(out), "--out", str(table)])
    assert result.exit_code == 0, result.output
    rows = [line for line in table.read_text().splitlines() if line.startswith("| ") and "greedy" in line]
    assert len(rows) == 4  # two trees (folders) x Success and SPL
