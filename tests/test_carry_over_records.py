"""benchmarks/carry_over_records.py: an evaluation folder carried over a sampler change."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

from himos_skills.evaluation.episode import EpisodeResult, episode_layout
from himos_skills.evaluation.protocol import PLAN_FILE, EvaluationPlan
from himos_skills.evaluation.summary import EPISODES_FILE, read_episodes
from himos_skills.sim.apartment import apartment_path, load_apartment
from himos_skills.sim.episode import LAYOUT_VERSION
from himos_skills.sim.objects import object_catalog
from himos_skills.sim.robots import robot_spec

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "benchmarks" / "carry_over_records.py"
spec = importlib.util.spec_from_file_location("carry_over_records", SCRIPT)
assert spec is not None and spec.loader is not None
carry_over_records = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = carry_over_records
spec.loader.exec_module(carry_over_records)


def _record(k: int, shortest_path: float) -> dict:
    return EpisodeResult(
        key=f"seen/seen_01/k{k}/e0/s1", split="seen", scene="seen_01", num_objects=k, episode=0, seed=1, robot="tiago",
        success=True, spl=0.5, steps=100, path_length=10.0, shortest_path=shortest_path, collisions=0, found=k, stalled=False, wall_time=1.0,
    ).to_json()  # fmt: skip


def test_only_records_whose_layout_is_unchanged_are_carried_and_the_plan_resumes(tmp_path: Path) -> None:
    plan = EvaluationPlan(str(REPO / "trees" / "greedy.yaml"), splits=("seen",), ks=(1, 2), episodes=1, seeds=(1,), scenes=("seen_01",))
    old = tmp_path / "old"
    old.mkdir()
    (old / PLAN_FILE).write_text(json.dumps({**plan.to_json(), "layouts": LAYOUT_VERSION - 1}))
    robot = robot_spec("tiago")
    layout = episode_layout(load_apartment(apartment_path("seen_01")), object_catalog().with_approach(robot.approach.containers), robot.base_radius, 1, 0, 1)
    # k = 1 as the current sampler draws it; k = 2 as if an older one had drawn another layout
    (old / EPISODES_FILE).write_text(json.dumps(_record(1, layout.shortest_path)) + "\n" + json.dumps(_record(2, 1.0)) + "\n")
    result = carry_over_records.carry_over(old, tmp_path / "new")
    assert result.carried == 1 and result.redrawn == ["seen/seen_01/k2/e0/s1"]
    assert [r["key"] for r in read_episodes(tmp_path / "new" / EPISODES_FILE).records] == ["seen/seen_01/k1/e0/s1"]
    saved = json.loads((tmp_path / "new" / PLAN_FILE).read_text())
    assert EvaluationPlan.differences(saved, plan.to_json()) == []  # himos eval resumes it


def test_records_where_a_skill_failed_in_the_named_way_are_left_to_run_again(tmp_path: Path) -> None:
    plan = EvaluationPlan(str(REPO / "trees" / "greedy.yaml"), splits=("seen",), ks=(1,), episodes=1, seeds=(1,), scenes=("seen_01",))
    old = tmp_path / "old"
    old.mkdir()
    (old / PLAN_FILE).write_text(json.dumps(plan.to_json()))
    record = _record(1, 1.0)
    record["skills"] = {"navigate_to_instance": {"calls": 3, "successes": 0, "steps": 9, "path_length": 2.0, "reward": -0.3, "failures": {"execution": 3}}}
    (old / EPISODES_FILE).write_text(json.dumps(record) + "\n")
    result = carry_over_records.carry_over(old, tmp_path / "new", [("navigate_to_instance", "execution")])
    assert result.carried == 0 and result.redrawn == ["seen/seen_01/k1/e0/s1"]
