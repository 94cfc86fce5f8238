"""Named evaluation protocols: ``--protocol paper`` is the paper's Table I, ``quick`` a part of
it, and every table says which protocol its episodes make up."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from himos_skills.cli.evaluate import build_plan
from himos_skills.cli.main import app
from himos_skills.errors import HimosError
from himos_skills.evaluation.protocols import PROTOCOLS, episode_key, protocol_of
from himos_skills.evaluation.summary import markdown_table, summarize

REPO = Path(__file__).resolve().parents[1]
GREEDY = REPO / "trees" / "greedy.yaml"


def records_of(keys: list[str]) -> list[dict]:
    out = []
    for key in keys:
        split, scene, k, episode, seed = key.split("/")
        out.append({
            "key": key, "split": split, "scene": scene, "num_objects": int(k[1:]), "episode": int(episode[1:]), "seed": int(seed[1:]),
            "robot": "tiago", "success": True, "spl": 0.5, "steps": 100, "path_length": 5.0, "shortest_path": 4.0, "collisions": 0,
            "found": int(k[1:]), "stalled": False, "wall_time": 1.0, "skills": {},
        })
    return out


def test_the_paper_protocol_is_table_one_with_the_authors_seeds() -> None:
    paper = PROTOCOLS["paper"]
    assert (paper.splits, paper.ks, paper.episodes, paper.seeds) == (("seen", "unseen"), (1, 2, 3, 4, 5, 6), 25, (22, 42, 64))
    assert len(paper.keys) == 6750  # 15 apartments x 6 k x 25 episodes x 3 seeds
    assert len(PROTOCOLS["quick"].keys) == 126 and PROTOCOLS["quick"].keys < paper.keys  # a quick run pairs with a paper run


def test_himos_eval_builds_the_named_protocol_and_an_option_replaces_one_part_of_it() -> None:
    plan = build_plan(GREEDY)
    assert {spec.key for spec in plan.specs()} == PROTOCOLS["paper"].keys
    quick = build_plan(GREEDY, "quick")
    assert {spec.key for spec in quick.specs()} == PROTOCOLS["quick"].keys
    robot = build_plan(GREEDY, "quick", seeds="0", robot="tiago_pro")
    assert robot.seeds == (0,) and robot.splits == ("unseen",) and robot.episodes == 1 and robot.robot == "tiago_pro"
    with pytest.raises(HimosError, match="--protocol: one of paper, quick .got 'full'"):
        build_plan(GREEDY, "full")


def test_a_bad_protocol_name_is_refused_before_anything_runs(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["eval", str(GREEDY), "--protocol", "papr", "--out", str(tmp_path / "out")])
    assert result.exit_code != 0 and "one of paper, quick" in (result.output + str(result.exception))
    assert not (tmp_path / "out").exists()


def test_a_table_names_the_protocol_its_episodes_make_up() -> None:
    quick = sorted(PROTOCOLS["quick"].keys)
    assert protocol_of(records_of(quick)) == "quick"
    assert protocol_of(records_of(quick[:60])) == "quick (60 of 126 episodes)"
    assert protocol_of(records_of([episode_key("unseen", "unseen_01", 1, 3, 22)])) == "paper (1 of 6750 episodes)"
    custom = protocol_of(records_of([episode_key("unseen", "unseen_01", k, 0, s) for k in (1, 2) for s in (0, 1)]))
    assert custom == "custom: unseen; k = 1, 2; 1 episode per apartment and k; seeds 0, 1"
    table = markdown_table({"greedy": summarize(records_of(quick), "greedy")})
    assert "Protocol (docs/evaluation.md): greedy: quick." in table
