"""Scoring a local exploration policy alone: seeded, repeatable, and on the CLI."""

from __future__ import annotations

import json

import pytest
from pathlib import Path

from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.evaluation.local_search import LocalSearchScore, paired_difference, score_local_policy

REACTIVE = "himos_skills.skills.policies.reactive_explorer:ReactiveExplorer"
EXPERT = "himos_skills.learning.privileged_expert:PrivilegedExpert"


def test_scores_are_repeatable_and_in_range() -> None:
    first = score_local_policy(REACTIVE, split="unseen", episodes=2, max_steps=30)
    again = score_local_policy(REACTIVE, split="unseen", episodes=2, max_steps=30)
    assert first == again
    assert 0.0 <= first.targets_found <= 1.0 and 0.0 <= first.success <= 1.0
    assert first.mapped_m2_per_100_steps > 0  # the explorer maps new floor as it moves


def test_the_cli_prints_a_table_and_writes_json(tmp_path: Path) -> None:
    out = tmp_path / "scores.json"
    result = CliRunner().invoke(app, ["eval-local", REACTIVE, EXPERT, "--episodes", "2", "--steps", "10", "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert "| policy |" in result.output and REACTIVE in result.output
    assert "Paired against" in result.output
    document = json.loads(out.read_text())
    assert document["scores"][0]["episodes"] == 2 and len(document["scores"][0]["per_episode"]) == 2
    assert document["paired"][0]["baseline"] == REACTIVE


def test_the_privileged_expert_is_scored_on_the_same_episodes() -> None:
    """The DAgger teacher reads the episode, not the observation; it is scored like any policy."""
    reactive = score_local_policy(REACTIVE, split="unseen", episodes=2, max_steps=40)
    expert = score_local_policy(EXPERT, split="unseen", episodes=2, max_steps=40)
    assert [r["scene"] for r in expert.per_episode] == [r["scene"] for r in reactive.per_episode]
    assert [r["targets"] for r in expert.per_episode] == [r["targets"] for r in reactive.per_episode]
    assert expert.collisions_per_100_steps == 0.0  # it checks each command against the world first


def test_a_paired_difference_is_per_episode() -> None:
    def score(name: str, found: list[int], collisions: list[int]) -> LocalSearchScore:
        records = [{"found": f, "targets": 3, "steps": 100, "collisions": c, "mapped_m2": 1.0} for f, c in zip(found, collisions)]
        return LocalSearchScore(name, "unseen", len(records), 100, 0.0, 0.0, 0.0, 0.0, records)

    difference = paired_difference(score("a", [2, 1, 3], [0, 1, 2]), score("b", [1, 1, 1], [5, 5, 5]))
    assert difference.found_per_episode[0] == 1.0
    assert difference.found_per_episode[1] == pytest.approx((1 / 3) ** 0.5)  # differences 1, 0, 2: sd 1 over sqrt(3)
    assert difference.collisions_per_100_steps[0] == -4.0
    with pytest.raises(ValueError):
        paired_difference(score("a", [1], [0]), score("b", [1, 2], [0, 0]))
