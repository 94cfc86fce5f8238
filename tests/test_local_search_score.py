"""Scoring a local exploration policy alone: seeded, repeatable, and on the CLI."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from himos_skills.cli.main import app
from himos_skills.evaluation.local_search import score_local_policy

REACTIVE = "himos_skills.skills.policies.reactive_explorer:ReactiveExplorer"


def test_scores_are_repeatable_and_in_range() -> None:
    first = score_local_policy(REACTIVE, split="unseen", episodes=2, max_steps=30)
    again = score_local_policy(REACTIVE, split="unseen", episodes=2, max_steps=30)
    assert first == again
    assert 0.0 <= first.targets_found <= 1.0 and 0.0 <= first.success <= 1.0
    assert first.mapped_m2_per_100_steps > 0  # the explorer maps new floor as it moves


def test_the_cli_prints_a_table_and_writes_json(tmp_path: Path) -> None:
    out = tmp_path / "scores.json"
    result = CliRunner().invoke(app, ["eval-local", REACTIVE, "--episodes", "1", "--steps", "10", "--json", str(out)])
    assert result.exit_code == 0, result.output
    assert "| policy |" in result.output and REACTIVE in result.output
    assert json.loads(out.read_text())[0]["episodes"] == 1
