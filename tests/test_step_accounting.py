"""Step accounting: ``strict`` counts every control tick, ``paper`` counts as the authors' evaluation.

Under ``paper`` an interaction's ticks (arm motion, push or pull, magic opening) are
interaction time, not steps, and a driven navigation costs the waypoints it reaches. Both
accountings run the very same ticks: only what counts against the 1000 steps differs, and
every episode record and table says which one was used.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import make_context

from himos_skills.errors import HimosError, InputFileError
from himos_skills.evaluation.episode import EpisodeSpec, resolve_scene, run_episode
from himos_skills.evaluation.protocol import EvaluationPlan
from himos_skills.evaluation.summary import markdown_table, summarize
from himos_skills.sim.episode import ContainerPlacement, TargetPlacement
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.builtin import NavigateToInstance, OpenInstance
from himos_skills.skills.outcome import RewardComponent
from himos_skills.tree.loader import load_tree

REPO = Path(__file__).resolve().parents[1]
GREEDY = REPO / "trees" / "greedy.yaml"


def counting(ctx, accounting: str):
    ctx.task.config = dataclasses.replace(ctx.task.config, accounting=accounting)
    return ctx


def slot_of(ctx, kind: SemanticClass) -> int:
    return next(m.slot for m in ctx.registry.mapped(kind))


@pytest.mark.parametrize("accounting", ["strict", "paper"])
def test_a_driven_path_costs_its_ticks_or_its_waypoints(two_rooms_world, accounting: str) -> None:
    world = two_rooms_world
    ctx = counting(make_context(world, targets=[TargetPlacement("plant", 6.5, 2.0)], start=(2.6, 2.0, 0.0)), accounting)
    world.set_open(world.doors[0])
    ctx.traversability.invalidate()
    ctx.wait()
    outcome = NavigateToInstance(mode="drive").run(ctx, slot=slot_of(ctx, SemanticClass.TARGET))
    assert outcome.succeeded, outcome.message
    waypoints = round(outcome.rewards[RewardComponent.WAYPOINT] / -0.05)
    assert waypoints >= 5
    assert ctx.task.drive_ticks >= 2 * waypoints  # the controller needs several ticks per 0.5 m
    if accounting == "strict":
        assert outcome.duration == outcome.ticks
    else:  # each waypoint one step, plus the turn to look at the plant on arrival
        assert waypoints <= outcome.duration <= waypoints + 1 < outcome.ticks


@pytest.mark.parametrize("accounting", ["strict", "paper"])
def test_a_magic_opening_is_interaction_time(two_rooms_world, accounting: str) -> None:
    ctx = counting(make_context(two_rooms_world, start=(2.6, 2.0, 0.0)), accounting)
    outcome = OpenInstance(failure_probability=0.0, steps=8).run(ctx, slot=slot_of(ctx, SemanticClass.DOOR))
    assert outcome.succeeded, outcome.message
    assert ctx.task.interaction_ticks == 8
    assert outcome.duration == (outcome.ticks if accounting == "strict" else outcome.ticks - 8)


@pytest.mark.parametrize("accounting", ["strict", "paper"])
def test_the_camera_is_integrated_at_steps_and_once_when_an_interaction_ends(two_rooms_world, monkeypatch, accounting: str) -> None:
    ctx = counting(make_context(two_rooms_world, start=(2.6, 2.0, 0.0)), accounting)
    door = two_rooms_world.doors[0]
    seen_at: list[float] = []  # the door's opening at every frame the map integrates
    render = two_rooms_world.render
    monkeypatch.setattr(two_rooms_world, "render", lambda: (seen_at.append(door.joint_position), render())[1])
    outcome = OpenInstance(failure_probability=0.0, steps=8).run(ctx, slot=slot_of(ctx, SemanticClass.DOOR))
    assert outcome.succeeded, outcome.message
    if accounting == "strict":  # every tick is a step and is seen
        assert len(seen_at) == outcome.ticks
    else:  # the 8 ticks of the opening are not steps: one frame after them instead of 8
        assert len(seen_at) == outcome.ticks - 8 + 1
    assert seen_at[-1] == pytest.approx(door.joint_position)  # what the next decision reads shows the door open


def test_a_physical_opening_under_paper_accounting_costs_no_steps(two_rooms_world) -> None:
    drawer = ContainerPlacement("drawer", 2.0, 0.31, np.pi / 2)
    ctx = counting(make_context(two_rooms_world, containers=[drawer], start=(2.0, 1.6, -np.pi / 2)), "paper")
    outcome = OpenInstance(opening="physical", failure_probability=0.0).run(ctx, slot=slot_of(ctx, SemanticClass.CONTAINER))
    assert outcome.succeeded, outcome.message
    assert outcome.ticks > 20  # the arm really moved: pre-grasp, approach, pull, retract
    assert outcome.duration <= 1  # at most the turn to face the drawer
    assert ctx.task.interaction_ticks == outcome.ticks - outcome.duration


def test_an_episode_record_says_how_it_counted(tmp_path: Path) -> None:
    spec = EpisodeSpec.of(str(GREEDY), resolve_scene("seen_02"), 1, 1, seed=0, accounting="paper")  # 54 steps (seen_01's first: 404)
    result = run_episode(spec, tree=load_tree(GREEDY))
    assert result.accounting == "paper"
    assert result.ticks is not None and result.ticks >= result.steps
    assert result.ticks - result.interaction_ticks <= result.steps  # teleported navigation: a tick is a step
    assert sum(s["steps"] for s in result.skills.values()) == result.steps  # every step belongs to a call
    assert sum(s["ticks"] for s in result.skills.values()) == result.ticks


def test_the_tree_file_chooses_the_accounting_and_a_bad_one_is_named(tmp_path: Path) -> None:
    path = tmp_path / "greedy_paper.yaml"
    path.write_text(GREEDY.read_text() + "accounting: paper\n")
    assert load_tree(path).accounting == "paper"
    assert load_tree(GREEDY).accounting == "strict"
    assert EvaluationPlan(str(path), splits=("seen",), ks=(1,), episodes=1, seeds=(0,), scenes=("seen_01",)).specs()[0].accounting == "paper"
    bad = tmp_path / "bad.yaml"
    bad.write_text(GREEDY.read_text() + "accounting: fast\n")
    with pytest.raises(InputFileError, match=r"accounting.*(strict|paper)"):
        load_tree(bad)
    with pytest.raises(HimosError, match="accounting must be one of strict, paper"):
        EvaluationPlan(str(GREEDY), accounting="fast")


def test_a_plan_with_another_accounting_is_not_resumed() -> None:
    plan = dict(splits=("seen",), ks=(1,), episodes=1, seeds=(0,), scenes=("seen_01",))
    strict = EvaluationPlan(str(GREEDY), **plan).to_json()
    paper = EvaluationPlan(str(GREEDY), **plan, accounting="paper").to_json()
    assert strict["accounting"] == "strict" and paper["accounting"] == "paper"
    assert any("accounting: strict -> paper" in d for d in EvaluationPlan.differences(strict, paper))
    older = {k: v for k, v in strict.items() if k != "accounting"}  # a folder from before the accountings
    assert EvaluationPlan.differences(older, strict) == []


def _record(key: str, accounting: str | None) -> dict:
    record = {
        "key": key, "split": "unseen", "scene": "unseen_01", "num_objects": 1, "episode": 0, "seed": 0, "robot": "tiago",
        "success": True, "spl": 0.5, "steps": 100, "path_length": 10.0, "shortest_path": 5.0, "collisions": 0, "found": 1,
        "stalled": False, "wall_time": 1.0, "skills": {},
    }  # fmt: skip
    if accounting is not None:
        record["accounting"] = accounting
    return record


def test_the_table_names_the_accounting_and_a_cell_never_mixes_two() -> None:
    paper = summarize([_record("a", "paper")], "greedy_physical")
    strict = summarize([_record("a", None)], "greedy")  # a record from before the accountings
    assert (paper.accounting, strict.accounting) == ("paper", "strict")
    assert "Steps counted (docs/task.md): greedy_physical: paper; greedy: strict." in markdown_table({"greedy_physical": paper, "greedy": strict})
    with pytest.raises(HimosError, match="mix step accountings"):
        summarize([_record("a", "paper"), _record("b", "strict")], "greedy")
    assert json.loads(json.dumps(paper.to_json()))["accounting"] == "paper"
